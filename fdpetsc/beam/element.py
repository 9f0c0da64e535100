"""Geometrically exact Simo–Reissner beam element, 3 nodes (4C "beam3r HERM2LINE3").

Element DOFs ``q = [x_a, ψ_a, t_a, x_b, ψ_b, t_b, ψ_m]`` (21). Centerline: cubic Hermite from
(x_a, t_a, x_b, t_b), ``r' = (2/l_e) dr/dξ``. Triads: ``Λ_k = exp(ψ_k) Λ_n,k`` with the base
triads Λ_n,k given as quaternions ``qn (ne, 3, 4)`` in node order (a, b, m), interpolated
with Crisfield–Jelenić (Λ_r = Λ_m, Ψ_k = log(Λ_rᵀ Λ_k), Λ(ξ) = Λ_r exp(Σ L_k Ψ_k)).

Strains and energy:

    Γ = Λᵀ r' − Γ0,   K = Tᵀ(Ψ) Ψ' − K0,
    Π_e = Σ_g w_g (l_e/2) ½ Γᵀ C_F Γ  (force rule)  +  Σ_g w_g (l_e/2) ½ Kᵀ C_M K  (moment rule),
    C_F = diag(EA, GA2, GA3),  C_M = diag(GI_T, EI2, EI3).

Γ0, K0 are the same expressions in the reference configuration at the same points
(``reference_strains``), so the discrete reference is exactly stress-free; recompute them
whenever the rules change. ``internal_force_and_tangent`` returns f = ∂Π_e/∂q and the exact,
symmetric K = ∂²Π_e/∂q² with ψ additive (second-order jets on the rotation sub-map, see
``_kernels``).

Integration rules (``GaussRules``). Default: force part (Γ) with 3-point Gauss–Lobatto,
moment part (K) with 3-point Gauss — what 4C uses for this element. Reason: for slender
wires (l/R of 1e3–1e4) the axial and shear stiffnesses EA, GA exceed the bending stiffness
EI/l² by (l/R)² ≈ 1e6–1e8; integrated fully, the Γ-constraints of a cubic centerline and
quadratic triad field lock the bending modes of curved elements (membrane and shear
locking). Three force points (nine Γ-constraints) leave bending and twist modes of the
21 − 6 rigid-body DOFs unconstrained, while K ≈ Ψ' (linear in ξ for small Ψ) gives an
integrand ½Kᵀ C_M K of degree ≈ 2 that 3-point Gauss (exact to degree 5) integrates fully.
Rules are selectable so locking can be tested (e.g. ``n_force=4,
kind_force='gauss'`` is full integration).
"""
import numpy as np

from . import _kernels

__all__ = ["GaussRules", "section_stiffness", "reference_strains",
           "internal_force_and_tangent", "energy", "strains", "moment_load"]

_LOBATTO = {
    2: ([-1.0, 1.0], [1.0, 1.0]),
    3: ([-1.0, 0.0, 1.0], [1 / 3, 4 / 3, 1 / 3]),
    4: ([-1.0, -np.sqrt(0.2), np.sqrt(0.2), 1.0], [1 / 6, 5 / 6, 5 / 6, 1 / 6]),
    5: ([-1.0, -np.sqrt(3 / 7), 0.0, np.sqrt(3 / 7), 1.0],
        [0.1, 49 / 90, 32 / 45, 49 / 90, 0.1]),
}


def _rule(n, kind):
    if kind == "gauss":
        return np.polynomial.legendre.leggauss(n)
    if kind == "lobatto":
        if n not in _LOBATTO:
            raise ValueError(f"Lobatto rule with {n} points not available (2–5)")
        xi, w = _LOBATTO[n]
        return np.array(xi), np.array(w)
    raise ValueError(f"unknown rule kind {kind!r} (use 'gauss' or 'lobatto')")


class GaussRules:
    """Integration points of the force (Γ) and moment (K) parts on ξ ∈ [-1, 1]."""

    def __init__(self, n_force=3, n_moment=3, kind_force="lobatto", kind_moment="gauss"):
        self.xi_force, self.w_force = _rule(n_force, kind_force)
        self.xi_moment, self.w_moment = _rule(n_moment, kind_moment)
        self.n_force = n_force
        self.n_moment = n_moment

    def __repr__(self):
        return (f"GaussRules(force={self.xi_force.tolist()}, "
                f"moment={self.xi_moment.tolist()})")


def section_stiffness(radius=None, area=None, inertia_2=None, inertia_3=None, torsion=None,
                      shear_area_2=None, shear_area_3=None, *, E, G, shear_correction=None):
    """C_F = (EA, GA2, GA3) and C_M = (GI_T, EI2, EI3) of a cross-section.

    With ``radius`` R (solid circle) the missing values default to A = πR², I2 = I3 = πR⁴/4,
    I_T = πR⁴/2 and A2 = A3 = κA. κ is Cowper's shear correction factor of the solid circle,
    κ = 6(1 + ν)/(7 + 6ν) with ν = E/(2G) − 1 (0.886 for ν = 0.3): it is the value derived
    from 3D elasticity for this section, and for slender wires its exact value is immaterial
    (shear acts as a stiff constraint), so the standard one is taken. ``shear_correction``
    overrides κ. Without ``radius`` every section value must be given.
    """
    if radius is not None:
        a = np.pi * radius**2
        i = np.pi * radius**4 / 4.0
        area = a if area is None else area
        inertia_2 = i if inertia_2 is None else inertia_2
        inertia_3 = i if inertia_3 is None else inertia_3
        torsion = 2.0 * i if torsion is None else torsion
        if shear_correction is None:
            nu = E / (2.0 * G) - 1.0
            shear_correction = 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)
        shear_area_2 = shear_correction * area if shear_area_2 is None else shear_area_2
        shear_area_3 = shear_correction * area if shear_area_3 is None else shear_area_3
    values = (area, inertia_2, inertia_3, torsion, shear_area_2, shear_area_3)
    if any(v is None for v in values):
        raise ValueError("give radius, or area, inertias, torsion and shear areas")
    cf = np.array([E * area, G * shear_area_2, G * shear_area_3], dtype=np.float64)
    cm = np.array([G * torsion, E * inertia_2, E * inertia_3], dtype=np.float64)
    return cf, cm


def _f64(a):
    return np.ascontiguousarray(a, dtype=np.float64)


def _per_element(c, ne):
    return _f64(np.broadcast_to(c, (ne, 3)))


def _reference(Gamma0, K0, ne, rules):
    """Γ0 and K0 as the kernels read them; their points must be the rule's (the kernels do
    not check bounds: a K0 of fewer points than the rule would be read past its end)."""
    for name, a, n in (("Gamma0", Gamma0, rules.n_force), ("K0", K0, rules.n_moment)):
        if np.shape(a) != (ne, n, 3):
            raise ValueError(f"{name} has shape {np.shape(a)}, the rule needs ({ne}, {n}, 3)")
    return _f64(Gamma0), _f64(K0)


def reference_strains(xt_ref, qn_ref, l_e, rules):
    """Γ0 = Λ0ᵀ r0' (ne, nF, 3) and K0 = Tᵀ(Ψ0)Ψ0' (ne, nM, 3) of the reference state (ψ = 0)."""
    xt_ref = _f64(xt_ref)
    ne = xt_ref.shape[0]
    zero_f = np.zeros((ne, rules.n_force, 3))
    zero_m = np.zeros((ne, rules.n_moment, 3))
    return strains(xt_ref, np.zeros((ne, 9)), qn_ref, l_e, zero_f, zero_m, rules)


def strains(xt, psi, qn, l_e, Gamma0, K0, rules):
    """Mechanical strains Γ (ne, nF, 3) at the force points and K (ne, nM, 3) at the moment points."""
    xt = _f64(xt)
    ne = xt.shape[0]
    gam = np.empty((ne, rules.n_force, 3))
    kap = np.empty((ne, rules.n_moment, 3))
    _kernels.strains(xt, _f64(psi), _f64(qn), _f64(l_e), *_reference(Gamma0, K0, ne, rules),
                     rules.xi_force, rules.xi_moment, gam, kap)
    return gam, kap


def energy(xt, psi, qn, l_e, Gamma0, K0, CF, CM, rules):
    """Elastic energy Π_e (ne,) of every element."""
    xt = _f64(xt)
    ne = xt.shape[0]
    out = np.empty(ne)
    _kernels.energy(xt, _f64(psi), _f64(qn), _f64(l_e), *_reference(Gamma0, K0, ne, rules),
                    _per_element(CF, ne), _per_element(CM, ne), rules.xi_force,
                    rules.w_force, rules.xi_moment, rules.w_moment, out)
    return out


def internal_force_and_tangent(xt, psi, qn, l_e, Gamma0, K0, CF, CM, rules, f_out=None,
                               K_out=None):
    """f = ∂Π_e/∂q (ne, 21) and K = ∂²Π_e/∂q² (ne, 21, 21) in the element DOF order.

    ``xt`` (ne, 12) = [x_a, t_a, x_b, t_b], ``psi`` (ne, 9) = [ψ_a, ψ_b, ψ_m], ``qn``
    (ne, 3, 4) base-triad quaternions (a, b, m), ``CF``/``CM`` (ne, 3) or (3,). Outputs are
    written into ``f_out``/``K_out`` (C-contiguous float64) when given, and returned.
    """
    xt = _f64(xt)
    ne = xt.shape[0]
    if f_out is None:
        f_out = np.empty((ne, 21))
    if K_out is None:
        K_out = np.empty((ne, 21, 21))
    _kernels.force_and_tangent(xt, _f64(psi), _f64(qn), _f64(l_e),
                               *_reference(Gamma0, K0, ne, rules), _per_element(CF, ne),
                               _per_element(CM, ne), rules.xi_force,
                               rules.w_force, rules.xi_moment, rules.w_moment, f_out, K_out)
    return f_out, K_out


def moment_load(psi, M):
    """Residual r = −T(ψ)ᵀ M (n, 3) of dead nodal moments M and its ψ-derivative (n, 3, 3).

    From the virtual work M·δθ with δθ = T(ψ) δψ; K is not symmetric.
    """
    psi = _f64(psi)
    r = np.empty(psi.shape)
    k = np.empty((psi.shape[0], 3, 3))
    _kernels.moment_load(psi, _f64(M), r, k)
    return r, k
