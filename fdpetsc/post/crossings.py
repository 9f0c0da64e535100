"""Wire crossings of a braid and the inter-wire distance w (the paper's w_fd).

A crossing of two wires of opposite families is where their projections onto a cylinder
about the braid axis meet: equal axial coordinate X and equal azimuth θ (mod 2π). This is
the braid's crossing whether or not the wires touch there, so it is found the same way with
and without beam-to-beam contact (results.h5's ``contact_pairs`` list only the element
pairs the contact search kept, and a crossing whose wires separated beyond the search
margin would be missing from it). For the paper's parametric braid the crossings of wires (+1, k)
and (−1, m) lie at θ_+ = θ_−, i.e. every Δσ = π r_fd / (n_w sin β_fd) of helical arc length
(fdpetsc/geometry/braid.py).

Each wire is a polyline of dense Hermite samples (``centerline.wire_samples``) in the
(X, θ_unwrapped) plane, where a helix is a straight line. For a pair (a, b) the function
D(X) = (θ_a(X) − θ_b(X)) / 2π is piecewise linear on the merged sample abscissae of both
wires and monotone (the families wind in opposite senses); a crossing is where D passes an
integer. The arc lengths s_a, s_b there are interpolated within the same merged piece.

w is the current wire length between consecutive crossings along one wire (with any wire of
the other family): the side of the paper's rhombic unit cell, which enters the porosity
φ = (1 − 2 r_w / (w sin 2β))². Each w is located at the mean X of its two crossings.
"""
import numba as nb
import numpy as np

from fdpetsc.post.centerline import wire_samples
from fdpetsc.post.results import axial_coordinates

#: |D − round(D)| below this counts as an exact crossing (the braid's wire ends coincide in θ
#: with a partner's by construction; without the snap they would count or not by round-off).
SNAP = 1e-9


class FoldedWire(ValueError):
    """A wire whose axial coordinate does not increase along it: its crossings are undefined."""


@nb.njit(cache=True)
def _lerp(y, x, p, at):
    return y[p] + (y[p + 1] - y[p]) * (at - x[p]) / (x[p + 1] - x[p])


@nb.njit(cache=True)
def _snap(d):
    k = np.floor(d + 0.5)
    return k if abs(d - k) < SNAP else d


@nb.njit(cache=True)
def _pair_crossings(X, th, s, ia, ea, ib, eb, out, n, fill):
    """Crossings of wires a (samples ia:ea) and b (ib:eb); appends to ``out`` from row n
    when ``fill``; returns the new row count."""
    lo = max(X[ia], X[ib])
    hi = min(X[ea - 1], X[eb - 1])
    if hi <= lo:
        return n
    pa, pb = ia, ib
    while pa < ea - 2 and X[pa + 1] <= lo:
        pa += 1
    while pb < eb - 2 and X[pb + 1] <= lo:
        pb += 1
    x0 = lo
    d0 = _snap((_lerp(th, X, pa, x0) - _lerp(th, X, pb, x0)) / (2.0 * np.pi))
    while True:
        x1 = min(X[pa + 1], X[pb + 1], hi)
        d1 = _snap((_lerp(th, X, pa, x1) - _lerp(th, X, pb, x1)) / (2.0 * np.pi))
        at_end = x1 >= hi
        if d1 != d0:
            k = np.ceil(min(d0, d1))
            while k <= np.floor(max(d0, d1)):
                f = (k - d0) / (d1 - d0)
                # Half-open pieces [x0, x1): a crossing on a merged abscissa counts once.
                if f < 1.0 or at_end:
                    if fill:
                        xc = x0 + f * (x1 - x0)
                        out[n, 0] = xc
                        out[n, 1] = _lerp(s, X, pa, xc)
                        out[n, 2] = _lerp(s, X, pb, xc)
                        out[n, 3] = _lerp(th, X, pa, xc)
                    n += 1
                k += 1.0
        if at_end:
            return n
        if X[pa + 1] <= x1 and pa < ea - 2:
            pa += 1
        if X[pb + 1] <= x1 and pb < eb - 2:
            pb += 1
        x0, d0 = x1, d1


@nb.njit(cache=True)
def _all_crossings(X, th, s, offsets, family, fill, out, pair_of):
    n = 0
    nw = offsets.size - 1
    for a in range(nw):
        for b in range(a + 1, nw):
            if family[a] * family[b] >= 0:
                continue
            n1 = _pair_crossings(X, th, s, offsets[a], offsets[a + 1], offsets[b],
                                 offsets[b + 1], out, n, fill)
            if fill:
                for r in range(n, n1):
                    pair_of[r, 0] = a
                    pair_of[r, 1] = b
            n = n1
    return n


def find_crossings(points, s, offsets, family, start, direction):
    """Crossings of sampled wires (``centerline.wire_samples``) of families ``family``
    (per sampled wire, ±1) about the axis (start, unit direction).

    Returns a dict of arrays, one entry per crossing: ``wire_a``, ``wire_b`` (indices into
    the sampled wires, a < b), ``s_a``, ``s_b`` (arc lengths along each), ``X``, ``theta``
    (azimuth in (−π, π]). Raises FoldedWire (naming the sampled wire index) when X does not
    increase strictly along a wire.
    """
    X, theta, _ = axial_coordinates(points, start, direction)
    for w in range(offsets.size - 1):
        if np.any(np.diff(X[offsets[w]:offsets[w + 1]]) <= 0.0):
            raise FoldedWire(w)
    th = np.concatenate([np.unwrap(theta[offsets[w]:offsets[w + 1]])
                         for w in range(offsets.size - 1)])
    family = np.asarray(family, dtype=np.int64)
    offsets = np.asarray(offsets, dtype=np.int64)
    empty = np.zeros((0, 4))
    count = _all_crossings(X, th, s, offsets, family, False, empty, np.zeros((0, 2), np.int64))
    out = np.empty((count, 4))
    pair_of = np.empty((count, 2), dtype=np.int64)
    _all_crossings(X, th, s, offsets, family, True, out, pair_of)
    return {"wire_a": pair_of[:, 0], "wire_b": pair_of[:, 1], "X": out[:, 0],
            "s_a": out[:, 1], "s_b": out[:, 2],
            "theta": np.angle(np.exp(1j * out[:, 3]))}


def spacing(crossings):
    """Inter-wire distances w between consecutive crossings along each wire.

    Returns ``wire`` (the wire index of ``crossings``), ``w`` (current arc length between
    the two crossings), ``X`` (mean axial coordinate of the two crossings) and ``span``
    (their axial distance), one entry per pair of consecutive crossings."""
    c = crossings
    wire = np.r_[c["wire_a"], c["wire_b"]]
    s = np.r_[c["s_a"], c["s_b"]]
    X = np.r_[c["X"], c["X"]]
    order = np.lexsort((s, wire))
    wire, s, X = wire[order], s[order], X[order]
    same = wire[1:] == wire[:-1]
    return {"wire": wire[1:][same], "w": np.diff(s)[same], "X": 0.5 * (X[1:] + X[:-1])[same],
            "span": np.abs(np.diff(X))[same]}


def step_spacing(results, fields, per_element=16):
    """Crossings and w of the braid in one step's ``fields`` (positions, tangents)."""
    wires = results.braid_wires
    ref = results.reference
    points, s, offsets = wire_samples(fields["positions"], fields["tangents"], results.elements,
                                      ref["element_length"], results.elem_wire, wires,
                                      per_element)
    start, direction = results.axis()
    try:
        c = find_crossings(points, s, offsets, results.wire_family[wires], start, direction)
    except FoldedWire as exc:
        raise FoldedWire(f"wire {results.wire_names[wires[exc.args[0]]]} turns back along "
                         "the axis") from None
    c["wire_a"], c["wire_b"] = wires[c["wire_a"]], wires[c["wire_b"]]
    w = spacing(c)
    return c, w
