"""Rigid, kinematically prescribed tube with frictionless penalty contact of beams inside it.

Π_C = ½ ε_C ∫ ⟨g⟩² ds, ⟨g⟩ = min(g, 0), g = distance from the centerline point to the inner
surface along the true surface normal (positive inside) minus the beam radius R. The
integral is over the beam's reference arc length, Gauss–Legendre on each element. Formulas
and conventions: ``docs/surface.md``; kernels: :mod:`fdpetsc.surface._kernels`.
"""
import numpy as np

from fdpetsc.penalty_laws import law_parameters
from fdpetsc.surface import _kernels
from fdpetsc.surface.motions import Motion, make_motion


class TubeContact:
    """Beam-to-tube contact term for one axisymmetric tube.

    axis_start, axis_direction — the tube axis (direction normalised here); X ∈ [0, length]
    is measured from ``axis_start``. inner_radius — r0 = r_i(X, 0). motion — a
    :class:`Motion`, a scene ``motion:`` mapping or ``None`` (fixed tube). penalty — ε_C
    (force per unit beam length per unit penetration). thickness — kept for output/geometry;
    the contact sees only the inner surface. gauss_points — per element. law, regularization
    — the penalty law (``fdpetsc.penalty_laws.LAWS``) and its g0 for ``linear_quadratic``.
    """

    def __init__(self, axis_start, axis_direction, length, inner_radius, motion=None,
                 penalty=1.0, thickness=0.0, gauss_points=6, law="linear", regularization=0.0):
        self.axis_start = np.asarray(axis_start, dtype=float).reshape(3)
        direction = np.asarray(axis_direction, dtype=float).reshape(3)
        norm = np.linalg.norm(direction)
        if norm == 0.0:
            raise ValueError("axis.direction: must be nonzero")
        self.axis_direction = direction / norm
        self.length = float(length)
        self.inner_radius = float(inner_radius)
        if self.length <= 0.0 or self.inner_radius <= 0.0:
            raise ValueError("tube length and inner_radius must be > 0")
        self.motion = motion if isinstance(motion, Motion) else make_motion(
            motion, self.inner_radius, self.length)
        self.penalty = float(penalty)
        self.thickness = float(thickness)
        self.law, self.regularization = law, float(regularization)
        self.xi, self.wi = np.polynomial.legendre.leggauss(int(gauss_points))

    @classmethod
    def from_scene(cls, surface, penalty, gauss_points=6):
        """From a ``surfaces.<name>`` mapping of the scene (type: tube)."""
        axis = surface["axis"]
        return cls(axis["start"], axis["direction"], surface["length"],
                   surface["inner_radius"], surface.get("motion"), penalty,
                   surface.get("thickness", 0.0), gauss_points)

    def radius(self, X, lam):
        """Current inner radius r_i(X, λ) (array shaped like X)."""
        return self.motion.radius(X, lam)[0]

    def cylindrical(self, points):
        """Axial coordinate X (n,), radial distance ρ (n,) and unit radial vectors (n,3)."""
        rel = np.asarray(points, dtype=float).reshape(-1, 3) - self.axis_start
        X = rel @ self.axis_direction
        radial = rel - X[:, None] * self.axis_direction
        rho = np.linalg.norm(radial, axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            unit = np.where(rho[:, None] > 0.0, radial / rho[:, None], 0.0)
        return X, rho, unit

    def evaluate(self, xt, l_e, R, lam, penalty=None):
        """Residual, tangent and Gauss-point data for ``ne`` beam elements.

        xt (ne,12) — current centerline DOFs [x_a, t_a, x_b, t_b] (the element's
        ``_hermite.CENTERLINE_DOFS``); l_e (ne,) reference lengths; R (ne,) beam radii;
        lam — load factor; penalty — ε_C for this evaluation (default ``self.penalty``).

        Returns ``res`` (ne,12) = ∂Π_C/∂q (add to the internal-force residual; the contact
        force on the beam is −res), ``K`` (ne,12,12) = ∂res/∂q (symmetric) and ``info``:
        ``gap`` (ne,ng) g at the Gauss points (NaN where there is no surface: outside
        [0, length] or on the axis), ``force_density`` (ne,ng) = −Φ'(g) ≥ 0 (−ε_C ⟨g⟩ for the
        linear law; normal force
        per unit reference length), ``X`` (ne,ng) axial coordinates, ``zeta`` (ne,ng) the
        projections' axial coordinates, ``min_gap`` (ne,) (NaN if no Gauss point sees the
        surface), ``gradient`` (ne,ng,3) ∇g (zero where there is no surface), ``energy`` (ne,)
        element shares of Π_C, ``weights`` (ne,ng) the Gauss weights × l_e/2.
        """
        xt = np.ascontiguousarray(xt, dtype=float).reshape(-1, 12)
        ne = xt.shape[0]
        l_e = np.broadcast_to(np.asarray(l_e, dtype=float), (ne,)).copy()
        R = np.broadcast_to(np.asarray(R, dtype=float), (ne,)).copy()
        eps = self.penalty if penalty is None else float(penalty)
        law, law_params = law_parameters(self.law, eps, self.regularization)
        res, tan, gap, axial, zeta, density, gradient, energy = _kernels.tube_contact(
            self.motion.code, self.motion.params, xt, l_e, R, float(lam),
            self.axis_start, self.axis_direction, self.length, law, law_params, self.xi, self.wi)
        seen = ~np.all(np.isnan(gap), axis=1)
        min_gap = np.full(ne, np.nan)
        min_gap[seen] = np.nanmin(gap[seen], axis=1)
        info = {"gap": gap, "force_density": density, "X": axial, "zeta": zeta,
                "gradient": gradient, "min_gap": min_gap, "energy": energy,
                "weights": 0.5 * l_e[:, None] * self.wi[None, :]}
        return res, tan, info

    def radial_force_summary(self, node_forces, node_positions, lam, x_range=None):
        """Radial measures of the nodal contact forces and the average radial pressure.

        node_forces (n,3) — contact forces acting on the beam nodes (−res assembled, see
        :func:`nodal_forces`); node_positions (n,3) — current positions.
        x_range — the axial interval [X_lo, X_hi] whose inner surface is the pressure's area;
        default the whole tube [0, length] (the paper: "divided by the surface of the MC").

        Returns ``radial`` (n,) = f·n_ρ (signed, negative when pushed toward the axis),
        ``inplane`` (n,) = |(I − e eᵀ) f|, ``total_radial_force`` = Σ |(I − e eᵀ) f| (the
        paper's sum of in-plane radial force magnitudes), ``total_radial_force_signed`` =
        −Σ f·n_ρ, ``area`` = 2π r̄_i (X_hi − X_lo) with r̄_i the mean of r_i(X, λ) over
        the interval, and ``pressure`` = total_radial_force / area.
        """
        f = np.asarray(node_forces, dtype=float).reshape(-1, 3)
        _, _, unit = self.cylindrical(node_positions)
        e = self.axis_direction
        inplane = np.linalg.norm(f - (f @ e)[:, None] * e, axis=1)
        radial = np.einsum("ij,ij->i", f, unit)
        lo, hi = (0.0, self.length) if x_range is None else map(float, x_range)
        if hi <= lo:
            raise ValueError("x_range: X_hi must be > X_lo")
        X = np.linspace(lo, hi, 2001)
        mean_radius = np.trapz(self.radius(X, lam), X) / (hi - lo)
        area = 2.0 * np.pi * mean_radius * (hi - lo)
        total = float(inplane.sum())
        return {"radial": radial, "inplane": inplane, "total_radial_force": total,
                "total_radial_force_signed": float(-radial.sum()), "area": area,
                "mean_radius": mean_radius, "x_range": (lo, hi), "pressure": total / area}


def nodal_forces(res, end_nodes, n_nodes):
    """Contact forces on the end nodes (n_nodes,3): −res's position entries summed per node.

    end_nodes (ne,2) — node indices of each element's x_a and x_b. The tangent-DOF entries of
    res are generalized forces conjugate to t, not forces, and are left out.
    """
    res = np.asarray(res, dtype=float).reshape(-1, 12)
    end_nodes = np.asarray(end_nodes, dtype=np.int64).reshape(-1, 2)
    out = np.zeros((n_nodes, 3))
    np.add.at(out, end_nodes[:, 0], -res[:, 0:3])
    np.add.at(out, end_nodes[:, 1], -res[:, 6:9])
    return out


def contact_extent(info):
    """Axial interval (X_lo, X_hi) spanned by the Gauss points in contact, or None."""
    active = info["force_density"] > 0.0
    if not active.any():
        return None
    X = info["X"][active]
    return float(X.min()), float(X.max())
