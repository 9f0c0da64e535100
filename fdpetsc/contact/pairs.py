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


def _per_pair(value, m, dtype):
    return np.ascontiguousarray(np.broadcast_to(np.asarray(value, dtype=dtype), (m,)))


def _past_end(xi, first, last):
    """Parameters beyond a wire's end (no neighbouring element there)."""
    m = xi.size
    return (((xi < -1.0) & _per_pair(first, m, np.bool_))
            | ((xi > 1.0) & _per_pair(last, m, np.bool_)))


def _unheld(near, status, vec, wires, l_e):
    """The pairs among ``near`` (converged CPPs just outside their elements) whose point no
    owned pair and no earlier pair of ``near`` on the same two wires holds."""
    w1, w2 = (_per_pair(w, status.size, np.int64) for w in wires)
    key = w1 * (max(int(w1.max()), int(w2.max())) + 1) + w2
    p1, p2 = vec[:, 6:9], vec[:, 9:12]
    tol = _k.SAME_POINT_TOL * l_e
    owned = np.flatnonzero((status == STATUS_ACTIVE) | (status == STATUS_INACTIVE))
    owned = owned[np.argsort(key[owned], kind="stable")]
    free = near[~_k.same_points(key, p1, p2, tol, near, owned, False)]
    by_key = free[np.argsort(key[free], kind="stable")]
    return free[~_k.same_points(key, p1, p2, tol, free, by_key, True)]


def evaluate_pairs(xt1, l1, xt2, l2, R1, R2, eps=None, *, n_prev=None, has_prev=None,
                   use_history=False, xi0=None, eta0=None, closed1=False, closed2=False,
                   law=LAW_LINEAR, params=None, min_angle=0.0, wires=None, first1=False,
                   first2=False):
    """Evaluate m beam-to-beam point-contact pairs.

    Parameters
    ----------
    xt1, xt2 : (m, 12) centerline DOFs [x_a, t_a, x_b, t_b] of the elements of beam 1, 2.
    l1, l2, R1, R2 : (m,) or scalar reference element lengths l_e and radii.
    eps : penalty parameter ε_p of the linear law (shorthand for ``params=[eps]``).
    n_prev : (m, 3) history normals n_prev (the previous ``normal_next``); has_prev (m,)
        bool marks pairs that have one. Used only when ``use_history`` is true.
    xi0, eta0 : (m,) optional warm-start parameters (NaN = none) tried before the chords.
    closed1, closed2 : (m,) or scalar bool; true when the element is the last of its wire,
        which closes its ownership interval (see ``_kernels.XI_NODE_TOL``): a pair owns the
        CPP only for ξ, η ∈ [−1, 1) (shifted by 1e-9 before the node), [−1, 1] if closed.
    law, params : penalty law id and its parameter array (``LAW_LINEAR``: [ε_p]).
    min_angle : radians. Point contact needs a unique closest point, which degrades as the
        centerlines turn parallel: a converged pair whose tangents at the closest points make
        an angle below ``min_angle`` is reported STATUS_DEGENERATE and contributes nothing.
    wires : optional ((m,), (m,)) wire ids of the two elements. With them a pair also holds
        a converged CPP up to ``_kernels.NEAR_REACH`` outside its elements when no other
        pair on the same two wires holds that point (within ``SAME_POINT_TOL`` of the
        element length on both wires; among such pairs the first holds it): the point a
        neighbouring pair's projection missed because it found another minimum of the
        distance (``_kernels.NEAR_REACH``), if a neighbouring element lies on that side:
        ``first1``, ``first2`` ((m,) or scalar bool) mark the first element of its wire,
        ``closed1``/``closed2`` the last. Without ``wires`` such a pair is OUTSIDE.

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
    l1 = _per_pair(l1, m, np.float64)
    l2 = _per_pair(l2, m, np.float64)
    scal = np.empty((m, 9))
    vec = np.empty((m, 12))
    _k.pair_states_kernel(
        xt1, l1, xt2, l2, _per_pair(R1, m, np.float64), _per_pair(R2, m, np.float64),
        n_prev, use_prev, int(law), params,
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
    past_end = _past_end(scal[:, 1], first1, closed1) | _past_end(scal[:, 2], first2, closed2)
    claims = np.flatnonzero(near & ~past_end)
    held = (_unheld(claims, status, vec, wires, np.minimum(l1, l2))
            if claims.size and wires is not None else claims[:0])
    near[held] = False
    scal[np.ix_(np.flatnonzero(near), [3, 4, 8])] = 0.0  # no force where no pair holds it
    status[held] = np.where((scal[held, 3] != 0.0) | (scal[held, 8] != 0.0),
                            STATUS_ACTIVE, STATUS_INACTIVE)
    active = np.flatnonzero(status == STATUS_ACTIVE)
    res = np.empty((active.size, 24))
    tan = np.empty((active.size, 24, 24))
    _k.residual_tangent_kernel(xt1, l1, xt2, l2, scal, active, res, tan)
    return PairResult(
        active=active, residual=res, tangent=tan, gap=scal[:, 0].copy(),
        xi=scal[:, 1].copy(), eta=scal[:, 2].copy(), normal=vec[:, 0:3].copy(),
        sign=scal[:, 5].copy(), normal_next=vec[:, 3:6].copy(), force=scal[:, 3].copy(),
        potential=scal[:, 4].copy(), point1=vec[:, 6:9].copy(), point2=vec[:, 9:12].copy(),
        status=status, iterations=scal[:, 7].astype(np.int64))
