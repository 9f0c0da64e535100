"""Broad phase of beam-to-beam contact: element bounding boxes and candidate pairs.

Bounding box of a Hermite element. On u = (ξ + 1)/2 ∈ [0, 1] the cubic r is a Bézier curve
with the control points

    P0 = x_a,   P1 = x_a + l_e t_a / 3,   P2 = x_b − l_e t_b / 3,   P3 = x_b

(dr/du = 2 dr/dξ = l_e t at the ends and dB/du(0) = 3 (P1 − P0)). A Bézier curve lies in the
convex hull of its control points, so their axis-aligned box, inflated by R + margin, bounds
the beam's surface.

Candidate pairs come from a uniform grid (cell = largest box edge, so a box spans at most
2 cells per axis); each pair is reported once, from the cell holding the lower corner of the
boxes' intersection. Linear in the number of elements for uniform meshes; a few huge boxes
coarsen the grid and cost speed, never correctness.

Searching once per step. Let the boxes be built at the state X0 with margin m and let u_max
bound the displacement of every centerline point since then (``max_displacement``). A pair
not reported has raw (un-inflated) boxes separated along some axis by more than
R1 + R2 + 2m, so its centerlines stay more than R1 + R2 + 2m − 2 u_max apart: it cannot
reach ḡ ≤ g_act (g_act = 0 for the linear law, > 0 for laws whose force starts before
contact) as long as

    u_max ≤ m − g_act / 2.

Re-search when the check fails. For the history normal, a pair must be in the list before
its centerlines can cross, which the same rule guarantees.

Boxes of slanted elements overlap far more often than the elements come close (the tensile
braid: 3,112 box candidates, 888 crossings). ``centerline_distance_bounds`` gives a lower
bound d_lb of the true centerline distance of a pair; a pair with d_lb − R1 − R2 > 2m is as
far apart as an unreported one and cannot reach ḡ ≤ g_act under the same rule
u_max ≤ m − g_act/2, so only the pairs within that reach need Jacobian entries.
"""
import numba as nb
import numpy as np

from fdpetsc.beam._hermite import shape


@nb.njit(cache=True)
def _control_points(xt, l_e):
    P = np.empty((4, 3))
    for c in range(3):
        P[0, c] = xt[c]
        P[1, c] = xt[c] + l_e * xt[3 + c] / 3.0
        P[2, c] = xt[6 + c] - l_e * xt[9 + c] / 3.0
        P[3, c] = xt[6 + c]
    return P


@nb.njit(cache=True)
def _boxes(xt, l_e, inflate):
    n = xt.shape[0]
    lo = np.empty((n, 3))
    hi = np.empty((n, 3))
    for e in range(n):
        P = _control_points(xt[e], l_e[e])
        for c in range(3):
            lo[e, c] = min(min(P[0, c], P[1, c]), min(P[2, c], P[3, c])) - inflate[e]
            hi[e, c] = max(max(P[0, c], P[1, c]), max(P[2, c], P[3, c])) + inflate[e]
    return lo, hi


def element_boxes(xt, l_e, radius, margin=0.0):
    """Boxes (lo (N, 3), hi (N, 3)) of N elements ``xt`` (N, 12), inflated by radius + margin."""
    xt = np.ascontiguousarray(xt, dtype=np.float64).reshape(-1, 12)
    n = xt.shape[0]
    l_e = np.ascontiguousarray(np.broadcast_to(np.asarray(l_e, np.float64), (n,)))
    inflate = np.ascontiguousarray(
        np.broadcast_to(np.asarray(radius, np.float64) + margin, (n,)))
    return _boxes(xt, l_e, inflate)


@nb.njit(cache=True)
def _excluded(a, b, wire, family, exclude_neighbours):
    if wire[a] == wire[b] and abs(a - b) <= exclude_neighbours:
        return True
    return family[a] * family[b] > 0


@nb.njit(cache=True)
def _grid_pairs(lo, hi, wire, family, exclude_neighbours):
    n = lo.shape[0]
    if n < 2:
        return np.empty((0, 2), dtype=np.int64)
    cell = 0.0
    origin = np.empty(3)
    for c in range(3):
        origin[c] = lo[:, c].min()
        cell = max(cell, (hi[:, c] - lo[:, c]).max())
    if cell <= 0.0:
        cell = 1.0
    ilo = np.empty((n, 3), dtype=np.int64)
    ihi = np.empty((n, 3), dtype=np.int64)
    dims = np.zeros(3, dtype=np.int64)
    for e in range(n):
        for c in range(3):
            ilo[e, c] = int(np.floor((lo[e, c] - origin[c]) / cell))
            ihi[e, c] = int(np.floor((hi[e, c] - origin[c]) / cell))
            dims[c] = max(dims[c], ihi[e, c] + 1)
    count = 0
    for e in range(n):
        count += ((ihi[e, 0] - ilo[e, 0] + 1) * (ihi[e, 1] - ilo[e, 1] + 1)
                  * (ihi[e, 2] - ilo[e, 2] + 1))
    keys = np.empty(count, dtype=np.int64)
    ids = np.empty(count, dtype=np.int64)
    k = 0
    for e in range(n):
        for i in range(ilo[e, 0], ihi[e, 0] + 1):
            for j in range(ilo[e, 1], ihi[e, 1] + 1):
                for m in range(ilo[e, 2], ihi[e, 2] + 1):
                    keys[k] = i + dims[0] * (j + dims[1] * m)
                    ids[k] = e
                    k += 1
    order = np.argsort(keys, kind="mergesort")  # stable: ids ascending within a cell
    found = np.empty(4 * n, dtype=np.int64)
    nfound = 0
    start = 0
    while start < count:
        key = keys[order[start]]
        stop = start + 1
        while stop < count and keys[order[stop]] == key:
            stop += 1
        for p in range(start, stop):
            a = ids[order[p]]
            for q in range(p + 1, stop):
                b = ids[order[q]]
                hit = True
                home = 0
                stride = 1
                for c in range(3):
                    if lo[a, c] > hi[b, c] or lo[b, c] > hi[a, c]:
                        hit = False
                        break
                    # report the pair only from the cell of the intersection's lower corner
                    home += stride * max(ilo[a, c], ilo[b, c])
                    stride *= dims[c]
                if not hit or home != key or _excluded(a, b, wire, family,
                                                       exclude_neighbours):
                    continue
                if nfound == found.shape[0]:
                    grown = np.empty(2 * found.shape[0], dtype=np.int64)
                    grown[:nfound] = found
                    found = grown
                found[nfound] = a * n + b  # a < b: ids ascend within a cell
                nfound += 1
        start = stop
    flat = np.sort(found[:nfound])
    out = np.empty((nfound, 2), dtype=np.int64)
    for i in range(nfound):
        out[i, 0] = flat[i] // n
        out[i, 1] = flat[i] % n
    return out


def candidate_pairs_from_boxes(lo, hi, wire=None, family=None, exclude_neighbours=1):
    """Unordered pairs (e1 < e2) of overlapping boxes, sorted by (e1, e2).

    Elements are numbered globally, each wire's elements consecutively (wire after wire,
    as the nodes). Excluded: e1 and e2 on the same wire with |e1 − e2| ≤ exclude_neighbours
    (0 excludes only self pairs, which never occur), and pairs of the same nonzero family
    (``family``: +1 / −1 for the two braid families, 0 for beams that touch everything;
    None = no family restriction).
    """
    lo = np.ascontiguousarray(lo, dtype=np.float64)
    hi = np.ascontiguousarray(hi, dtype=np.float64)
    n = lo.shape[0]
    wire = (np.zeros(n, dtype=np.int64) if wire is None
            else np.ascontiguousarray(wire, dtype=np.int64))
    family = (np.zeros(n, dtype=np.int64) if family is None
              else np.ascontiguousarray(family, dtype=np.int64))
    return _grid_pairs(lo, hi, wire, family, int(exclude_neighbours))


def find_candidate_pairs(xt, l_e, radius, margin, wire=None, family=None,
                         exclude_neighbours=1):
    """Candidate contact pairs (K, 2) of N elements ``xt`` (N, 12); see the module docstring
    for the margin rule and ``candidate_pairs_from_boxes`` for exclusions and order."""
    lo, hi = element_boxes(xt, l_e, radius, margin)
    return candidate_pairs_from_boxes(lo, hi, wire, family, exclude_neighbours)


def last_in_wire(wire):
    """(N,) bool: element is the last of its wire (closes its ownership interval)."""
    wire = np.asarray(wire)
    last = np.ones(wire.shape[0], dtype=np.bool_)
    last[:-1] = wire[1:] != wire[:-1]
    return last


@nb.njit(cache=True)
def _element_displacements(xt_now, xt_start, l_e, out):
    for e in range(xt_now.shape[0]):
        P = _control_points(xt_now[e], l_e[e]) - _control_points(xt_start[e], l_e[e])
        u = 0.0
        for k in range(4):
            u = max(u, np.sqrt(P[k, 0] ** 2 + P[k, 1] ** 2 + P[k, 2] ** 2))
        out[e] = u


def element_displacements(xt_now, xt_start, l_e):
    """Bound δ_e (N,) on the centerline displacement of each of N elements between two states.

    The displacement u(ξ) is itself a Bézier cubic with control points ΔP_k, a convex
    combination of them, so |u(ξ)| ≤ δ_e = max_k |ΔP_k|. A pair whose gap bound at the
    search exceeded g_act by more than δ1 + δ2 is still out of force range.
    """
    xt_now = np.ascontiguousarray(xt_now, dtype=np.float64).reshape(-1, 12)
    xt_start = np.ascontiguousarray(xt_start, dtype=np.float64).reshape(-1, 12)
    n = xt_now.shape[0]
    l_e = np.ascontiguousarray(np.broadcast_to(np.asarray(l_e, np.float64), (n,)))
    out = np.empty(n)
    _element_displacements(xt_now, xt_start, l_e, out)
    return out


def max_displacement(xt_now, xt_start, l_e):
    """Bound u_max on the centerline displacement of N elements between two states
    (``element_displacements``); compare with the search margin (module docstring):
    re-search when u_max > margin − g_act / 2."""
    d = element_displacements(xt_now, xt_start, l_e)
    return float(d.max()) if d.size else 0.0


@nb.njit(cache=True)
def _point_chord_distance(p, a, b):
    """Distance of the point p (3,) from the segment ab (3,) (scalar code)."""
    den = dot = 0.0
    for k in range(3):
        den += (b[k] - a[k]) ** 2
        dot += (p[k] - a[k]) * (b[k] - a[k])
    t = 0.0 if den <= 0.0 else min(max(dot / den, 0.0), 1.0)
    d2 = 0.0
    for k in range(3):
        d2 += (p[k] - a[k] - t * (b[k] - a[k])) ** 2
    return np.sqrt(d2)


@nb.njit(cache=True)
def _segment_distance(E, p, i, q, j):
    """Smallest distance between the segments E[p, i]E[p, i + 1] and E[q, j]E[q, j + 1]
    (Ericson, Real-Time Collision Detection §5.1.9: clamp s, solve t, re-clamp s). Scalar
    code: it runs pieces² times per pair."""
    a = e = b = c = f = 0.0
    for k in range(3):
        d1 = E[p, i + 1, k] - E[p, i, k]
        d2 = E[q, j + 1, k] - E[q, j, k]
        r = E[p, i, k] - E[q, j, k]
        a += d1 * d1
        e += d2 * d2
        b += d1 * d2
        c += d1 * r
        f += d2 * r
    if a <= 0.0 and e <= 0.0:
        s = t = 0.0
    elif a <= 0.0:
        s, t = 0.0, min(max(f / e, 0.0), 1.0)
    elif e <= 0.0:
        s, t = min(max(-c / a, 0.0), 1.0), 0.0
    else:
        den = a * e - b * b
        s = min(max((b * f - c * e) / den, 0.0), 1.0) if den > 0.0 else 0.0
        t = (b * s + f) / e
        if t < 0.0:
            t, s = 0.0, min(max(-c / a, 0.0), 1.0)
        elif t > 1.0:
            t, s = 1.0, min(max((b - c) / a, 0.0), 1.0)
    dist2 = 0.0
    for k in range(3):
        d = (E[p, i, k] + s * (E[p, i + 1, k] - E[p, i, k])
             - E[q, j, k] - t * (E[q, j + 1, k] - E[q, j, k]))
        dist2 += d * d
    return np.sqrt(dist2)


@nb.njit(cache=True)
def _chords(xt, l_e, pieces):
    """Chord end points (N, pieces + 1, 3) and chord deviations δ (N, pieces) of N elements
    split into equal ξ-intervals (see ``centerline_distance_bounds``)."""
    n = xt.shape[0]
    ends = np.empty((n, pieces + 1, 3))
    dev = np.empty((n, pieces))
    step = 2.0 / pieces
    # Hermite weights at the piece ends for l_e = 2; the tangent weights scale with l_e / 2.
    W = np.empty((pieces + 1, 4))
    dW = np.empty((pieces + 1, 4))
    for k in range(pieces + 1):
        W[k], dW[k], _ = shape(-1.0 + k * step, 2.0)
    r = np.empty((pieces + 1, 3))  # r(ξ_k)
    d = np.empty((pieces + 1, 3))  # (Δξ/3) r,ξ(ξ_k)
    p1 = np.empty(3)
    p2 = np.empty(3)
    for e in range(n):
        h = 0.5 * l_e[e]
        for k in range(pieces + 1):
            for c in range(3):
                r[k, c] = (W[k, 0] * xt[e, c] + h * W[k, 1] * xt[e, 3 + c]
                           + W[k, 2] * xt[e, 6 + c] + h * W[k, 3] * xt[e, 9 + c])
                d[k, c] = step / 3.0 * (dW[k, 0] * xt[e, c] + h * dW[k, 1] * xt[e, 3 + c]
                                        + dW[k, 2] * xt[e, 6 + c] + h * dW[k, 3] * xt[e, 9 + c])
        ends[e] = r
        for k in range(pieces):
            for c in range(3):
                p1[c] = r[k, c] + d[k, c]
                p2[c] = r[k + 1, c] - d[k + 1, c]
            dev[e, k] = max(_point_chord_distance(p1, r[k], r[k + 1]),
                            _point_chord_distance(p2, r[k], r[k + 1]))
    return ends, dev


@nb.njit(cache=True)
def _distance_bounds(ends, dev, pairs):
    out = np.empty(pairs.shape[0])
    pieces = dev.shape[1]
    for k in range(pairs.shape[0]):
        a, b = pairs[k, 0], pairs[k, 1]
        best = np.inf
        for i in range(pieces):
            for j in range(pieces):
                d = _segment_distance(ends, a, i, b, j) - dev[a, i] - dev[b, j]
                best = min(best, d)
        out[k] = max(best, 0.0)
    return out


def centerline_distance_bounds(xt, l_e, pairs, pieces=8):
    """Lower bound (K,) of the smallest distance between the centerlines of each pair.

    Each element is split into ``pieces`` equal ξ-intervals of length Δξ; on one of them the
    cubic is a Bézier curve with the control points P0 = r(ξ0), P1 = P0 + (Δξ/3) r,ξ(ξ0),
    P2 = P3 − (Δξ/3) r,ξ(ξ1), P3 = r(ξ1). The distance to the chord P0P3 is convex and the
    piece lies in the hull of its control points, so every point of piece i is within
    δ_i = max(dist(P1, chord), dist(P2, chord)) of its chord, and over the pieces i of e1 and
    j of e2

        min |r1(ξ) − r2(η)| ≥ min_ij ( dist(chord_i, chord_j) − δ_i − δ_j ),

    clipped at 0. δ falls with the square of the piece length; 8 pieces put the bound within
    a few µm of the distance for the paper's braids. ``xt`` (N, 12) and ``l_e`` (N,) of the
    elements that ``pairs`` (K, 2) index.
    """
    xt = np.ascontiguousarray(xt, dtype=np.float64).reshape(-1, 12)
    l_e = np.ascontiguousarray(np.broadcast_to(np.asarray(l_e, np.float64), (xt.shape[0],)))
    pairs = np.ascontiguousarray(pairs, dtype=np.int64).reshape(-1, 2)
    ends, dev = _chords(xt, l_e, int(pieces))
    return _distance_bounds(ends, dev, pairs)
