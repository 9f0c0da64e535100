"""Pair evaluation API of penalty point contact between Hermite beam elements.

One call evaluates m element pairs (1, 2) in two numba loops (``_kernels``): the state of
every pair, then residual and tangent of the active ones; the equations are
in the ``fdpetsc.contact._kernels`` docstring: enhanced gap ḡ = s d_bb − R1 − R2 with
s = sign(n · n_prev), potential Φ(ḡ) = ½ ε_p ⟨ḡ⟩², residual r_c = ∂Φ/∂q and the consistent
tangent K_c = ∂²Φ/∂q², q = [xt1, xt2] (24 DOFs, xt = [x_a, t_a, x_b, t_b] of each element).

Add r_c to the residual (internal minus external forces) and K_c to the Jacobian at the
centerline DOFs of the two elements (``fdpetsc.beam._hermite.CENTERLINE_DOFS``); the contact
force on the DOFs is −r_c.
"""
from typing import NamedTuple

import numpy as np

from fdpetsc.beam._hermite import unit_tangents
from fdpetsc.contact import _kernels as _k
from fdpetsc.contact._kernels import (  # noqa: F401  (re-exported status codes and laws)
    LAW_LINEAR,
    HISTORY_REACH,
    LAW_LINEAR_QUADRATIC,
    STATUS_ACTIVE,
    STATUS_DEGENERATE,
    STATUS_INACTIVE,
    STATUS_NOT_CONVERGED,
    STATUS_OUTSIDE,
)

STATUS_NAMES = {
    STATUS_ACTIVE: "active",
    STATUS_INACTIVE: "inactive",
    STATUS_OUTSIDE: "outside",
    STATUS_DEGENERATE: "degenerate",
    STATUS_NOT_CONVERGED: "not converged",
}


class PairResult(NamedTuple):
    """Per-pair outputs; m pairs, arrays indexed by pair first.

    active (k,)          indices of the pairs with status == STATUS_ACTIVE (ascending);
                         only they contribute, and residual/tangent are stored for them only
    residual (k, 24)     r_c = Φ'(ḡ) ∂ḡ/∂q of pair active[i] in row i
    tangent (k, 24, 24)  K_c = ∂r_c/∂q (consistent, symmetric) of pair active[i]
    gap (m,)             ḡ = s d_bb − R1 − R2 (g_bb when s = +1)
    xi, eta (m,)         CPP parameters; the chord start point if not converged/degenerate
    normal (m, 3)        n = Δr / d_bb, from beam 2 to beam 1 (zero if d_bb = 0)
    sign (m,)            s = sign(n · n_prev) (+1 without history)
    normal_next (m, 3)   s n: store as the next n_prev. It keeps pointing to the original
                         side while the beams are still crossed, where storing n would
                         forget the crossing.
    force (m,)           contact force magnitude f_c = −Φ'(ḡ) = −ε_p ⟨ḡ⟩ ≥ 0
    potential (m,)       Φ(ḡ) = ½ ε_p ⟨ḡ⟩²
    point1, point2 (m,3) r1(ξ), r2(η)
    status (m,) int64    STATUS_* code
    iterations (m,)      Newton iterations summed over the start points tried
    near (m,) bool       OUTSIDE, but converged within ``_kernels.NEAR_REACH`` of the domain
    """

    active: np.ndarray
    residual: np.ndarray
    tangent: np.ndarray
    gap: np.ndarray
    xi: np.ndarray
    eta: np.ndarray
    normal: np.ndarray
    sign: np.ndarray
    normal_next: np.ndarray
    force: np.ndarray
    potential: np.ndarray
    point1: np.ndarray
    point2: np.ndarray
    status: np.ndarray
    iterations: np.ndarray
    near: np.ndarray


def _per_pair(value, m, dtype):
    return np.ascontiguousarray(np.broadcast_to(np.asarray(value, dtype=dtype), (m,)))


def evaluate_pairs(xt1, l1, xt2, l2, R1, R2, eps=None, *, n_prev=None, has_prev=None,
                   use_history=False, history_point=None, xi0=None, eta0=None, closed1=False,
                   closed2=False, law=LAW_LINEAR, params=None, min_angle=0.0):
    """Evaluate m beam-to-beam point-contact pairs.

    Parameters
    ----------
    xt1, xt2 : (m, 12) centerline DOFs [x_a, t_a, x_b, t_b] of the elements of beam 1, 2.
    l1, l2, R1, R2 : (m,) or scalar reference element lengths l_e and radii.
    eps : penalty parameter ε_p of the linear law (shorthand for ``params=[eps]``).
    n_prev : (m, 3) history normals n_prev (the previous ``normal_next``); has_prev (m,)
        bool marks pairs that have one. Used only when ``use_history`` is true.
    history_point : (m, 2) (ξ, η) where each history normal was taken (NaN: unknown, the
        normal applies wherever the point is); farther than ``_kernels.HISTORY_REACH``
        from it the pair has no history normal.
    xi0, eta0 : (m,) optional warm-start parameters (NaN = none) tried before the chords.
    closed1, closed2 : (m,) or scalar bool; true when the element is the last of its wire,
        which closes its ownership interval (see ``_kernels.XI_NODE_TOL``): a pair owns the
        CPP only for ξ, η ∈ [−1, 1) (shifted by 1e-9 before the node), [−1, 1] if closed.
    law, params : penalty law id and its parameter array (``LAW_LINEAR``: [ε_p]).
    min_angle : radians. Point contact needs a unique closest point, which degrades as the
        centerlines turn parallel: a converged pair whose tangents at the closest points make
        an angle below ``min_angle`` is reported STATUS_DEGENERATE and contributes nothing.
        A converged CPP outside the pair's domain is OUTSIDE; ``near`` marks those within
        ``_kernels.NEAR_REACH`` of it (``evaluate_element_pairs`` projects them again on
        the neighbouring elements).

    Returns
    -------
    PairResult
    """
    xt1 = np.ascontiguousarray(xt1, dtype=np.float64).reshape(-1, 12)
    xt2 = np.ascontiguousarray(xt2, dtype=np.float64).reshape(-1, 12)
    m = xt1.shape[0]
    if xt2.shape[0] != m:
        raise ValueError("xt1 and xt2 must hold the same number of pairs")
    if params is None:
        if eps is None:
            raise ValueError("give eps or params")
        params = [eps]
    params = np.ascontiguousarray(params, dtype=np.float64)
    if n_prev is None or not use_history:
        n_prev = np.zeros((m, 3))
        use_prev = np.zeros(m, dtype=np.bool_)
    else:
        n_prev = np.ascontiguousarray(n_prev, dtype=np.float64).reshape(m, 3)
        use_prev = (np.ones(m, dtype=np.bool_) if has_prev is None
                    else _per_pair(has_prev, m, np.bool_))
    nan = np.nan
    hist = (np.full((m, 2), nan) if history_point is None
            else np.ascontiguousarray(history_point, dtype=np.float64).reshape(m, 2))
    l1 = _per_pair(l1, m, np.float64)
    l2 = _per_pair(l2, m, np.float64)
    scal = np.empty((m, 9))
    vec = np.empty((m, 12))
    _k.pair_states_kernel(
        xt1, l1, xt2, l2, _per_pair(R1, m, np.float64), _per_pair(R2, m, np.float64),
        n_prev, use_prev, hist, int(law), params,
        _per_pair(nan if xi0 is None else xi0, m, np.float64),
        _per_pair(nan if eta0 is None else eta0, m, np.float64),
        _per_pair(closed1, m, np.bool_), _per_pair(closed2, m, np.bool_), scal, vec)
    status = scal[:, 6].astype(np.int64)
    if min_angle > 0.0:
        conv = np.flatnonzero(np.isin(status, (STATUS_ACTIVE, STATUS_INACTIVE, _k.STATUS_NEAR)))
        t1 = unit_tangents(xt1[conv], l1[conv], scal[conv, 1])
        t2 = unit_tangents(xt2[conv], l2[conv], scal[conv, 2])
        parallel = np.abs(np.einsum("ij,ij->i", t1, t2)) > np.cos(min_angle)
        status[conv[parallel]] = STATUS_DEGENERATE
    near = status == _k.STATUS_NEAR
    status[near] = STATUS_OUTSIDE
    active = np.flatnonzero(status == STATUS_ACTIVE)
    res = np.empty((active.size, 24))
    tan = np.empty((active.size, 24, 24))
    _k.residual_tangent_kernel(xt1, l1, xt2, l2, scal, active, res, tan)
    return PairResult(
        active=active, residual=res, tangent=tan, gap=scal[:, 0].copy(),
        xi=scal[:, 1].copy(), eta=scal[:, 2].copy(), normal=vec[:, 0:3].copy(),
        sign=scal[:, 5].copy(), normal_next=vec[:, 3:6].copy(), force=scal[:, 3].copy(),
        potential=scal[:, 4].copy(), point1=vec[:, 6:9].copy(), point2=vec[:, 9:12].copy(),
        status=status, iterations=scal[:, 7].astype(np.int64), near=near)


def take_rows(result, rows):
    """The rows ``rows`` (ascending) of a ``PairResult`` or ``line.LineResult``, its
    ``active`` rows (which alone carry ``residual`` and ``tangent``) among them renumbered."""
    on = np.isin(result.active, rows)
    per_active = {"active": np.searchsorted(rows, result.active[on]),
                  "residual": result.residual[on], "tangent": result.tangent[on]}
    return result._replace(**per_active, **{name: getattr(result, name)[rows]
                                            for name in result._fields if name not in per_active})


class ElementPairs(NamedTuple):
    """``evaluate_element_pairs``: the PairResult of the rows, the elements each row's point
    lies on, and the CPP parameters on the row's own elements (its history start)."""

    result: PairResult
    geometry: np.ndarray  # (m, 2) elements of the point: the row's, or its neighbours'
    own: np.ndarray  # (m, 2) (ξ, η) of the row's own projection


def _side(xi, closed):
    """+1 / −1 where ξ lies past the end / before the start of the element's domain, else 0
    (the half-open ownership of ``_kernels.owns``)."""
    past = np.where(closed, xi > 1.0 + _k.XI_NODE_TOL, xi >= 1.0 - _k.XI_NODE_TOL)
    return np.where(past, 1, np.where(xi < -1.0 - _k.XI_NODE_TOL, -1, 0))


def _with_rows(res, rows, other, take):
    """``res`` with its rows ``rows`` replaced by the rows ``take`` of ``other``."""
    fields = {}
    for name in PairResult._fields:
        if name in ("active", "residual", "tangent"):
            continue
        a = getattr(res, name).copy()
        a[rows] = getattr(other, name)[take]
        fields[name] = a
    # rows replaced were OUTSIDE in res (not active); other's active ones among take join
    pos = np.full(other.status.size, -1)
    pos[take] = rows
    mine = pos[other.active] >= 0
    index = np.concatenate([res.active, pos[other.active[mine]]])
    order = np.argsort(index, kind="stable")
    return PairResult(active=index[order],
                      residual=np.concatenate([res.residual, other.residual[mine]])[order],
                      tangent=np.concatenate([res.tangent, other.tangent[mine]])[order],
                      **fields)


_HELD = (STATUS_ACTIVE, STATUS_INACTIVE)


def _wire_pair_key(wire, pairs):
    return wire[pairs[:, 0]] * (int(wire.max()) + 1) + wire[pairs[:, 1]]


def _same_contact_tol(g1, g2, l_e, radius):
    """Points of the same two wires this close on both are one contact: R1 + R2 (their
    cross-sections overlap), at least ``_k.SAME_POINT_TOL`` of the element length."""
    return np.maximum(_k.SAME_POINT_TOL * np.minimum(l_e[g1], l_e[g2]), radius[g1] + radius[g2])


def _same_point(key, p1, p2, tol, first, others, lower_only=False):
    """``_kernels.same_point`` with ``others`` in any order."""
    others = others[np.argsort(key[others], kind="stable")]
    return _k.same_point(key, p1, p2, tol, first, others, lower_only)


def earlier_gaps(earlier, later, l_e, radius, wire):
    """ḡ of the same contact at an earlier state for each row's converged point at a later
    one (``ElementPairs`` of the same rows at both): the row's own point if it held one then,
    else a point then held on the same two wires within the same-contact tolerance on both
    wires (a point passing a node changes rows), +inf where there was none (a new minimum of
    the distance). Returns (earlier ḡ, later ḡ) per row, +inf where a row holds no
    converged point at the later state."""
    res0, res1 = earlier.result, later.result
    before = np.where(np.isin(res0.status, _HELD), res0.gap, np.inf)
    after = np.where(np.isin(res1.status, _HELD), res1.gap, np.inf)
    new = np.flatnonzero(np.isfinite(after) & ~np.isfinite(before))
    held = np.flatnonzero(np.isfinite(before))
    if new.size and held.size:
        m = after.size
        key = np.tile(_wire_pair_key(wire, earlier.geometry), 2)
        p1 = np.concatenate([res0.point1, res1.point1])
        p2 = np.concatenate([res0.point2, res1.point2])
        tol = np.zeros(2 * m)
        g = later.geometry[new]
        tol[m + new] = _same_contact_tol(g[:, 0], g[:, 1], l_e, radius)
        j = _same_point(key, p1, p2, tol, m + new, held)
        before[new[j >= 0]] = before[j[j >= 0]]
    return before, after


def outside_holders(out, l_e, radius, wire):
    """(rows, holders) of the ``ElementPairs`` out: the rows whose own projection converged
    to a point outside their elements (OUTSIDE, with a normal) that another row holds
    (``holders``) on the same two wires, within the same-contact tolerance on both. Such a
    row owns the point once it moves across the node into its elements."""
    res = out.result
    outside = np.flatnonzero((res.status == STATUS_OUTSIDE) & np.any(res.normal != 0.0, axis=1))
    held = np.flatnonzero(np.isin(res.status, _HELD))
    if not (outside.size and held.size):
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    tol = np.zeros(res.status.size)
    g = out.geometry[outside]
    tol[outside] = _same_contact_tol(g[:, 0], g[:, 1], l_e, radius)
    j = _same_point(_wire_pair_key(wire, out.geometry), res.point1, res.point2, tol,
                    outside, held)
    return outside[j >= 0], j[j >= 0]


def evaluate_element_pairs(pairs, xt_of, l_e, radius, first, last, wire, *, n_prev=None,
                           has_prev=None, history_point=None, start=None, use_history=False,
                           law=LAW_LINEAR, params=None, min_angle=0.0):
    """``evaluate_pairs`` for element pairs of wires, with the point a pair's projection finds
    just outside its elements handed to the neighbouring elements.

    One projection finds one stationary point of the distance, but where two wires are bent
    around each other an element pair can hold two minima. A crossing next to a node then
    belongs to the neighbouring pair, whose own projection may find the other minimum, while
    this pair finds it outside its elements (``near``). Such a point is projected again on
    the neighbouring elements (e ± 1 on the side it lies, on one wire or both), from the
    point mapped into their parameters (ξ ∓ 2). The row then stands for that point on them
    (``geometry``), with its own history normal, if the projection converges inside their
    domain to a point that no row on the same two wires holds (an own point, or an earlier
    handed one). Points within R1 + R2 of each other on both wires (or ``SAME_POINT_TOL``
    of the element length if that is larger) are the same contact, the wires'
    cross-sections around them overlapping: the full PED (λ = 0.149, a shallow crossing)
    had two minima 18 µm apart on both 15 µm wires, gaps 2.92 and 2.93 µm, the second seen
    only through a handed row in every other iteration; counted as two, Newton alternated
    between |R| = 4.2e-4 and 1.6e-3 N.

    Every contact point is thus a closest point of the wires' own cubics. Extrapolating a
    cubic past its node instead (the hold of earlier versions) is only C¹ with the next
    element: in the full PED (λ = 0.147) it placed a held point 0.5 µm too shallow and
    10 µm off the crossing, which was then counted twice once the neighbour's projection
    found it, and Newton cycled at every Δλ.

    pairs : (m, 2) element ids, e1 < e2; the handed points look for their neighbours among
        these rows only: a neighbouring pair not evaluated has no point in force range.
    xt_of : callable, elements → (k, 12) centerlines.
    l_e, radius, first, last, wire : per-element arrays (reference length, contact radius,
        first / last element of its wire, wire id).
    n_prev, has_prev, history_point, start : per-row history normal, whether it exists,
        where it was taken (on the row's own elements; mapped to a neighbour's parameters
        for a handed point) and (m, 2) warm start (NaN: none), as for ``evaluate_pairs``.
    """
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    m = pairs.shape[0]
    e1, e2 = pairs[:, 0], pairs[:, 1]
    start = np.full((m, 2), np.nan) if start is None else np.asarray(start, float)
    hist = (np.full((m, 2), np.nan) if history_point is None
            else np.asarray(history_point, float).reshape(m, 2))
    law_kw = dict(law=law, params=params, min_angle=min_angle, use_history=use_history)

    def run(rows, g1, g2, xi0, eta0, shift=0.0):
        """``shift``: (k, 2) offsets of the elements' parameters from the rows' own."""
        return evaluate_pairs(
            xt_of(g1), l_e[g1], xt_of(g2), l_e[g2], radius[g1], radius[g2],
            n_prev=None if n_prev is None else n_prev[rows],
            has_prev=None if has_prev is None else has_prev[rows],
            history_point=hist[rows] - shift,
            xi0=xi0, eta0=eta0, closed1=last[g1], closed2=last[g2], **law_kw)

    res = run(np.arange(m), e1, e2, start[:, 0], start[:, 1])
    own = np.stack([res.xi, res.eta], axis=1)
    geometry = pairs.copy()
    wkey = _wire_pair_key(wire, pairs)
    res = _hand_over(res, geometry, run, pairs, wkey, l_e, radius, first, last)
    return ElementPairs(res, geometry, own)


def _unheld(new, res, wkey, rows, tol):
    """Indices of the converged points of ``new`` (points of the rows ``rows``, within
    ``tol`` of each other the same contact) that no row of ``res`` holds and that no earlier
    one of ``new`` repeats."""
    m = res.status.size
    key = np.concatenate([wkey, wkey[rows]])
    p1 = np.concatenate([res.point1, new.point1])
    p2 = np.concatenate([res.point2, new.point2])
    tols = np.concatenate([np.zeros(m), tol])
    fresh = m + np.flatnonzero(np.isin(new.status, _HELD))
    held = np.flatnonzero(np.isin(res.status, _HELD))
    fresh = fresh[_same_point(key, p1, p2, tols, fresh, held) < 0]
    return fresh[_same_point(key, p1, p2, tols, fresh, fresh, lower_only=True) < 0] - m


def _hand_over(res, geometry, run, pairs, wkey, l_e, radius, first, last):
    """``res`` with the points its rows found just outside their elements projected again
    on the neighbouring elements (``evaluate_element_pairs``); ``geometry`` is updated in
    place."""
    m = pairs.shape[0]
    e1, e2 = pairs[:, 0], pairs[:, 1]
    s1, s2 = _side(res.xi, last[e1]), _side(res.eta, last[e2])
    beyond = ((s1 > 0) & last[e1]) | ((s1 < 0) & first[e1]) | \
             ((s2 > 0) & last[e2]) | ((s2 < 0) & first[e2])
    rows = np.flatnonzero(res.near & ~beyond)
    if not rows.size:
        return res
    g1, g2 = e1[rows] + s1[rows], e2[rows] + s2[rows]
    n_el = int(max(pairs.max(), g2.max())) + 1
    keys = e1 * n_el + e2
    order = np.argsort(keys, kind="stable")
    tkey = g1 * n_el + g2
    pos = np.minimum(np.searchsorted(keys[order], tkey), m - 1)
    found = keys[order][pos] == tkey
    rows, g1, g2 = rows[found], g1[found], g2[found]
    if not rows.size:
        return res
    shift = 2.0 * np.stack([s1[rows], s2[rows]], axis=1)
    handed = run(rows, g1, g2, res.xi[rows] - shift[:, 0], res.eta[rows] - shift[:, 1], shift)
    take = _unheld(handed, res, wkey, rows, _same_contact_tol(g1, g2, l_e, radius))
    if take.size:
        res = _with_rows(res, rows[take], handed, take)
        geometry[rows[take]] = np.stack([g1[take], g2[take]], axis=1)
    return res
