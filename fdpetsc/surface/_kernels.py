"""Numba kernels of the penalty beam-to-tube contact (frictionless, axisymmetric tube).

For a centerline point x with axial coordinate X = (x − a)·e and radial distance ρ from the
axis, the closest point of the inner surface lies in the meridian half-plane of x on the
curve ρ = r_i(ζ). Its parameter ζ solves

    F(ζ) = (ζ − X) + (r_i(ζ) − ρ) r_i'(ζ) = 0,          (Newton from ζ = X)

and the signed distance along the inward surface normal n = (r_i', −1)/√(1 + r_i'²) is
d = (r_i(ζ) − ρ) √(1 + r_i'(ζ)²); the gap is g = d − R. With D(X, ρ) = d:

    ∂D/∂(X, ρ) = n,      ∂²D/∂(X, ρ)² = r_i'' (1 + r_i'²)^{-3/2} (1, r_i') ⊗ (1, r_i') / F'(ζ),

F'(ζ) = 1 + r_i'² + (r_i − ρ) r_i''. The second form carries the projection-parameter
derivative ∂ζ/∂(X, ρ) = (1, r_i')/F'. Chained with ∂X/∂x = e, ∂ρ/∂x = n_ρ and
∂²ρ/∂x² = (I − e e^T − n_ρ n_ρ^T)/ρ it gives ∇g and ∇²g in space.
"""
import math

import numba as nb
import numpy as np

from fdpetsc.beam import _hermite
from fdpetsc.penalty_laws import penalty_law
from fdpetsc.surface.motions import radius

_NEWTON_MAX = 50


@nb.njit(cache=True)
def project(code, params, X, rho, lam):
    """Closest point ζ on the meridian ρ = r_i(ζ); returns ζ, r_i, r_i', r_i'', F'(ζ)."""
    zeta = X
    r, r1, r2 = radius(code, zeta, lam, params)
    fp = 1.0 + r1 * r1 + (r - rho) * r2
    for _ in range(_NEWTON_MAX):
        f = (zeta - X) + (r - rho) * r1
        step = f / fp
        zeta -= step
        r, r1, r2 = radius(code, zeta, lam, params)
        fp = 1.0 + r1 * r1 + (r - rho) * r2
        if abs(step) <= 1e-15 * (1.0 + abs(zeta)):
            break
    return zeta, r, r1, r2, fp


@nb.njit(cache=True)
def point_gap(code, params, x, a, e, R, lam, grad, hess):
    """Gap g of the centerline point x; fills ∇g (3,) and ∇²g (3,3). Returns g, X, ζ."""
    rel = x - a
    X = rel[0] * e[0] + rel[1] * e[1] + rel[2] * e[2]
    rad = rel - X * e
    rho = math.sqrt(rad[0] ** 2 + rad[1] ** 2 + rad[2] ** 2)
    nr = rad / rho
    zeta, r, r1, r2, fp = project(code, params, X, rho, lam)
    root = math.sqrt(1.0 + r1 * r1)
    g = (r - rho) * root - R
    c = 1.0 / root
    d_x, d_rho = r1 * c, -c
    h = r2 * c ** 3 / fp
    d_xx, d_xr, d_rr = h, h * r1, h * r1 * r1
    for i in range(3):
        grad[i] = d_x * e[i] + d_rho * nr[i]
        for j in range(3):
            delta = 1.0 if i == j else 0.0
            hess[i, j] = (d_xx * e[i] * e[j] + d_xr * (e[i] * nr[j] + nr[i] * e[j])
                          + d_rr * nr[i] * nr[j]
                          + d_rho * (delta - e[i] * e[j] - nr[i] * nr[j]) / rho)
    return g, X, zeta


@nb.njit(cache=True)
def tube_contact(code, params, xt, l_e, R, lam, a, e, length, law, law_params, xg, wg):
    """Residual ∂Π_C/∂q (ne,12), tangent (ne,12,12) of Π_C = ∫ Φ(g) ds per element, Φ the
    penalty law (``fdpetsc.penalty_laws``; the paper's linear law is Φ = ½ ε_C ⟨g⟩²):

        res = Σ_gp w Φ'(g) Hᵀ ∇g,     K = Σ_gp w Hᵀ (Φ''(g) ∇g ∇gᵀ + Φ'(g) ∇²g) H.

    Also per Gauss point the gap g, the axial coordinate X, the projection ζ (NaN when the
    point is outside [0, length] or on the axis: no contact), the force density −Φ'(g) and
    the gap's gradient ∇g (zero where there is no surface), and per element the energy.
    """
    ne = xt.shape[0]
    ng = xg.shape[0]
    res = np.zeros((ne, 12))
    tan = np.zeros((ne, 12, 12))
    gap = np.full((ne, ng), np.nan)
    axial = np.full((ne, ng), np.nan)
    proj = np.full((ne, ng), np.nan)
    density = np.zeros((ne, ng))
    gradient = np.zeros((ne, ng, 3))
    energy = np.zeros(ne)
    grad = np.empty(3)
    hess = np.empty((3, 3))
    # Work space of the centerline points, no allocation per Gauss point; evaluate_into
    # leaves the shape weights N of the point in w3[0].
    w3 = np.empty((3, 4))
    n = w3[0]
    x, x1, x2 = np.empty(3), np.empty(3), np.empty(3)
    rel = np.empty(3)
    for k in range(ne):
        for q in range(ng):
            _hermite.evaluate_into(xt[k], l_e[k], xg[q], w3, x, x1, x2)
            for c in range(3):
                rel[c] = x[c] - a[c]
            X = rel[0] * e[0] + rel[1] * e[1] + rel[2] * e[2]
            rho2 = rel[0] ** 2 + rel[1] ** 2 + rel[2] ** 2 - X * X
            # Outside the axial extent there is no surface; on the axis the normal is undefined
            # (such a point could only touch a tube narrower than the beam).
            if X < 0.0 or X > length or rho2 <= 1e-24 * (1.0 + X * X):
                axial[k, q] = X
                continue
            g, X, zeta = point_gap(code, params, x, a, e, R[k], lam, grad, hess)
            gap[k, q] = g
            axial[k, q] = X
            proj[k, q] = zeta
            gradient[k, q] = grad
            phi, dphi, ddphi = penalty_law(law, law_params, g)
            if dphi == 0.0 and ddphi == 0.0:
                continue
            density[k, q] = -dphi
            w = wg[q] * 0.5 * l_e[k]
            energy[k] += w * phi
            for i in range(4):
                for ci in range(3):
                    res[k, 3 * i + ci] += w * dphi * n[i] * grad[ci]
                    for j in range(4):
                        for cj in range(3):
                            tan[k, 3 * i + ci, 3 * j + cj] += w * n[i] * n[j] * (
                                ddphi * grad[ci] * grad[cj] + dphi * hess[ci, cj])
    return res, tan, gap, axial, proj, density, gradient, energy
