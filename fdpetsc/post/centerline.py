"""Dense samples of the current cubic Hermite centerlines, wire by wire, with arc length.

Each element is sampled at ξ_j = −1 + 2j/m, j = 0 … m − 1 (the last element of a wire also
at ξ = 1), r(ξ) = N1 x_a + (l_e/2) N2 t_a + N3 x_b + (l_e/2) N4 t_b (docs/architecture.md).
The current arc length between samples is s = ∫ |dr/dξ| dξ by 3-point Gauss–Legendre on
each sub-interval, so a crossing located between two samples gets its arc length from the
Hermite curve, not from the chord.
"""
import numpy as np

from fdpetsc.beam._hermite import shape

_GAUSS = np.polynomial.legendre.leggauss(3)


def _weights(xi):
    """Shape functions (k, 4) and their ξ-derivatives at ξ (k,), tangent weights per unit
    l_e/2 (multiplied by each element's l_e/2 by the caller)."""
    pairs = [shape(float(x), 2.0) for x in xi]
    return np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])


def _combine(w, xa, ta, xb, tb, half):
    """Σ_j w_j q_j of the four Hermite terms at k parameters for ne elements → (ne, k, 3)."""
    dofs = np.stack([xa, half[:, None] * ta, xb, half[:, None] * tb], axis=1)  # (ne, 4, 3)
    return np.einsum("kj,ejc->ekc", w, dofs)


def wire_samples(positions, tangents, elements, l_e, elem_wire, wires, per_element=8):
    """Samples of the given wires' centerlines.

    positions, tangents (n, 3) — current nodal x and t (end nodes are used); elements
    (ne, 3) — (a, b, m); l_e (ne,) reference lengths; elem_wire (ne,) wire of each element;
    wires — the wires to sample, ascending (each wire's elements are consecutive, in wire
    order, and wires follow each other in the global element numbering).

    Returns ``points`` (ns, 3), ``s`` (ns,) arc length from the wire start, ``offsets``
    (len(wires) + 1,) — wire i owns samples offsets[i]:offsets[i+1].
    """
    m = int(per_element)
    sel = np.flatnonzero(np.isin(elem_wire, wires))
    el = elements[sel]
    xa, xb = positions[el[:, 0]], positions[el[:, 1]]
    ta, tb = tangents[el[:, 0]], tangents[el[:, 1]]
    half = 0.5 * l_e[sel]
    xi = -1.0 + 2.0 * np.arange(m) / m
    n, _ = _weights(xi)
    pts = _combine(n, xa, ta, xb, tb, half)                      # (ne, m, 3)
    # Arc length of each sub-interval [ξ_j, ξ_j + 2/m].
    g, gw = _GAUSS
    xg = (xi[:, None] + (1.0 + g[None, :]) / m).ravel()
    _, d1 = _weights(xg)
    speed = np.linalg.norm(_combine(d1, xa, ta, xb, tb, half), axis=2).reshape(-1, m, g.size)
    ds = speed @ gw / m                                          # (ne, m)
    ew = elem_wire[sel]
    last = np.flatnonzero(np.r_[ew[1:] != ew[:-1], True])        # last element of each wire
    counts = np.bincount(np.searchsorted(wires, ew), minlength=len(wires)) * m + 1
    offsets = np.r_[0, np.cumsum(counts)]
    points = np.empty((offsets[-1], 3))
    s = np.empty(offsets[-1])
    # Element samples go to consecutive slots of their wire; each wire's final slot is x_b.
    slot = (np.arange(sel.size) - np.r_[0, last[:-1] + 1].repeat(np.diff(np.r_[-1, last])))
    base = offsets[:-1].repeat(np.diff(np.r_[-1, last]))
    idx = (base + slot * m)[:, None] + np.arange(m)
    points[idx] = pts
    points[offsets[1:] - 1] = xb[last]
    steps = np.zeros(offsets[-1])
    steps[idx + 1] = ds
    for_wire = np.repeat(np.arange(len(wires)), counts)
    cum = np.cumsum(steps)
    s[:] = cum - cum[offsets[:-1]][for_wire]
    return points, s, offsets
