"""Pair evaluation API of penalty line contact between Hermite beam elements.

One call evaluates the Gauss points of m element pairs (1, 2): each Gauss point ξ_j of
element 1 is projected on element 2, and the pairs with an active Gauss point get the sum
of their residuals and tangents (equations in the ``fdpetsc.contact._line_kernels``
docstring: Π_l = Σ_j (c/2) W_j w_l(α_j) Φ(ḡ_j), blended with point contact by the angle α
between the wires). Add the residual and tangent at the centerline DOFs of the two
elements, as for point contact (``fdpetsc.contact.pairs``).
"""
from typing import NamedTuple

import numpy as np

from fdpetsc.contact import _line_kernels as _k
from fdpetsc.contact._kernels import STATUS_ACTIVE, STATUS_INACTIVE

_HELD = (STATUS_ACTIVE, STATUS_INACTIVE)


class LineResult(NamedTuple):
    """Outputs of m pairs with n Gauss points each.

    active (k,)             pairs with at least one active Gauss point (ascending)
    residual (k, 24)        Σ_j of their Gauss points' residuals, row i for pair active[i]
    tangent (k, 24, 24)     its tangent (symmetric; w_l held constant)
    gap (m, n)              ḡ_j = s_j d_j − R1 − R2
    eta (m, n)              η_j, the projection of r1(ξ_j) on element 2
    weight (m, n)           w_l(α_j) (0 where the projection is not held)
    line_force (m, n)       the line load w_l (c/l1) (−Φ'(ḡ_j)), force per length
    potential (m,)          Π_l of the pair
    normal_next (m, n, 3)   s_j n_j, the next history normal
    point1, point2 (m, n, 3) r1(ξ_j), r2(η_j)
    status (m, n)           ``_kernels`` STATUS_* code of each Gauss point: ACTIVE,
                            INACTIVE (held: converged inside element 2, no force or
                            w_l = 0), OUTSIDE, DEGENERATE (d = 0), NOT_CONVERGED, or
                            ``_line_kernels.STATUS_FAR_ANGLE`` (not projected: its
                            tangent is at least α2 from every tangent of element 2;
                            ḡ = +∞, η = NaN)
    """

    active: np.ndarray
    residual: np.ndarray
    tangent: np.ndarray
    gap: np.ndarray
    eta: np.ndarray
    weight: np.ndarray
    line_force: np.ndarray
    potential: np.ndarray
    normal_next: np.ndarray
    point1: np.ndarray
    point2: np.ndarray
    status: np.ndarray

    @property
    def held(self):
        """(m, n) Gauss points with a closest point on element 2 in its domain."""
        return np.isin(self.status, _HELD)

    @property
    def weighted(self):
        """(m, n) held Gauss points with w_l > 0: the contact points line contact has."""
        return self.held & (self.weight > 0.0)


class LineRule(NamedTuple):
    """Gauss–Legendre points on element 1, the shift angles (radians) and the factor c."""

    xi: np.ndarray
    weights: np.ndarray
    shift_angles: tuple
    penalty_factor: float

    @classmethod
    def of(cls, gauss_points, shift_angles_deg, penalty_factor):
        xi, w = np.polynomial.legendre.leggauss(int(gauss_points))
        return cls(xi, w, tuple(np.radians(a) for a in shift_angles_deg), float(penalty_factor))

    def point_weight(self, cos_angle):
        """w_p = 1 − w_l(α) of point contact at its closest points (|cos α| per pair)."""
        c1, c2 = np.cos(self.shift_angles)
        return _k.point_weights(np.ascontiguousarray(cos_angle, dtype=np.float64), c1, c2)


def evaluate_line_pairs(xt1, l1, xt2, l2, R1, R2, rule, *, law, params, n_prev=None,
                        has_prev=None, history_eta=None, use_history=False, eta0=None,
                        closed2=False):
    """Line contact of m element pairs.

    xt1, xt2 : (m, 12) centerline DOFs of elements 1 and 2; l1, l2, R1, R2 (m,) or scalars.
    rule : ``LineRule``. law, params : penalty law id and parameters (ε_p first).
    n_prev, has_prev : (m, n, 3) history normals of the Gauss points and (m, n) whether
        each has one, used with ``use_history``; history_eta (m, n) the η where each was
        taken (NaN: unknown). eta0 : (m, n) warm starts (NaN: none).
    closed2 : (m,) whether element 2 is the last of its wire (closed ownership interval).
    """
    xt1 = np.ascontiguousarray(xt1, dtype=np.float64).reshape(-1, 12)
    xt2 = np.ascontiguousarray(xt2, dtype=np.float64).reshape(-1, 12)
    m, n = xt1.shape[0], rule.xi.size

    def per_pair(v, dtype=np.float64):
        return np.ascontiguousarray(np.broadcast_to(np.asarray(v, dtype=dtype), (m,)))

    if n_prev is None or not use_history:
        n_prev = np.zeros((m, n, 3))
        use_prev = np.zeros((m, n), dtype=np.bool_)
    else:
        n_prev = np.ascontiguousarray(n_prev, dtype=np.float64).reshape(m, n, 3)
        use_prev = (np.ones((m, n), dtype=np.bool_) if has_prev is None
                    else np.ascontiguousarray(has_prev, dtype=np.bool_).reshape(m, n))
    def per_point(v):
        return (np.full((m, n), np.nan) if v is None
                else np.ascontiguousarray(v, dtype=np.float64).reshape(m, n))

    eta0, history_eta = per_point(eta0), per_point(history_eta)
    l1, l2 = per_pair(l1), per_pair(l2)
    c1, c2 = np.cos(rule.shift_angles)
    out = np.empty((m, n, 17))
    params = np.ascontiguousarray(params, dtype=np.float64)
    _k.line_states_kernel(xt1, l1, xt2, l2, per_pair(R1), per_pair(R2), n_prev, use_prev,
                          history_eta, int(law), params, eta0, per_pair(closed2, np.bool_), rule.xi,
                          c1, c2, out)
    status = out[:, :, 5].astype(np.int64)
    active = np.flatnonzero((status == STATUS_ACTIVE).any(axis=1))
    scale = 0.5 * rule.penalty_factor * rule.weights
    res = np.empty((active.size, 24))
    tan = np.empty((active.size, 24, 24))
    _k.line_residual_tangent_kernel(xt1, l1, xt2, l2, rule.xi, scale, out, active, res, tan)
    weight = out[:, :, 6]
    return LineResult(
        active=active, residual=res, tangent=tan, gap=out[:, :, 0].copy(),
        eta=out[:, :, 1].copy(), weight=weight.copy(),
        line_force=weight * rule.penalty_factor / l1[:, None] * out[:, :, 2],
        potential=(scale * weight * out[:, :, 3]).sum(axis=1),
        normal_next=out[:, :, 8:11].copy(), point1=out[:, :, 11:14].copy(),
        point2=out[:, :, 14:17].copy(), status=status)
