"""Numba kernels of penalty point contact between two Hermite beam elements (narrow phase).

Notation follows the paper's section "Penalty-based beam-to-beam contact formulation":
beam 1 and beam 2 with centerlines r1(ξ), r2(η) (``fdpetsc.beam._hermite``), radii R1, R2,
the pair's DOFs q = [xt1 (12), xt2 (12)], xt = [x_a, t_a, x_b, t_b].

Closest-point projection (CPP). With Δr = r1(ξ) − r2(η), the orthogonality conditions

    p(ξ, η) = [ Δr · r1,ξ ,  −Δr · r2,η ] = 0

are the gradient of f = ½ |Δr|², so Newton uses the Hessian

    H = [[ r1,ξ·r1,ξ + Δr·r1,ξξ ,  −r1,ξ·r2,η          ],
         [ −r1,ξ·r2,η           ,   r2,η·r2,η − Δr·r2,ηη ]].

Gap and history normal. d_bb = |Δr|, n = Δr / d_bb,
g_bb = d_bb − R1 − R2, and with a history normal n_prev the enhanced gap

    ḡ = s d_bb − R1 − R2,   s = sign(n · n_prev)   (s = +1 without history or if n·n_prev = 0),

the history normal applying only at the point where it was taken (within HISTORY_REACH of
its parameters, ``signed_gap``).

Penalty potential Π = Φ(ḡ); linear law (the paper's) Φ = ½ ε_p ⟨ḡ⟩², ⟨ḡ⟩ = min(ḡ, 0).

Residual and consistent tangent. Because p = 0 at the CPP, ξ and η drop out of the first
variation: ∂d/∂q = Gᵀ n with G = ∂Δr/∂q|_(ξ,η) = [N(ξ) ⊗ I, −N(η) ⊗ I] (3×24). The second
derivative follows from the implicit function theorem, dp = B dq + H d(ξ, η) = 0 with
B = ∂p/∂q|_(ξ,η) (2×24), and is the envelope formula of min f:

    ∂²d/∂q² = ( Gᵀ (I − n nᵀ) G − Bᵀ H⁻¹ B ) / d,
    B_1 = Gᵀ r1,ξ + [N,ξ(ξ)ᵀ Δr ; 0],   B_2 = −Gᵀ r2,η − [0 ; N,η(η)ᵀ Δr],

which contains the projection-parameter derivatives (H⁻¹ B) and the centerline second
derivatives (inside H). Then

    residual  r_c = Φ'(ḡ) s ∂d/∂q                    (= ∂Π/∂q; the contact force is −r_c)
    tangent   K_c = Φ''(ḡ) ∂d/∂q ⊗ ∂d/∂q + Φ'(ḡ) s ∂²d/∂q²

and the contact force magnitude is f_c = −Φ'(ḡ) (= −ε_p ⟨ḡ⟩ ≥ 0 for the linear law).
"""
import numba as nb
import numpy as np

from fdpetsc.beam._hermite import evaluate, evaluate_into, shape
from fdpetsc.penalty_laws import LAW_LINEAR, LAW_LINEAR_QUADRATIC, penalty_law  # noqa: F401

# Status codes of a pair. Only ACTIVE pairs contribute residual and tangent.
STATUS_ACTIVE = 0  # converged, owned, ḡ ≤ 0 (the paper activates the penalty at ḡ ≤ 0)
STATUS_INACTIVE = 1  # converged, owned, Φ' = Φ'' = 0 (ḡ > 0 for the linear law)
STATUS_OUTSIDE = 2  # CPP outside this pair's half-open parameter domain (a neighbour owns it)
STATUS_DEGENERATE = 3  # (near) parallel tangents or d_bb = 0: no unique projection / normal
STATUS_NOT_CONVERGED = 4  # no start point converged within MAX_ITER
# Converged, not owned, within NEAR_REACH of the element. Internal: ``pairs.evaluate_pairs``
# reports it OUTSIDE with ``near`` set.
STATUS_NEAR = 5


MAX_ITER = 50
RES_TOL = 1e-6  # max_i |p_i| / (|r_i,ξ| d_bb): cosine between Δr and each tangent
INC_TOL = 1e-10  # |Δξ|, |Δη| of the last Newton step
# det(H) / (|r1,ξ|² |r2,η|²) is sin²(angle between the tangents) for straight elements and
# scale-free, unlike 4C's raw det(H) < 1e-12. 1e-8 is an angle of 0.0057°: below it H⁻¹
# (and with it the tangent) is amplified by > 1e8. At a converged point negative values (a
# saddle, not a minimum of the distance) are degenerate too; during the iteration they mean
# a Gauss–Newton step (``_newton``).
DET_TOL = 1e-8
# Newton iterates leaving |ξ|, |η| ≤ XI_BOUND are stopped: the CPP is then far outside the
# element and the cubic extrapolated beyond its element means nothing.
XI_BOUND = 3.0
# Ownership: an element claims ξ ∈ [−1 − XI_NODE_TOL, 1 − XI_NODE_TOL), the last element of a
# wire the closed [−1 − XI_NODE_TOL, 1 + XI_NODE_TOL]. Moving the switch point by 1e-9 off
# the node makes a crossing exactly at a node (ξ = 1 ± round-off on one element, −1 ±
# round-off on the next) belong to the element starting there, whatever the round-off.
XI_NODE_TOL = 1e-9
# How far past its element (in ξ, η) a converged CPP is handed to the neighbouring
# element(s) (``pairs.evaluate_element_pairs``): a pair's projection finds one stationary
# point of the distance; where the wires of a crossing are bent around each other one
# element pair can hold two (the full PED at a tube corner: minima 0.13 mm apart on both
# wires, 2.54 and 2.65 µm gaps, at a 22° crossing). The one next to a node may then be
# found only by the pair across the node, outside its element (η = 1.003 there, η = 1.25 at
# λ = 0.147); dropped, it has no force and no stiffness, the next Newton step drives the
# wires into each other there, and Newton cycles. The whole neighbouring element: the
# point is only the start of the projection on the neighbour, whose converged minima are
# genuine contact points wherever it started.
NEAR_REACH = 1.0
# A point within this of the history's point (in ξ and η) is the history's point
# (``signed_gap``): a crossing moves little while the wires pass through each other, and a
# pair of wires bent around each other can have its normal turned by 90° 1.8 of the
# parameter range away (the full PED at λ = 0.2379).
HISTORY_REACH = 0.5
# Points of two pairs on the same two wires closer than this fraction of the element
# length on both wires are the same point (``pairs.evaluate_element_pairs``, which also
# takes points within R1 + R2 for one contact).
SAME_POINT_TOL = 0.05
# d_bb below this fraction of the element lengths: the normal is undefined (centerlines
# intersect), treated as degenerate.
D_REL_TOL = 1e-13


@nb.njit(cache=True)
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@nb.njit(cache=True)
def chord_start(xt1, xt2):
    """(ξ, η) ∈ [−1, 1]² of the closest points of the chords x_a→x_b (lines, clipped)."""
    a = np.empty(3)
    b = np.empty(3)
    w = np.empty(3)
    for c in range(3):
        a[c] = 0.5 * (xt1[6 + c] - xt1[c])  # dr/dξ of the chord of beam 1
        b[c] = 0.5 * (xt2[6 + c] - xt2[c])
        w[c] = 0.5 * (xt1[c] + xt1[6 + c]) - 0.5 * (xt2[c] + xt2[6 + c])  # midpoint offset
    aa = _dot(a, a)
    bb = _dot(b, b)
    ab = _dot(a, b)
    det = aa * bb - ab * ab
    if det <= DET_TOL * aa * bb:
        return 0.0, 0.0
    aw = _dot(a, w)
    bw = _dot(b, w)
    xi = (ab * bw - bb * aw) / det
    eta = (aa * bw - ab * aw) / det
    return min(max(xi, -1.0), 1.0), min(max(eta, -1.0), 1.0)


@nb.njit(cache=True)
def _newton(xt1, l1, xt2, l2, xi, eta, dscale, work):
    """Newton on p(ξ, η) = 0 from one start point; ``work`` (10, 4) space for the points
    and weights (``project``'s, reused by every start).

    Returns (ξ, η, code, iterations), code ∈ {ACTIVE (= converged), OUTSIDE (left the
    XI_BOUND box), DEGENERATE (det test failed), NOT_CONVERGED}.
    """
    w = work[:3]
    r1, r1x, r1xx = work[3, :3], work[4, :3], work[5, :3]
    r2, r2x, r2xx = work[6, :3], work[7, :3], work[8, :3]
    dr = work[9, :3]
    for it in range(MAX_ITER):
        evaluate_into(xt1, l1, xi, w, r1, r1x, r1xx)
        evaluate_into(xt2, l2, eta, w, r2, r2x, r2xx)
        for c in range(3):
            dr[c] = r1[c] - r2[c]
        p1 = _dot(dr, r1x)
        p2 = -_dot(dr, r2x)
        a1 = _dot(r1x, r1x)
        a2 = _dot(r2x, r2x)
        h11 = a1 + _dot(dr, r1xx)
        h12 = -_dot(r1x, r2x)
        h22 = a2 - _dot(dr, r2xx)
        det = h11 * h22 - h12 * h12
        minimum = det >= DET_TOL * a1 * a2
        if not minimum:
            # Gauss–Newton (the curvature terms dropped): positive definite unless the
            # tangents are parallel, so it still descends where curved wires make H
            # indefinite away from the minimum (bent PED crossings lost their contact here).
            h11, h22 = a1, a2
            det = a1 * a2 - h12 * h12
            if det < DET_TOL * a1 * a2:
                return xi, eta, STATUS_DEGENERATE, it + 1
        dxi = -(h22 * p1 - h12 * p2) / det
        deta = -(h11 * p2 - h12 * p1) / det
        xi += dxi
        eta += deta
        d = max(np.sqrt(_dot(dr, dr)), dscale)
        res = max(abs(p1) / np.sqrt(a1), abs(p2) / np.sqrt(a2)) / d
        if res < RES_TOL and abs(dxi) < INC_TOL and abs(deta) < INC_TOL:
            return xi, eta, STATUS_ACTIVE if minimum else STATUS_DEGENERATE, it + 1
        if abs(xi) > XI_BOUND or abs(eta) > XI_BOUND:
            return xi, eta, STATUS_OUTSIDE, it + 1
    return xi, eta, STATUS_NOT_CONVERGED, MAX_ITER


@nb.njit(cache=True)
def project(xt1, l1, xt2, l2, xi0, eta0):
    """Closest-point projection with 4C's sequence of start points.

    Start points, in order: the given (ξ0, η0) if both are finite (warm start, e.g. the last
    step's CPP), the chords' closest points, the midpoints (0, 0), then the other
    combinations of {−1, 0, 1}². The first start converging inside both elements wins, else
    the first converged one (outside them): a warm start that converges to a stationary
    point outside the elements keeps it from one iterate to the next, while a minimum
    inside them, which the next start would find, goes unseen (the full PED at λ = 0.2379:
    ξ, η = −2.09, 2.17 from the warm start, 0.38, −0.24 inside, found only when the
    neighbouring pair handed it over, in every other iterate). Returns (ξ, η, code,
    total Newton iterations); when none converges, (ξ, η) is the chord start point and the
    code is DEGENERATE if any start failed the det test, else OUTSIDE if any left the box,
    else NOT_CONVERGED.
    """
    dscale = D_REL_TOL * (l1 + l2)
    xc, ec = chord_start(xt1, xt2)
    starts = np.empty((11, 2))
    k = 0
    if np.isfinite(xi0) and np.isfinite(eta0):
        starts[k, 0] = xi0
        starts[k, 1] = eta0
        k += 1
    starts[k, 0] = xc
    starts[k, 1] = ec
    k += 1
    for a in (0.0, -1.0, 1.0):
        for b in (0.0, -1.0, 1.0):
            starts[k, 0] = a
            starts[k, 1] = b
            k += 1
    work = np.empty((10, 4))
    total = 0
    seen_degenerate = False
    seen_outside = False
    found = False
    xf, ef = 0.0, 0.0
    for i in range(k):
        xi, eta, code, its = _newton(xt1, l1, xt2, l2, starts[i, 0], starts[i, 1], dscale,
                                     work)
        total += its
        if code == STATUS_ACTIVE:
            if abs(xi) <= 1.0 + XI_NODE_TOL and abs(eta) <= 1.0 + XI_NODE_TOL:
                return xi, eta, STATUS_ACTIVE, total
            if not found:
                found, xf, ef = True, xi, eta
        seen_degenerate |= code == STATUS_DEGENERATE
        seen_outside |= code == STATUS_OUTSIDE
    if found:
        return xf, ef, STATUS_ACTIVE, total
    if seen_degenerate:
        code = STATUS_DEGENERATE
    elif seen_outside:
        code = STATUS_OUTSIDE
    else:
        code = STATUS_NOT_CONVERGED
    return xc, ec, code, total


@nb.njit(cache=True)
def owns(xi, closed):
    """Half-open ownership test of one parameter (see XI_NODE_TOL)."""
    if xi < -1.0 - XI_NODE_TOL:
        return False
    if closed:
        return xi <= 1.0 + XI_NODE_TOL
    return xi < 1.0 - XI_NODE_TOL


@nb.njit(cache=True)
def signed_gap(dr, R1, R2, n_prev, use_prev, at_history, dscale):
    """(ḡ, n, s, whether n exists) of the offset Δr of two centerline points: n = Δr / d
    (zero for d ≤ dscale), s = sign(n · n_prev) with a history (use_prev) taken at this
    point (``at_history``), else +1, and ḡ = s d − R1 − R2. A history normal taken at
    another point says nothing about this one (the full PED at λ = 0.2379: a minimum found
    inside the elements of a pair whose history point lay 1.8 of the parameter range away,
    its centerlines 41.5 µm apart, got ḡ = −71.5 µm and 32 N); wires pass through each other
    where they cross, continuously, so a crossing is seen at the point that had the history."""
    d = np.sqrt(_dot(dr, dr))
    n = np.zeros(3)
    if d > dscale:
        n = dr / d
    s = 1.0
    if use_prev and at_history and _dot(n, n_prev) < 0.0:
        s = -1.0
    return s * d - R1 - R2, n, s, d > dscale


@nb.njit(cache=True)
def at_point(p, p_hist):
    """Whether the parameter p is within HISTORY_REACH of the history's p_hist (true when
    that is unknown, NaN)."""
    return not np.isfinite(p_hist) or abs(p - p_hist) <= HISTORY_REACH


@nb.njit(cache=True)
def _pair_state(xt1, l1, xt2, l2, R1, R2, n_prev, use_prev, hist, law, params, xi0, eta0,
                closed1, closed2, scal, vec):
    """Projection, gap, status and law values of one pair, written to its scal/vec rows.

    scal = [ḡ, ξ, η, f_c = −Φ', Φ, s, status, iterations, Φ''], vec = [n, s n, r1, r2].
    """
    xi, eta, status, its = project(xt1, l1, xt2, l2, xi0, eta0)
    r1 = evaluate(xt1, l1, xi)[0]
    r2 = evaluate(xt2, l2, eta)[0]
    g, n, s, has_normal = signed_gap(r1 - r2, R1, R2, n_prev, use_prev,
                                     at_point(xi, hist[0]) and at_point(eta, hist[1]),
                                     D_REL_TOL * (l1 + l2))
    if status == STATUS_ACTIVE and not has_normal:
        status = STATUS_DEGENERATE
    if status == STATUS_ACTIVE:
        if not (owns(xi, closed1) and owns(eta, closed2)):
            near = abs(xi) <= 1.0 + NEAR_REACH and abs(eta) <= 1.0 + NEAR_REACH
            status = STATUS_NEAR if near else STATUS_OUTSIDE
    phi, dphi, ddphi = 0.0, 0.0, 0.0
    if status == STATUS_ACTIVE:
        phi, dphi, ddphi = penalty_law(law, params, g)
        if status == STATUS_ACTIVE and ddphi == 0.0 and dphi == 0.0:
            status = STATUS_INACTIVE
    scal[0] = g
    scal[1] = xi
    scal[2] = eta
    scal[3] = -dphi
    scal[4] = phi
    scal[5] = s
    scal[6] = status
    scal[7] = its
    scal[8] = ddphi
    for c in range(3):
        vec[c] = n[c]
        vec[3 + c] = s * n[c]
        vec[6 + c] = r1[c]
        vec[9 + c] = r2[c]


@nb.njit(cache=True)
def residual_tangent(xt1, l1, xt2, l2, xi, eta, s, dphi, ddphi, res, tan, xi_fixed):
    """r_c = Φ' s Gᵀn and K_c = Φ'' GᵀnnᵀG + Φ' s (GᵀPG − BᵀH⁻¹B)/d (module docstring).

    With ``xi_fixed`` ξ is a material point of beam 1 (a Gauss point of line contact,
    ``_line_kernels``) and only η is projected: p = −Δr · r2,η = 0 alone, so H⁻¹ keeps only
    1/H_22 and B only B_2."""
    r1, r1x, r1xx = evaluate(xt1, l1, xi)
    r2, r2x, r2xx = evaluate(xt2, l2, eta)
    dr = r1 - r2
    d = np.sqrt(_dot(dr, dr))
    n = dr / d
    N1, dN1, _ = shape(xi, l1)
    N2, dN2, _ = shape(eta, l2)
    # c_j: weight of DOF block j (3 DOFs) in Δr; e_j: weight in ∂(r1,ξ) resp. −∂(r2,η).
    c = np.empty(8)
    e = np.empty(8)
    for j in range(4):
        c[j] = N1[j]
        c[4 + j] = -N2[j]
        e[j] = dN1[j]
        e[4 + j] = -dN2[j]
    h11 = _dot(r1x, r1x) + _dot(dr, r1xx)
    h12 = -_dot(r1x, r2x)
    h22 = _dot(r2x, r2x) - _dot(dr, r2xx)
    if xi_fixed:
        i11, i12, i22 = 0.0, 0.0, 1.0 / h22
    else:
        det = h11 * h22 - h12 * h12
        i11 = h22 / det
        i12 = -h12 / det
        i22 = h11 / det
    dd = np.empty(24)
    B1 = np.empty(24)
    B2 = np.empty(24)
    for j in range(8):
        for k in range(3):
            q = 3 * j + k
            dd[q] = c[j] * n[k]
            # B_1 = Gᵀ r1,ξ + [N,ξᵀ Δr; 0],  B_2 = −Gᵀ r2,η − [0; N,ηᵀ Δr]
            B1[q] = c[j] * r1x[k] + (e[j] * dr[k] if j < 4 else 0.0)
            B2[q] = -c[j] * r2x[k] + (e[j] * dr[k] if j >= 4 else 0.0)
    P = np.empty((3, 3))
    for a in range(3):
        for b in range(3):
            P[a, b] = (1.0 if a == b else 0.0) - n[a] * n[b]
    w = dphi * s / d
    for q in range(24):
        res[q] = dphi * s * dd[q]
    for i in range(8):
        for a in range(3):
            p = 3 * i + a
            for j in range(8):
                cc = c[i] * c[j]
                for b in range(3):
                    q = 3 * j + b
                    bhb = (B1[p] * (i11 * B1[q] + i12 * B2[q])
                           + B2[p] * (i12 * B1[q] + i22 * B2[q]))
                    tan[p, q] = ddphi * dd[p] * dd[q] + w * (cc * P[a, b] - bhb)


@nb.njit(cache=True)
def pair_states_kernel(xt1, l1, xt2, l2, R1, R2, n_prev, use_prev, hist, law, params,
                       xi0, eta0, closed1, closed2, scal, vec):
    """``_pair_state`` for m pairs; all arrays have the pair index first."""
    for i in range(xt1.shape[0]):
        _pair_state(xt1[i], l1[i], xt2[i], l2[i], R1[i], R2[i], n_prev[i], use_prev[i],
                    hist[i], law, params, xi0[i], eta0[i], closed1[i], closed2[i], scal[i],
                    vec[i])


@nb.njit(cache=True)
def same_point(key, p1, p2, tol, first, others, lower_only):
    """For each pair i in ``first``, a pair j ≠ i in ``others`` (both index arrays into the
    pair arrays, ``others`` sorted by ``key``; with ``lower_only`` only j < i) with the same
    wire-pair ``key`` and points within ``tol[i]`` of i's on both wires; −1 where none."""
    out = np.full(first.shape[0], -1, dtype=np.int64)
    okeys = key[others]
    for k in range(first.shape[0]):
        i = first[k]
        j0 = np.searchsorted(okeys, key[i])
        j1 = np.searchsorted(okeys, key[i], side="right")
        for jj in range(j0, j1):
            j = others[jj]
            if j == i or (lower_only and j > i):
                continue
            d1 = np.sqrt(_dot(p1[i] - p1[j], p1[i] - p1[j]))
            d2 = np.sqrt(_dot(p2[i] - p2[j], p2[i] - p2[j]))
            if d1 < tol[i] and d2 < tol[i]:
                out[k] = j
                break
    return out


@nb.njit(cache=True)
def residual_tangent_kernel(xt1, l1, xt2, l2, scal, active, res, tan):
    """Residual and tangent of the pairs ``active`` (k,) into res (k, 24), tan (k, 24, 24).

    Only active pairs are evaluated and stored: most candidate pairs of a braid are
    outside or inactive, and (m, 24, 24) for all of them would dominate memory and time.
    """
    for k in range(active.shape[0]):
        i = active[k]
        residual_tangent(xt1[i], l1[i], xt2[i], l2[i], scal[i, 1], scal[i, 2],
                         scal[i, 5], -scal[i, 3], scal[i, 8], res[k], tan[k], False)
