"""The beam-to-surface contact Term: every wire a rank owns against one rigid tube.

Π_C = ½ ε_C(λ) Σ_e ∫ ⟨g⟩² ds with the tube's prescribed radius field r_i(X, λ)
(``tube.TubeContact``, ``motions``). Each element touches only its own wire's DOFs, so the
Term has no ghosts. The tube's contact forces are what compresses the structure, so they
enter the force scale of the convergence test.
"""
import dataclasses

import numpy as np

from fdpetsc.assembly import Blocks
from fdpetsc.beam import _hermite
from fdpetsc.beam._hermite import CENTERLINE_DOFS
from fdpetsc.penalty_laws import activation_gap
from fdpetsc.reductions import global_min
from fdpetsc.surface.tube import TubeContact, nodal_forces


def motion_spec(motion):
    """The scene's parsed motion as the mapping ``motions.make_motion`` reads."""
    return {k: v for k, v in dataclasses.asdict(motion).items() if v is not None}


def tube_from_scene(name, surface, settings):
    """TubeContact of ``surfaces.<name>`` with the scene's ``contact.beam_to_surface``
    settings (Gauss points, penalty law); ValueError names the offending key."""
    try:
        return TubeContact(surface.axis.start, surface.axis.direction, surface.length,
                           surface.inner_radius, motion_spec(surface.motion), 1.0,
                           surface.thickness, settings.gauss_points, settings.law,
                           settings.regularization)
    except ValueError as exc:
        raise ValueError(f"surfaces.{name}.motion: {exc}") from exc


class BeamToSurfaceContact:
    name = "beam-to-surface contact"
    timer = "contact_evaluation"
    symmetric_tangent = True  # Hessian of the penalty potential of the Gauss-point gaps

    def __init__(self, model, rank, tube, penalty, comm):
        lay = model.layout
        kin = model.kinematics
        self.tube = tube
        self.penalty = penalty
        self.mpi = comm.tompi4py()
        self.elements = model.owned_elements(rank)
        self.dofs = lay.elem_dofs[self.elements][:, CENTERLINE_DOFS]
        self.xt_ref = kin.reference_centerline(self.elements)
        self.l_e = kin.l_e[self.elements]
        self.R = model.wire_radius[lay.elem_wire[self.elements]]
        self.end_nodes = lay.elements[self.elements][:, :2]  # x_a, x_b of each element
        self._res = np.zeros((self.elements.size, 12))
        self._info = None
        self.g_act = activation_gap(tube.law, tube.regularization)  # the law's force starts here
        self._evaluated = None  # (xt, λ) of the last evaluation
        self.stats = {}

    def pattern(self):
        return [self.dofs]

    def ghost_dofs(self):
        return np.zeros(0, dtype=np.int64)

    def evaluate(self, view, lam, want_K):
        xt = self.xt_ref + view.values(self.dofs)
        res, K, self._info = self.tube.evaluate(xt, self.l_e, self.R, lam, self.penalty.at(lam))
        self._res = res
        self._evaluated = (xt, lam)
        return [Blocks(self.dofs, res, K if want_K else None)]

    def gap_increments(self, view, dview, limit):
        """(g, Δg) of the Gauss points at the last evaluation (the current iterate), Δg =
        ∇g · Δr(ξ_q) the linearized change by the increment ``dview``; NaN gaps (no surface
        there) stay NaN. Every point is evaluated, so ``limit`` adds none."""
        info = self._info
        if info is None:
            return np.zeros(0), np.zeros(0)
        dq = dview.values(self.dofs)
        dgap = np.empty(info["gap"].shape)
        for q, xi in enumerate(self.tube.xi):
            dr = _hermite.points(dq, self.l_e, np.full(self.l_e.size, xi))
            dgap[:, q] = np.einsum("ij,ij->i", info["gradient"][:, q], dr)
        return info["gap"].ravel(), dgap.ravel()

    def applied_force_norm2(self, lam):
        return float(np.sum(self._res[:, [0, 1, 2, 6, 7, 8]] ** 2))

    def accept_step(self, view):
        """The step's figures (``stats``) from the last evaluation, which SNES made at the
        converged state: nodal forces −res summed at the owned end nodes (a wire's elements
        are all on its rank), their in-plane magnitudes summed over the ranks, the pressure
        on the whole tube and the smallest gap; collective."""
        xt, lam = self._evaluated
        nodes, local = np.unique(self.end_nodes, return_inverse=True)
        local = local.reshape(-1, 2)
        f = nodal_forces(self._res, local, nodes.size)
        x = np.zeros((nodes.size, 3))
        x[local[:, 0]], x[local[:, 1]] = xt[:, 0:3], xt[:, 6:9]
        summary = self.tube.radial_force_summary(f, x, lam)
        total = self.mpi.allreduce(summary["total_radial_force"])
        gap = self._info["min_gap"]
        g = global_min(self.mpi, float(np.nanmin(gap)) if np.isfinite(gap).any() else np.inf)
        at_end = self.mpi.allreduce(int(np.count_nonzero(self.at_open_end(self._info))))
        self.stats = {"surface_total_radial_force": total,
                      "surface_pressure": total / summary["area"],
                      "surface_inner_radius_mean": summary["mean_radius"],
                      "surface_min_gap": g if np.isfinite(g) else np.nan,
                      "surface_elements_at_open_end": at_end}

    def at_open_end(self, info):
        """Elements pressed against the tube that reach past one of its ends: a Gauss point
        with contact force and another outside X ∈ [0, l_MC], where the surface stops. The
        force there vanishes abruptly as the wire slides out, so Newton cycles between the
        states in and out of contact and the load steps are cut to nothing."""
        outside = (info["X"] < 0.0) | (info["X"] > self.tube.length)
        return np.any(info["force_density"] > 0.0, axis=1) & np.any(outside, axis=1)

    def step_warnings(self):
        n = self.stats.get("surface_elements_at_open_end", 0)
        if not n:
            return []
        return [f"{n} wire elements in contact with the tube reach past its end (X outside "
                f"[0, {self.tube.length:g}] mm), where the contact force stops abruptly: "
                "Newton will stall when they slide out; lengthen the tube (surfaces.<name>."
                "length) or move the braid inside it"]

    def nodal_fields(self, problem):
        """Tube contact forces on the end nodes and their signed radial component."""
        asm = problem.assembler
        f = problem.nodal_forces(self.evaluate(asm.view(asm.U), problem.lam, False))
        if problem.rank != 0:
            return {}
        kin = problem.model.kinematics
        summary = self.tube.radial_force_summary(f, kin.node_positions(problem.U_full),
                                                 problem.lam)
        return {"contact_force": f, "surface_radial_force": summary["radial"]}

    def step_attrs(self):
        return dict(self.stats)

    def report(self):
        return {"surface": dict(self.stats)}

    def checkpoint(self):
        """State between steps for a restart: the last step's figures (the tube's radius is a
        function of λ, nothing else carries over)."""
        return {"stats": self.stats}

    def restore(self, state):
        self.stats = dict(state["stats"])
