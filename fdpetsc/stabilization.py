"""Viscous stabilization of the load steps: a pseudo-time damping of the increment.

Within the load step from the converged state U_n the residual gains

    r_S = c M (U − U_n),

c the damping (N/mm² per unit of pseudo-time: one load step) and M the lumped, unit-density
"mass" of the wires: per element of length l_e the HRZ-lumped cubic-Hermite centerline
(l_e/2 on each end position, l_e³/78 on each end tangent) and the rotations weighted with
the polar radius of gyration of a round wire, r_w²/2 × (l_e/6, 2 l_e/3, l_e/6) on the (end,
middle, end) triads (HRZ of the quadratic Lagrange interpolation), r_w the wire's contact
radius. Its tangent c M is added to the Jacobian.

It is the static counterpart of a viscous foundation: modes the structure resists only
weakly — frictionless crossings sliding over each other, a braid whose back ends are free —
gain a stiffness c M for the duration of one step, so Newton solves a well-conditioned
problem instead of creeping along them between contact states. The price is
the stabilization force c M ΔU, which is not a physical force. Relaxation steps remove it:
they repeat the step from its own result with c divided by ten each time (by less after a
repeat that did not converge, for the rest of the run until four relaxations pass without
one, ``LoadStepper._relax``) until the stabilization force of the last one passes the
convergence test (``LoadStepper``), after every step (``relax: every_step``, each accepted
state an equilibrium) or only at λ = 1 (``relax: final``, the intermediate states dragged).
What remains is reported per step (``stabilization_force``). Nodes with a Dirichlet
condition are not damped, so the reactions stay those of the physics.
"""
import numpy as np

from fdpetsc.assembly import Blocks

RELAXATION_FACTOR = 0.1  # c of a relaxation repeat against that of the solve before it


def lumped_weights(layout, l_e, wire_radius):
    """(position, tangent, rotation) weights per node, (n_nodes,) each, of the unit-density
    lumped mass M; the tangent and position weights are zero at middle nodes."""
    el = layout.elements
    n = layout.n_nodes
    r2 = np.asarray(wire_radius, float)[layout.elem_wire] ** 2 / 2.0
    pos = np.zeros(n)
    tan = np.zeros(n)
    rot = np.zeros(n)
    for end in (el[:, 0], el[:, 1]):
        np.add.at(pos, end, l_e / 2.0)
        np.add.at(tan, end, l_e**3 / 78.0)
        np.add.at(rot, end, r2 * l_e / 6.0)
    np.add.at(rot, el[:, 2], r2 * 2.0 * l_e / 3.0)
    return pos, tan, rot


class ViscousStabilization:
    """The stabilization Term on the DOFs a rank owns (no ghosts: M is diagonal)."""

    name = "viscous stabilization"
    timer = "assembly"
    symmetric_tangent = True  # c M, diagonal

    def __init__(self, model, rank, damping, comm):
        lay, kin = model.layout, model.kinematics
        self.damping = float(damping)
        self.scale = 1.0  # < 1 in the relaxation repeats
        self.mpi = comm.tompi4py()
        pos, tan, rot = lumped_weights(lay, kin.l_e, model.wire_radius)
        lo, hi = lay.owned_range(rank)
        nodes = np.arange(lay.n_nodes)
        ends = nodes[lay.is_end]
        dofs = np.concatenate([lay.position_dofs(ends), lay.tangent_dofs(ends),
                               lay.rotation_dofs(nodes)])
        w = np.concatenate([pos[ends], tan[ends], rot])
        mine = (dofs[:, 0] >= lo) & (dofs[:, 0] < hi)
        self.dofs = dofs[mine]
        self.weights = w[mine]
        self.reference = np.zeros(self.dofs.shape)
        self._force2 = 0.0
        self.largest_force = 0.0  # over the accepted steps
        self.relaxation_steps = 0
        self.stats = {}

    def pattern(self):
        return [self.dofs]

    def ghost_dofs(self):
        return np.zeros(0, dtype=np.int64)

    def begin_step(self, view, lam):
        """U_n: the state the step starts from (the last converged one)."""
        self.reference = view.values(self.dofs)

    def exclude(self, constrained_dofs):
        """No damping at nodes with a Dirichlet condition: a prescribed increment would put
        c M ΔŪ into their reactions (the tensile force). Before the Assembler is built."""
        hit = np.isin(self.dofs, constrained_dofs).any(axis=1)
        self.dofs, self.weights = self.dofs[~hit], self.weights[~hit]
        self.reference = np.zeros(self.dofs.shape)

    def rebase(self, view, factor):
        """Start a relaxation step: U_n ← U, c ← factor c; returns what ``restore_base``
        needs to undo it."""
        saved = (self.reference, self.scale)
        self.reference = view.values(self.dofs)
        self.scale *= factor
        self.relaxation_steps += 1
        return saved

    def restore_base(self, saved):
        """Undo a relaxation step that did not converge."""
        self.reference, self.scale = saved
        self.relaxation_steps -= 1

    def end_relaxation(self):
        self.scale = 1.0

    def evaluate(self, view, lam, want_K):
        cw = self.damping * self.scale * self.weights
        r = cw[:, None] * (view.values(self.dofs) - self.reference)
        self._force2 = float(np.sum(r * r))
        K = cw[:, None, None] * np.eye(3)[None] if want_K else None
        return [Blocks(self.dofs, r, K)]

    def force(self):
        """‖c M (U − U_n)‖ at the last evaluation (collective)."""
        return float(np.sqrt(self.mpi.allreduce(self._force2)))

    def accept_step(self, view):
        f = self.force()
        self.largest_force = max(self.largest_force, f)
        self.stats = {"stabilization_force": f}

    def step_attrs(self):
        return dict(self.stats)

    def report(self):
        return {"stabilization": {"damping": self.damping, **self.checkpoint()}}

    def checkpoint(self):
        """The figures for a restart (U_n is the restored state; a relaxation ends within its
        step, so none is under way between steps)."""
        return {"largest_force": self.largest_force,
                "last_force": self.stats.get("stabilization_force", 0.0),
                "relaxation_steps": self.relaxation_steps}

    def restore(self, state):
        self.largest_force = float(state["largest_force"])
        self.stats = {"stabilization_force": float(state["last_force"])}
        self.relaxation_steps = int(state["relaxation_steps"])
