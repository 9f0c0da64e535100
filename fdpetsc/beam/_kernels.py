"""Numba kernels of the Simo–Reissner beam element (3 nodes, Hermite centerline).

Rotation sub-map, evaluated with second-order jets (``_jets``) over the 9 rotational
coordinates ψ_a, ψ_m, ψ_b (in this order, so that the jets of Ψ_a and Ψ_b each depend on a
contiguous range of 6, and those of a nodal triad on its node's 3):

    q_k = quat(exp ψ_k) ⊗ q_n,k                     nodal triads Λ_k = exp(ψ_k) Λ_n,k
    q_r = q_m,  Ψ_k = log(q_r* ⊗ q_k)  (k = a, b)   local rotation vectors, Ψ_m = 0
    Ψ(ξ) = Σ L_k Ψ_k,  Ψ' = (2/l_e) Σ L_k,ξ Ψ_k
    Λ(ξ) = Λ_r exp(Ψ(ξ))                            at the force points
    K(ξ) = Tᵀ(Ψ) Ψ' = Ψ' − a Ψ×Ψ' + b Ψ×(Ψ×Ψ')       at the moment points (material curvature)

K depends on ψ only through (Ψ_a, Ψ_b) ∈ R⁶: its jets are taken over those 6 coordinates
(cheaper than over 9), the moment energy's gradient G and Hessian H in Ψ-space summed over
the moment points, and carried to ψ once per element by the chain rule with the jets of
Ψ_a, Ψ_b (J = ∂Ψ/∂ψ, 6 × 9):

    ∂Π_M/∂ψ = Jᵀ G,   ∂²Π_M/∂ψ² = Jᵀ H J + Σ_m G_m ∂²Ψ_m/∂ψ².

Centerline terms enter linearly (r' = B q_p), so the element energy

    Π_e = Σ_g w_g (l_e/2) ½ Γᵀ C_F Γ + Σ_g w_g (l_e/2) ½ Kᵀ C_M K,   Γ = Λᵀ r' − Γ0,

is differentiated twice by the product rule on the jets' values, gradients and Hessians.
The quaternions here are (w, x, y, z).
"""
import numba as nb
import numpy as np

from . import _jets as J
from ._hermite import CENTERLINE_DOFS, first_derivative_weights

NJ = J.NJ
# The element DOFs of the jets' variables, in their order (ψ_a, ψ_m, ψ_b); ``psi`` and ``qn``
# arrays are in node order a, b, m, whose first jet variables are _FIRST_VARIABLE.
JET_VARIABLE_DOFS = np.array([3, 4, 5, 18, 19, 20, 12, 13, 14], dtype=np.int64)
_FIRST_VARIABLE = (0, 6, 3)

# Slots of the per-batch scratch array of jets (rows of a (_N_SCRATCH, NJ) array).
_P = 0        # 9 seeds ψ
_Q = 9        # 3 nodal quaternions q_a, q_b, q_m
_E = 21       # quaternion of an exponential
_QC = 25      # q_r*
_L = 29       # local quaternion q_r* ⊗ q_k
_PSI = 33     # Ψ_a, Ψ_b
_X = 39       # |v|²
_CJ = 40      # C(x)
_SJ = 41      # S(x)
_HJ = 42      # h(w)
_PS = 43      # Ψ(ξ)
_DPS = 46     # Ψ'(ξ)
_CR = 49      # Ψ×Ψ'
_DR = 52      # Ψ×(Ψ×Ψ')
_AJ = 55      # a(x)
_BJ = 56      # b(x)
_QG = 57      # quaternion of Λ(ξ)
_PV = 61      # Ψ_a, Ψ_b seeded as the 6 variables of the moment points' jets
_N_SCRATCH = 67


@nb.njit(cache=True)
def _dot(a, b, out, lo=0, hi=J.NV):
    J.zero(out)
    for i in range(3):
        J.fma(1.0, a[i], b[i], out, lo, hi)


@nb.njit(cache=True)
def _cross(a, b, out, lo=0, hi=J.NV):
    for i in range(3):
        j = (i + 1) % 3
        k = (i + 2) % 3
        J.zero(out[i])
        J.fma(1.0, a[j], b[k], out[i], lo, hi)
        J.fma(-1.0, a[k], b[j], out[i], lo, hi)


@nb.njit(cache=True)
def _quat_exp(v, x, cj, sj, out, lo=0, hi=J.NV):
    """out = quat(exp v) = (C(x), S(x) v), x = v·v; smooth at v = 0."""
    _dot(v, v, x, lo, hi)
    c0, c1, c2 = J.cos_half(x[0])
    s0, s1, s2 = J.sin_half(x[0])
    J.apply(c0, c1, c2, x, out[0], lo, hi)
    J.apply(s0, s1, s2, x, sj, lo, hi)
    for i in range(3):
        J.mul(sj, v[i], out[1 + i], lo, hi)


@nb.njit(cache=True)
def _qmul(p, q, out, lo=0, hi=J.NV):
    """out = p ⊗ q for jet quaternions: (p_w q_w − p_v·q_v, p_w q_v + q_w p_v + p_v × q_v)."""
    for i in range(4):
        J.zero(out[i])
    J.fma(1.0, p[0], q[0], out[0], lo, hi)
    for i in range(3):
        J.fma(-1.0, p[1 + i], q[1 + i], out[0], lo, hi)
        j = (i + 1) % 3
        k = (i + 2) % 3
        J.fma(1.0, p[0], q[1 + i], out[1 + i], lo, hi)
        J.fma(1.0, q[0], p[1 + i], out[1 + i], lo, hi)
        J.fma(1.0, p[1 + j], q[1 + k], out[1 + i], lo, hi)
        J.fma(-1.0, p[1 + k], q[1 + j], out[1 + i], lo, hi)


@nb.njit(cache=True)
def _qmul_const(p, c, out, lo=0, hi=J.NV):
    """out = p ⊗ c with c a constant quaternion (4,)."""
    for i in range(4):
        J.zero(out[i])
    J.axpy(c[0], p[0], out[0], lo, hi)
    for i in range(3):
        J.axpy(-c[1 + i], p[1 + i], out[0], lo, hi)
        j = (i + 1) % 3
        k = (i + 2) % 3
        J.axpy(c[1 + i], p[0], out[1 + i], lo, hi)
        J.axpy(c[0], p[1 + i], out[1 + i], lo, hi)
        J.axpy(c[1 + k], p[1 + j], out[1 + i], lo, hi)
        J.axpy(-c[1 + j], p[1 + k], out[1 + i], lo, hi)


@nb.njit(cache=True)
def _quat_to_matrix(q, R, lo=0, hi=J.NV):
    """R[3i+j] = Λ_ij of the unit jet quaternion q (directors are the columns of Λ)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    for i in range(9):
        J.zero(R[i])
    # diagonal: 1 − 2(v_j² + v_k²)
    for i in range(3):
        R[4 * i][0] = 1.0
        j = (i + 1) % 3
        k = (i + 2) % 3
        J.fma(-2.0, q[1 + j], q[1 + j], R[4 * i], lo, hi)
        J.fma(-2.0, q[1 + k], q[1 + k], R[4 * i], lo, hi)
    J.fma(2.0, x, y, R[1], lo, hi)
    J.fma(-2.0, w, z, R[1], lo, hi)
    J.fma(2.0, x, z, R[2], lo, hi)
    J.fma(2.0, w, y, R[2], lo, hi)
    J.fma(2.0, x, y, R[3], lo, hi)
    J.fma(2.0, w, z, R[3], lo, hi)
    J.fma(2.0, y, z, R[5], lo, hi)
    J.fma(-2.0, w, x, R[5], lo, hi)
    J.fma(2.0, x, z, R[6], lo, hi)
    J.fma(-2.0, w, y, R[6], lo, hi)
    J.fma(2.0, y, z, R[7], lo, hi)
    J.fma(2.0, w, x, R[7], lo, hi)


@nb.njit(cache=True)
def _force_point_node(xi):
    """The node (0 = a, 1 = b, 2 = m) whose triad Λ(ξ) is at ξ = −1, 1, 0; −1 elsewhere."""
    if xi == -1.0:
        return 0
    if xi == 1.0:
        return 1
    if xi == 0.0:
        return 2
    return -1


@nb.njit(cache=True)
def _force_point_variables(xi):
    """The variables Λ(ξ) depends on: its node's 3 at ξ = −1, 0, 1, else all."""
    k = _force_point_node(xi)
    if k < 0:
        return 0, J.NV
    return _FIRST_VARIABLE[k], _FIRST_VARIABLE[k] + 3


@nb.njit(cache=True)
def rotation_jets(psi, qn, l_e, xi_f, xi_m, S, lam, kap):
    """Jets of Λ(ξ_g) over ψ at the force points (lam (nF, 9, NJ), row-major Λ_ij), of the
    raw curvature Tᵀ(Ψ)Ψ' over (Ψ_a, Ψ_b) at the moment points (kap (nM, 3, NJ), variables
    0 … 5), and of Ψ_a, Ψ_b over ψ (S[_PSI:_PSI + 6]); S is the scratch array."""
    for k in range(3):
        for c in range(3):
            J.seed(psi[3 * k + c], _FIRST_VARIABLE[k] + c, S[_P + 3 * k + c])
    for k in range(3):  # q_k depends on ψ_k alone: jets over its 3 coordinates
        lo = _FIRST_VARIABLE[k]
        hi = lo + 3
        _quat_exp(S[_P + 3 * k:_P + 3 * k + 3], S[_X], S[_CJ], S[_SJ], S[_E:_E + 4], lo, hi)
        _qmul_const(S[_E:_E + 4], qn[k], S[_Q + 4 * k:_Q + 4 * k + 4], lo, hi)
    qr = S[_Q + 8:_Q + 12]
    S[_QC:_QC + 4] = qr
    for i in range(1, 4):
        S[_QC + i] *= -1.0
    for k in range(2):  # Ψ_a depends on ψ_a, ψ_m (variables 0–5), Ψ_b on ψ_m, ψ_b (3–8)
        lo, hi = 3 * k, 3 * k + 6
        loc = S[_L:_L + 4]
        _qmul(S[_QC:_QC + 4], S[_Q + 4 * k:_Q + 4 * k + 4], loc, lo, hi)
        # q and −q are the same triad; the log's branch |Ψ| ≤ π needs w ≥ 0.
        if loc[0, 0] < 0.0:
            loc *= -1.0
        h0, h1, h2 = J.log_factor(min(loc[0, 0], 1.0))
        J.apply(h0, h1, h2, loc[0], S[_HJ], lo, hi)
        for i in range(3):
            J.mul(S[_HJ], loc[1 + i], S[_PSI + 3 * k + i], lo, hi)
    ps = S[_PS:_PS + 3]
    dps = S[_DPS:_DPS + 3]
    for g in range(xi_f.shape[0]):
        # At ξ = −1, 0, 1 (the default Gauss–Lobatto force points) Ψ(ξ) is Ψ_a, 0, Ψ_b, so
        # Λ(ξ) = Λ_r exp(Ψ(ξ)) is the nodal triad Λ_a, Λ_r, Λ_b (q or −q: the same Λ).
        k = _force_point_node(xi_f[g])
        if k >= 0:
            lo = _FIRST_VARIABLE[k]
            _quat_to_matrix(S[_Q + 4 * k:_Q + 4 * k + 4], lam[g], lo, lo + 3)
        else:
            _interpolate(xi_f[g], l_e, S[_PSI:_PSI + 3], S[_PSI + 3:_PSI + 6], 0, 6, 3, 9, ps, dps)
            _quat_exp(ps, S[_X], S[_CJ], S[_SJ], S[_E:_E + 4])
            _qmul(qr, S[_E:_E + 4], S[_QG:_QG + 4])
            _quat_to_matrix(S[_QG:_QG + 4], lam[g])
    # The moment points: jets over the 6 variables (Ψ_a, Ψ_b).
    for i in range(6):
        J.seed(S[_PSI + i, 0], i, S[_PV + i])
    for g in range(xi_m.shape[0]):
        _interpolate(xi_m[g], l_e, S[_PV:_PV + 3], S[_PV + 3:_PV + 6], 0, 3, 3, 6, ps, dps)
        if xi_m[g] == 0.0:
            # Ψ(0) = 0 identically (Ψ_m = 0), so Tᵀ(Ψ)Ψ' = Ψ'.
            for i in range(3):
                kap[g, i] = dps[i]
            continue
        _cross(ps, dps, S[_CR:_CR + 3], 0, 6)
        _cross(ps, S[_CR:_CR + 3], S[_DR:_DR + 3], 0, 6)
        _dot(ps, ps, S[_X], 0, 6)
        a0, a1, a2 = J.coef_a(S[_X, 0])
        b0, b1, b2 = J.coef_b(S[_X, 0])
        J.apply(a0, a1, a2, S[_X], S[_AJ], 0, 6)
        J.apply(b0, b1, b2, S[_X], S[_BJ], 0, 6)
        for i in range(3):
            kap[g, i] = dps[i]
            J.fma(-1.0, S[_AJ], S[_CR + i], kap[g, i], 0, 6)
            J.fma(1.0, S[_BJ], S[_DR + i], kap[g, i], 0, 6)


@nb.njit(cache=True)
def _interpolate(xi, l_e, psi_a, psi_b, lo_a, hi_a, lo_b, hi_b, ps, dps):
    """Ψ(ξ) = L_a Ψ_a + L_b Ψ_b and Ψ' = (2/l_e)(L_a,ξ Ψ_a + L_b,ξ Ψ_b) (Ψ_m = 0), the jets
    of Ψ_a depending on the variables lo_a … hi_a − 1, those of Ψ_b on lo_b … hi_b − 1."""
    la = 0.5 * xi * (xi - 1.0)
    lb = 0.5 * xi * (xi + 1.0)
    dla = (xi - 0.5) * 2.0 / l_e
    dlb = (xi + 0.5) * 2.0 / l_e
    for i in range(3):
        J.zero(ps[i])
        J.zero(dps[i])
        J.axpy(la, psi_a[i], ps[i], lo_a, hi_a)
        J.axpy(lb, psi_b[i], ps[i], lo_b, hi_b)
        J.axpy(dla, psi_a[i], dps[i], lo_a, hi_a)
        J.axpy(dlb, psi_b[i], dps[i], lo_b, hi_b)


@nb.njit(cache=True)
def _tangent_weights(xt, l_e, xi, b, rp):
    """b_k ← (2/l_e) ∂N_k/∂ξ (r' = Σ_k b_k [x_a, t_a, x_b, t_b]_k) and rp ← r'(ξ)."""
    first_derivative_weights(xi, l_e, b)
    for k in range(4):
        b[k] *= 2.0 / l_e
    for c in range(3):
        rp[c] = 0.0
        for k in range(4):
            rp[c] += b[k] * xt[3 * k + c]


@nb.njit(cache=True)
def _gamma(lam_g, rp, g0, gam, lo=0, hi=J.NV):
    """Jets Γ_i = Σ_j Λ_ji r'_j − Γ0_i (Λ depending on the variables lo … hi − 1)."""
    for i in range(3):
        J.zero(gam[i])
        for j in range(3):
            J.axpy(rp[j], lam_g[3 * j + i], gam[i], lo, hi)
        gam[i, 0] -= g0[i]


@nb.njit(cache=True)
def _alloc(n_f, n_m):
    return (np.zeros((_N_SCRATCH, NJ)), np.zeros((n_f, 9, NJ)), np.zeros((n_m, 3, NJ)),
            np.zeros((3, NJ)))


@nb.njit(cache=True)
def _moment_energy_to_psi(g, h, psi_jets, jac, hj, fr, krr):
    """fr += Jᵀ g and krr += Jᵀ H J + Σ_m g_m ∂²Ψ_m/∂ψ², with g, H (upper triangle) the
    gradient and Hessian of the moment energy in (Ψ_a, Ψ_b) and J = ∂Ψ/∂ψ from psi_jets."""
    for m in range(6):
        for al in range(J.NV):
            jac[m, al] = psi_jets[m, 1 + al]
        for n in range(m):
            h[m, n] = h[n, m]
    for m in range(6):
        for be in range(J.NV):
            v = 0.0
            for n in range(6):
                v += h[m, n] * jac[n, be]
            hj[m, be] = v
    for al in range(J.NV):
        v = 0.0
        for m in range(6):
            v += g[m] * jac[m, al]
        fr[al] += v
        for be in range(al, J.NV):
            v = 0.0
            for m in range(6):
                v += jac[m, al] * hj[m, be] + g[m] * J.hess(psi_jets[m], al, be)
            krr[al, be] += v
            if be != al:
                krr[be, al] += v


@nb.njit(cache=True)
def force_and_tangent(xt, psi, qn, l_e, gamma0, kappa0, cf, cm, xi_f, w_f, xi_m, w_m,
                      f_out, k_out):
    """f = ∂Π_e/∂q and K = ∂²Π_e/∂q² of every element, in the 21-DOF element order."""
    ne = xt.shape[0]
    S, lam, kap, gam = _alloc(xi_f.shape[0], xi_m.shape[0])
    fp = np.empty(12)
    fr = np.empty(9)
    kpp = np.empty((12, 12))
    kpr = np.empty((12, 9))
    krr = np.empty((9, 9))
    lam_v = np.empty((3, 3))
    n = np.empty(3)
    lam_n = np.empty(3)
    b = np.empty(4)
    rp = np.empty(3)
    gpsi = np.empty(6)
    hpsi = np.empty((6, 6))
    jac = np.empty((6, J.NV))
    hj = np.empty((6, J.NV))
    for e in range(ne):
        le = l_e[e]
        rotation_jets(psi[e], qn[e], le, xi_f, xi_m, S, lam, kap)
        fp[:] = 0.0
        fr[:] = 0.0
        kpp[:] = 0.0
        kpr[:] = 0.0
        krr[:] = 0.0
        for g in range(xi_f.shape[0]):
            wh = w_f[g] * 0.5 * le
            _tangent_weights(xt[e], le, xi_f[g], b, rp)
            lo, hi = _force_point_variables(xi_f[g])
            _gamma(lam[g], rp, gamma0[e, g], gam, lo, hi)
            for i in range(3):
                n[i] = cf[e, i] * gam[i, 0]
                for j in range(3):
                    lam_v[i, j] = lam[g, 3 * i + j, 0]
            for c in range(3):
                lam_n[c] = lam_v[c, 0] * n[0] + lam_v[c, 1] * n[1] + lam_v[c, 2] * n[2]
            for k in range(4):
                for c in range(3):
                    fp[3 * k + c] += wh * b[k] * lam_n[c]
            # pp block: Bᵀ Λ C_F Λᵀ B
            for c in range(3):
                for d in range(3):
                    lcl = 0.0
                    for i in range(3):
                        lcl += lam_v[c, i] * cf[e, i] * lam_v[d, i]
                    for k in range(4):
                        for k2 in range(4):
                            kpp[3 * k + c, 3 * k2 + d] += wh * b[k] * b[k2] * lcl
            for al in range(lo, hi):
                dg = 0.0
                for i in range(3):
                    dg += n[i] * gam[i, 1 + al]
                fr[al] += wh * dg
                # pψ block: Λ C_F ∂Γ/∂ψ + ∂Λ/∂ψ n
                for c in range(3):
                    v = 0.0
                    for i in range(3):
                        v += lam_v[c, i] * cf[e, i] * gam[i, 1 + al] + n[i] * lam[g, 3 * c + i, 1 + al]
                    for k in range(4):
                        kpr[3 * k + c, al] += wh * b[k] * v
                for be in range(lo, hi):
                    v = 0.0
                    for i in range(3):
                        v += (cf[e, i] * gam[i, 1 + al] * gam[i, 1 + be]
                              + n[i] * J.hess(gam[i], al, be))
                    krr[al, be] += wh * v
        gpsi[:] = 0.0
        hpsi[:] = 0.0
        for g in range(xi_m.shape[0]):
            wh = w_m[g] * 0.5 * le
            for i in range(3):
                mi = cm[e, i] * (kap[g, i, 0] - kappa0[e, g, i])
                for al in range(6):
                    da = kap[g, i, 1 + al]
                    gpsi[al] += wh * mi * da
                    for be in range(al, 6):
                        hpsi[al, be] += wh * (cm[e, i] * da * kap[g, i, 1 + be]
                                              + mi * J.hess(kap[g, i], al, be))
        _moment_energy_to_psi(gpsi, hpsi, S[_PSI:_PSI + 6], jac, hj, fr, krr)
        for a in range(12):
            pa = CENTERLINE_DOFS[a]
            f_out[e, pa] = fp[a]
            for c in range(12):
                k_out[e, pa, CENTERLINE_DOFS[c]] = kpp[a, c]
            for al in range(9):
                ra = JET_VARIABLE_DOFS[al]
                k_out[e, pa, ra] = kpr[a, al]
                k_out[e, ra, pa] = kpr[a, al]
        for al in range(9):
            ra = JET_VARIABLE_DOFS[al]
            f_out[e, ra] = fr[al]
            for be in range(9):
                k_out[e, ra, JET_VARIABLE_DOFS[be]] = krr[al, be]


@nb.njit(cache=True)
def strains(xt, psi, qn, l_e, gamma0, kappa0, xi_f, xi_m, gamma_out, kappa_out):
    """Γ = Λᵀ r' − Γ0 at the force points and K = Tᵀ(Ψ)Ψ' − K0 at the moment points."""
    S, lam, kap, gam = _alloc(xi_f.shape[0], xi_m.shape[0])
    b = np.empty(4)
    rp = np.empty(3)
    for e in range(xt.shape[0]):
        rotation_jets(psi[e], qn[e], l_e[e], xi_f, xi_m, S, lam, kap)
        for g in range(xi_f.shape[0]):
            _tangent_weights(xt[e], l_e[e], xi_f[g], b, rp)
            _gamma(lam[g], rp, gamma0[e, g], gam)
            for i in range(3):
                gamma_out[e, g, i] = gam[i, 0]
        for g in range(xi_m.shape[0]):
            for i in range(3):
                kappa_out[e, g, i] = kap[g, i, 0] - kappa0[e, g, i]


@nb.njit(cache=True)
def energy(xt, psi, qn, l_e, gamma0, kappa0, cf, cm, xi_f, w_f, xi_m, w_m, out):
    """Π_e of every element from the strains (values only)."""
    ne = xt.shape[0]
    gam = np.empty((ne, xi_f.shape[0], 3))
    kap = np.empty((ne, xi_m.shape[0], 3))
    strains(xt, psi, qn, l_e, gamma0, kappa0, xi_f, xi_m, gam, kap)
    for e in range(ne):
        v = 0.0
        for g in range(xi_f.shape[0]):
            for i in range(3):
                v += w_f[g] * 0.5 * l_e[e] * 0.5 * cf[e, i] * gam[e, g, i] ** 2
        for g in range(xi_m.shape[0]):
            for i in range(3):
                v += w_m[g] * 0.5 * l_e[e] * 0.5 * cm[e, i] * kap[e, g, i] ** 2
        out[e] = v


@nb.njit(cache=True)
def moment_load(psi, m, r_out, k_out):
    """r = −T(ψ)ᵀ M and K = ∂r/∂ψ for dead nodal moments M, Tᵀ M = M − a ψ×M + b ψ×(ψ×M)."""
    p = np.zeros((3, NJ))
    mj = np.zeros((3, NJ))
    c = np.zeros((3, NJ))
    d = np.zeros((3, NJ))
    x = np.zeros(NJ)
    aj = np.zeros(NJ)
    bj = np.zeros(NJ)
    t = np.zeros(NJ)
    for e in range(psi.shape[0]):
        for i in range(3):
            J.seed(psi[e, i], i, p[i])
            J.zero(mj[i])
            mj[i, 0] = m[e, i]
        _cross(p, mj, c)
        _cross(p, c, d)
        _dot(p, p, x)
        a0, a1, a2 = J.coef_a(x[0])
        b0, b1, b2 = J.coef_b(x[0])
        J.apply(a0, a1, a2, x, aj)
        J.apply(b0, b1, b2, x, bj)
        for i in range(3):
            J.zero(t)
            t[0] = m[e, i]
            J.fma(-1.0, aj, c[i], t)
            J.fma(1.0, bj, d[i], t)
            r_out[e, i] = -t[0]
            for j in range(3):
                k_out[e, i, j] = -t[1 + j]
