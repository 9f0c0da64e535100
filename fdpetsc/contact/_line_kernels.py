"""Numba kernels of penalty line contact between two Hermite beam elements.

Where two wires lie along each other their distance has no unique closest point (its valley
along the wires is flat), so point contact (``_kernels``) has no force where it is needed,
or a point that jumps along the valley from one Newton iterate to the next. Line contact
integrates the penalty along beam 1 instead (the line-to-line formulation of Meier, Popp
and Wall's all-angle beam contact, which 4C uses below a shift angle): at each Gauss point
ξ_i of element 1, the closest point η_i on element 2 of the fixed point r1(ξ_i) (unilateral
projection, 1-D Newton on p(η) = −Δr · r2,η = 0, H_22 = r2,η · r2,η − Δr · r2,ηη) gives

    Δr_i = r1(ξ_i) − r2(η_i),   d_i = |Δr_i|,   ḡ_i = s_i d_i − R1 − R2,

with s_i = sign(n_i · n_prev,i) from the Gauss point's own history normal (taken at its
history η; ``_kernels.signed_gap``), where d_i ≤ R1 + R2 (s_i = +1 farther). Wires pass
through each other only where they touch; a Gauss point away from the crossing of two wires
at an angle α has an offset mostly along the surface, and a crossing that slides past it
within one step turns its normal over while the wires stay on their sides (the full PED at
λ = 0.260: ḡ = −147 µm at d = 117 µm for 20 steps, an attraction of the wires). With the
history kept only where d ≤ R1 + R2 too (``term``), a slide turns no normal over unless
the wires overlap by more than 1 − 1/√2 of R1 + R2. The potential is

    Π_l = Σ_i (l1 / 2) W_i  w_l(α_i)  (c / l1) Φ(ḡ_i)  =  Σ_i (c / 2) W_i w_l(α_i) Φ(ḡ_i),

Φ the pair's penalty law with ε_p, c the ``penalty_factor``: the line penalty is c ε_p per
element length, so a uniform overlap δ along one element carries c times the point-contact
force ε_p δ. α_i is the angle between the tangents r1,ξ(ξ_i) and r2,η(η_i), and the cosine
blending of the all-angle formulation between the shift angles α1 < α2

    w_l(α) = 1 (α ≤ α1),   ½ (1 + cos(π (α − α1) / (α2 − α1))) (α1 < α < α2),   0 (α ≥ α2)

hands the contact to point contact, which is weighted by w_p = 1 − w_l(α) at its closest
point. Residual and tangent of each Gauss point are those of point contact with ξ held
fixed (``_kernels.residual_tangent`` with ``xi_fixed``): η drops out of the first variation
because p = 0, and its derivative H_22⁻¹ B_2 enters the second. The weights w_l are held
constant in residual and tangent: the residual is Σ_j (c/2) W_j w_l Φ'(ḡ_j) ∂ḡ_j/∂q, the
gradient of Π_l outside the blending interval; inside it, where w_l varies, it is not, and
its tangent omits Φ' ∂ḡ/∂q ⊗ ∂w_l/∂q, which would make it unsymmetric. Newton converges
linearly there, to the zero of this residual. The Gauss point's projection, like the
point's (``_kernels.project``), keeps the first start converging inside element 2.

Most pairs of a braid cross at large angles, where w_l = 0 at every Gauss point: a Gauss
point is projected only if its tangent may be closer than α2 to one of element 2
(``far_from_cones``). The tangent of a cubic Hermite element is a non-negative combination
of the three control vectors of its hodograph (the Bézier form of dr/ds, s ∈ [0, l]),

    dr/ds = (1 − u)² t_a + 2u (1 − u) (3 (x_b − x_a) / l − t_a − t_b) + u² t_b,   u = s/l,

and on a piece [u0, u1] of the element of the three blossoms b(u0, u0), b(u0, u1),
b(u1, u1) of that quadratic. Every tangent direction of a piece lies in the circular cone
around the normalized sum of their unit vectors, of half-angle ρ the largest angle from that
axis to one of them. A Gauss point whose tangent t1 makes an angle (as lines, in [0, π/2])
of at least α2 + ρ with the axis of every piece of element 2 (less ``CONE_MARGIN``) can
carry no line contact wherever it projects: it is reported FAR_ANGLE without a projection.
A PED element (0.19 mm) turns its tangent by up to 13°; ``CONE_PIECES`` pieces bound its
tangents to within ≈ 2°, against the 12° between the braid's 42° crossings and α2 = 30°.
"""
import numba as nb
import numpy as np

from fdpetsc.beam._hermite import evaluate, evaluate_into
from fdpetsc.contact._kernels import (
    D_REL_TOL,
    DET_TOL,
    INC_TOL,
    MAX_ITER,
    RES_TOL,
    STATUS_ACTIVE,
    STATUS_DEGENERATE,
    STATUS_INACTIVE,
    STATUS_NOT_CONVERGED,
    STATUS_OUTSIDE,
    XI_BOUND,
    XI_NODE_TOL,
    at_point,
    owns,
    residual_tangent,
    signed_gap,
)
from fdpetsc.penalty_laws import penalty_law

# A Gauss point whose tangent is at least α2 from every tangent of element 2: not projected,
# no weight (``far_from_cones``). Line contact only: point contact never reports it.
STATUS_FAR_ANGLE = 6
# Pieces of element 2 bounded by their own tangent cones (``tangent_cones``).
CONE_PIECES = 4
# Radians given away in ``far_from_cones``: the projection may land 1e-9 of the parameter
# range past element 2's node (XI_NODE_TOL), where the tangent leaves the cones by O(1e-9).
CONE_MARGIN = 1e-6


@nb.njit(cache=True)
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@nb.njit(cache=True)
def line_weight(cos_angle, cos1, cos2):
    """w_l of the module docstring from |cos α| and the cosines of the shift angles α1 < α2."""
    c = min(abs(cos_angle), 1.0)
    if c >= cos1:
        return 1.0
    if c <= cos2:
        return 0.0
    a = np.arccos(c)
    a1 = np.arccos(cos1)
    a2 = np.arccos(cos2)
    return 0.5 * (1.0 + np.cos(np.pi * (a - a1) / (a2 - a1)))


@nb.njit(cache=True)
def point_weights(cos_angle, cos1, cos2):
    """w_p = 1 − w_l(α) of point contact for an array of |cos α|."""
    out = np.empty(cos_angle.shape[0])
    for i in range(cos_angle.shape[0]):
        out[i] = 1.0 - line_weight(cos_angle[i], cos1, cos2)
    return out


@nb.njit(cache=True)
def _project_point(r1, xt2, l2, eta, dscale, work):
    """Newton on p(η) = −(r1 − r2(η)) · r2,η = 0 from η; Gauss–Newton (H_22 → |r2,η|²) where
    the curvature term makes H_22 non-positive; ``work`` rows 0–6 (4 wide) space for its
    points and weights. Returns (η, code), code ACTIVE (a converged minimum), OUTSIDE (left the
    XI_BOUND box) or NOT_CONVERGED."""
    w = work[:3]
    r2, r2x, r2xx, dr = work[3, :3], work[4, :3], work[5, :3], work[6, :3]
    for _ in range(MAX_ITER):
        evaluate_into(xt2, l2, eta, w, r2, r2x, r2xx)
        for c in range(3):
            dr[c] = r1[c] - r2[c]
        a2 = _dot(r2x, r2x)
        p = -_dot(dr, r2x)
        h = a2 - _dot(dr, r2xx)
        minimum = h > DET_TOL * a2
        if not minimum:
            h = a2
        deta = -p / h
        eta += deta
        d = max(np.sqrt(_dot(dr, dr)), dscale)
        if abs(p) / (np.sqrt(a2) * d) < RES_TOL and abs(deta) < INC_TOL:
            return eta, STATUS_ACTIVE if minimum else STATUS_NOT_CONVERGED
        if abs(eta) > XI_BOUND:
            return eta, STATUS_OUTSIDE
    return eta, STATUS_NOT_CONVERGED


@nb.njit(cache=True)
def _chord_parameter(r1, xt2):
    """η ∈ [−1, 1] of the point of element 2's chord closest to r1."""
    a = np.empty(3)
    w = np.empty(3)
    for c in range(3):
        a[c] = 0.5 * (xt2[6 + c] - xt2[c])
        w[c] = r1[c] - 0.5 * (xt2[c] + xt2[6 + c])
    aa = _dot(a, a)
    if aa == 0.0:
        return 0.0
    return min(max(_dot(a, w) / aa, -1.0), 1.0)


@nb.njit(cache=True)
def _gauss_point_state(xt1, l1, xt2, l2, xi, R1, R2, n_prev, use_prev, eta_hist, law,
                       params, eta0, closed2, cos1, cos2, axes2, rho2, work, out):
    """Projection, gap, status, weight and law values of one Gauss point into ``out``:
    [ḡ, η, f = −Φ', Φ, s, status, w_l, Φ'', n_next (3), r1 (3), r2 (3)]; FAR_ANGLE
    (ḡ = +∞, η = NaN, w_l = 0) if its tangent is far from element 2's cones (axes2, rho2);
    ``work`` (10, 4): rows 0–6 the projection's (``_project_point``), 7–9 r1(ξ) and its
    derivatives (every Gauss point is evaluated, most are then skipped: no allocation)."""
    r1, r1x, r1xx = work[7, :3], work[8, :3], work[9, :3]
    evaluate_into(xt1, l1, xi, work[:3], r1, r1x, r1xx)
    if far_from_cones(r1x, axes2, rho2, np.arccos(cos2)):
        out[:] = 0.0
        out[0] = np.inf
        out[1] = np.nan
        out[5] = float(STATUS_FAR_ANGLE)
        out[11:14] = r1
        return
    dscale = D_REL_TOL * (l1 + l2)
    chord = _chord_parameter(r1, xt2)
    status = STATUS_NOT_CONVERGED
    eta = chord
    seen_outside = False
    for k in range(5):  # inside element 2 first, as ``_kernels.project``
        start = (eta0, chord, 0.0, -1.0, 1.0)[k]
        if not np.isfinite(start):
            continue
        e, code = _project_point(r1, xt2, l2, start, dscale, work)
        if code == STATUS_ACTIVE:
            if abs(e) <= 1.0 + XI_NODE_TOL:
                eta, status = e, STATUS_ACTIVE
                break
            if status != STATUS_ACTIVE:
                eta, status = e, STATUS_ACTIVE
        seen_outside |= code == STATUS_OUTSIDE
    if status != STATUS_ACTIVE and seen_outside:
        status = STATUS_OUTSIDE
    r2, r2x, _ = evaluate(xt2, l2, eta)
    dr = r1 - r2
    touching = _dot(dr, dr) <= (R1 + R2) ** 2
    g, n, s, has_normal = signed_gap(dr, R1, R2, n_prev, use_prev,
                                     at_point(eta, eta_hist) and touching, dscale)
    if status == STATUS_ACTIVE and not has_normal:
        status = STATUS_DEGENERATE
    if status == STATUS_ACTIVE and not owns(eta, closed2):
        status = STATUS_OUTSIDE
    w = 0.0
    phi, dphi, ddphi = 0.0, 0.0, 0.0
    if status == STATUS_ACTIVE:
        w = line_weight(_dot(r1x, r2x) / np.sqrt(_dot(r1x, r1x) * _dot(r2x, r2x)), cos1, cos2)
        phi, dphi, ddphi = penalty_law(law, params, g)
        if w == 0.0 or (dphi == 0.0 and ddphi == 0.0):
            status = STATUS_INACTIVE
    for k, v in enumerate((g, eta, -dphi, phi, s, float(status), w, ddphi)):
        out[k] = v
    out[8:11] = s * n
    out[11:14] = r1
    out[14:17] = r2


@nb.njit(cache=True)
def tangent_cones(xt, l_e, pieces):
    """(axes (pieces, 3), ρ (pieces,)) of cones holding the tangents of the element's equal
    pieces in u (module docstring); ρ = π: no bound."""
    c = np.empty((3, 3))
    for k in range(3):
        c[0, k] = xt[3 + k]
        c[1, k] = 3.0 * (xt[6 + k] - xt[k]) / l_e - xt[3 + k] - xt[9 + k]
        c[2, k] = xt[9 + k]
    axes = np.zeros((pieces, 3))
    rho = np.zeros(pieces)
    b = np.empty((3, 3))
    for p in range(pieces):
        u0, u1 = p / pieces, (p + 1) / pieces
        for i in range(3):
            s, t = (u0, u0) if i == 0 else ((u0, u1) if i == 1 else (u1, u1))
            for k in range(3):
                b[i, k] = ((1.0 - s) * (1.0 - t) * c[0, k]
                           + ((1.0 - s) * t + s * (1.0 - t)) * c[1, k] + s * t * c[2, k])
        for i in range(3):
            norm = np.sqrt(_dot(b[i], b[i]))
            if norm > 0.0:
                b[i] /= norm
                axes[p] += b[i]
        norm = np.sqrt(_dot(axes[p], axes[p]))
        if norm == 0.0:
            rho[p] = np.pi
            continue
        axes[p] /= norm
        for i in range(3):
            if _dot(b[i], b[i]) > 0.0:
                cosine = _dot(axes[p], b[i])
                rho[p] = np.pi if cosine <= 0.0 else max(rho[p], np.arccos(min(cosine, 1.0)))
    return axes, rho


@nb.njit(cache=True)
def far_from_cones(t1, axes, rho, angle2):
    """Whether the direction t1 makes an angle (as lines) of at least ``angle2`` with every
    direction in the cones (``tangent_cones``)."""
    n1 = np.sqrt(_dot(t1, t1))
    for p in range(rho.shape[0]):
        line_angle = np.arccos(min(abs(_dot(t1, axes[p])) / n1, 1.0))
        if line_angle - rho[p] < angle2 - CONE_MARGIN:
            return False
    return True


@nb.njit(cache=True)
def line_states_kernel(xt1, l1, xt2, l2, R1, R2, n_prev, use_prev, eta_hist, law, params,
                       eta0, closed2, gauss_xi, cos1, cos2, out):
    """``_gauss_point_state`` of every Gauss point ``gauss_xi`` (n,) of m pairs:
    n_prev (m, n, 3), use_prev, eta_hist, eta0 (m, n), out (m, n, 17)."""
    work = np.empty((10, 4))
    for i in range(xt1.shape[0]):
        axes2, rho2 = tangent_cones(xt2[i], l2[i], CONE_PIECES)
        for j in range(gauss_xi.shape[0]):
            _gauss_point_state(xt1[i], l1[i], xt2[i], l2[i], gauss_xi[j], R1[i], R2[i],
                               n_prev[i, j], use_prev[i, j], eta_hist[i, j], law, params,
                               eta0[i, j], closed2[i], cos1, cos2, axes2, rho2, work,
                               out[i, j])


@nb.njit(cache=True)
def line_residual_tangent_kernel(xt1, l1, xt2, l2, gauss_xi, scale, out, active, res, tan):
    """Residual (k, 24) and tangent (k, 24, 24) of the pairs ``active`` (k,): the sum over
    their active Gauss points j of scale_j w_l Φ' s ∂d/∂q and its tangent (module
    docstring), scale_j = (c / 2) W_j."""
    r = np.empty(24)
    t = np.empty((24, 24))
    for k in range(active.shape[0]):
        i = active[k]
        res[k] = 0.0
        tan[k] = 0.0
        for j in range(gauss_xi.shape[0]):
            o = out[i, j]
            if int(o[5]) != STATUS_ACTIVE:
                continue
            residual_tangent(xt1[i], l1[i], xt2[i], l2[i], gauss_xi[j], o[1], o[4], -o[2],
                             o[7], r, t, True)
            f = scale[j] * o[6]
            for p in range(24):
                res[k, p] += f * r[p]
                for q in range(24):
                    tan[k, p, q] += f * t[p, q]
