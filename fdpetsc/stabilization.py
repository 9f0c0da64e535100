"""Viscous stabilization of the load steps: a pseudo-time damping of the increment.

Within the load step from the converged state U_n the residual gains

    r_S = c M (U − U_n),

c the damping and M the lumped, unit-density "mass" of the wires: per element of length l_e
the HRZ-lumped cubic-Hermite centerline (l_e/2 on each end position, l_e³/78 on each end
tangent) and the rotations weighted with the polar radius of gyration of a round wire,
r_w²/2 × (l_e/6, 2 l_e/3, l_e/6) on the (end, middle, end) triads (HRZ of the quadratic
Lagrange interpolation), r_w the wire's contact radius. Its tangent c M is added to the Jacobian.

The pseudo-time (``pseudo_time``) is either the load step (``step``, the default: c in N/mm²
per step, whatever its Δλ) or the load factor itself (``load_factor``): then

    r_S = (c / Δλ) M (U − U_n),

the backward-Euler step of the gradient flow c M dU/dλ = −R, c in N/mm² per unit of λ. With
it a cut of Δλ stiffens the step as much as it shortens it: the released drag of the step
before, R, asks for a sliding Δλ R / (c M) instead of R / (c M), which does not shrink with Δλ
in the ``step`` form (the PED's stalls at λ ≈ 0.19–0.21 down to any Δλ).

Momentum (``momentum`` β, 0 ≤ β < 1): the reference is shifted along the motion of the step
before, scaled to this step's increment,

    r_S = (c/τ) M (U − U_n − β (Δλ/Δλ_{n−1}) ΔU_{n−1}),   ΔU_{n−1} = U_n − U_{n−1},

τ the step's pseudo-time (1 or Δλ). The Jacobian, and so the stiffness that holds the soft
modes within a step, is unchanged, but a motion that goes on as it went — a braid following a
tube that compresses it — is dragged only by the fraction 1 − β of it: for a linear
R = K U − λ f the steady lag of the ramp is (1 − β) c K⁻¹ M K⁻¹ f. It is the heavy-ball
iteration (Polyak) of the gradient flow, a pseudo-inertia; β → 1 undamps it. Only a step that
was easy (at most ``easy_iterations``) passes its motion on: the path's smooth motion
continues, a snap (a hard step) would be carried on past the state it snaps to. An attempt
cut after a failure keeps the shift of the last easy step, scaled to its shorter Δλ. The first
step has no momentum (a restart continues with the checkpoint's ΔU_{n−1}), and the
relaxation repeats have none (their reference is the state they repeat from).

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

Adaptive damping (``max_damping``): where the path loses stability (the PED at λ ≈ 0.16,
where the tangent with c M has negative eigenvalues) every increment fails, down to any Δλ,
and a larger c, which holds the unstable modes, carries the braid through. From the second
failure of an increment in a row, c is multiplied by ``damping_factor`` (up to
``max_damping``) as Δλ is cut; after ``DAMPING_RECOVERY`` easy steps in a row it is divided
by it again (down to the scene's ``damping``), as Δλ grows back: pseudo-time slows down only
where the structure would snap.
"""
import numpy as np

from fdpetsc.assembly import Blocks

RELAXATION_FACTOR = 0.1  # c of a relaxation repeat against that of the solve before it
FAILURES_BEFORE_RAISE = 2  # failed attempts of an increment in a row before c is raised
DAMPING_RECOVERY = 4  # easy steps in a row before an adaptive c is lowered again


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

    def __init__(self, model, rank, damping, comm, max_damping=None, damping_factor=None,
                 pseudo_time="step", momentum=0.0):
        lay, kin = model.layout, model.kinematics
        self.per_load_factor = pseudo_time == "load_factor"
        self.momentum = float(momentum)
        self.n_dofs = lay.n_dofs
        self.dlam = 1.0  # Δλ of the increment being solved (``set_increment``)
        self.last_step = None  # (ΔU_{n−1} on self.dofs, Δλ_{n−1}) for the momentum
        self.base_damping = float(damping)  # the scene's c
        self.damping = self.base_damping  # the c of the step (adaptive: between base and max)
        self.max_damping = max_damping  # None: c stays the scene's
        self.damping_factor = damping_factor
        self.largest_damping = self.damping
        self.easy_steps = 0  # easy steps in a row since c last changed (adaptive)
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
        self.start = self.reference  # U_n
        self._force2 = 0.0
        self.largest_force = 0.0  # over the accepted steps
        self.relaxation_steps = 0
        self.stats = {}

    def pattern(self):
        return [self.dofs]

    def ghost_dofs(self):
        return np.zeros(0, dtype=np.int64)

    def begin_step(self, view, lam):
        """U_n: the state the step starts from (the last converged one); the reference U_n
        shifted by the momentum."""
        self.start = view.values(self.dofs)
        self.reference = self.start
        if self.momentum > 0.0 and self.last_step is not None:
            last, last_dlam = self.last_step
            self.reference = self.start + (self.momentum * self.dlam / last_dlam) * last

    def set_increment(self, dlam):
        """The Δλ of the increment about to be solved (before ``begin_step``): its
        pseudo-time with ``load_factor``, and the scale of the momentum's shift."""
        self.dlam = float(dlam)

    @property
    def increment(self):
        """The pseudo-time of the step: 1, or its Δλ with ``load_factor``."""
        return self.dlam if self.per_load_factor else 1.0

    def record_step(self, view):
        """At the accepted state, before its triads are re-based: ΔU of the step, for the
        momentum of the next."""
        if self.momentum > 0.0:
            self.last_step = (view.values(self.dofs) - self.start, self.dlam)

    def momentum_checkpoint(self):
        """ΔU_{n−1} for a restart (collective; rank 0 gets it, None elsewhere): the momentum's
        last step as a vector of all DOFs (global numbering, so any number of ranks may
        restart from it) and its Δλ; {} without one."""
        last = self.last_step if self.momentum > 0.0 else None
        parts = self.mpi.gather(None if last is None else (self.dofs.ravel(), last[0].ravel()))
        if self.mpi.rank != 0:
            return None
        if last is None:
            return {}
        full = np.zeros(self.n_dofs)
        for dofs, values in parts:
            full[dofs] = values
        return {"last_step": full, "last_dlam": last[1]}

    def momentum_restore(self, state):
        """Continue the momentum from ``momentum_checkpoint()`` (this rank's rows)."""
        if self.momentum > 0.0 and "last_step" in state:
            self.last_step = (np.asarray(state["last_step"])[self.dofs],
                              float(state["last_dlam"]))

    def hold(self, view):
        """Reference at the accepted state: r_S vanishes there until the next step begins."""
        self.reference = view.values(self.dofs)

    @property
    def step_damping(self):
        """The c of the step's r_S = c M (U − U_n): c (× the relaxation scale) per pseudo-time
        of the step."""
        return self.damping * self.scale / self.increment

    def exclude(self, constrained_dofs):
        """No damping at nodes with a Dirichlet condition: a prescribed increment would put
        c M ΔŪ into their reactions (the tensile force). Before the Assembler is built."""
        hit = np.isin(self.dofs, constrained_dofs).any(axis=1)
        self.dofs, self.weights = self.dofs[~hit], self.weights[~hit]
        self.reference = self.start = np.zeros(self.dofs.shape)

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

    @property
    def adaptive(self):
        return self.max_damping is not None

    def after_failure(self, failures):
        """After the ``failures``-th failed attempt of an increment in a row: raise c by the
        factor from the ``FAILURES_BEFORE_RAISE``-th on, up to ``max_damping``. Returns
        (old c, new c) if it changed, else None."""
        self.easy_steps = 0
        if not self.adaptive or failures < FAILURES_BEFORE_RAISE:
            return None
        return self._change_damping(self.damping * self.damping_factor)

    def after_step(self, easy):
        """After an accepted step (``easy``: its increment took at most ``easy_iterations``):
        a hard step passes no momentum on; lower c by the factor after ``DAMPING_RECOVERY``
        easy steps in a row, down to the scene's. Returns (old c, new c) if it changed,
        else None."""
        if not easy:
            self.last_step = None
        if not self.adaptive or self.damping <= self.base_damping:
            return None
        self.easy_steps = self.easy_steps + 1 if easy else 0
        if self.easy_steps < DAMPING_RECOVERY:
            return None
        self.easy_steps = 0
        return self._change_damping(self.damping / self.damping_factor)

    def _change_damping(self, c):
        """c ← c clipped to [damping, max_damping]; (old c, new c), or None if unchanged."""
        old = self.damping
        self.damping = min(max(c, self.base_damping), self.max_damping)
        self.largest_damping = max(self.largest_damping, self.damping)
        return None if self.damping == old else (old, self.damping)

    def evaluate(self, view, lam, want_K):
        cw = self.step_damping * self.weights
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
        if self.adaptive:
            self.stats["stabilization_damping"] = self.damping

    def step_attrs(self):
        return dict(self.stats)

    def report(self):
        return {"stabilization": {"damping": self.base_damping, **self.checkpoint()}}

    def checkpoint(self):
        """The figures for a restart (U_n is the restored state; a relaxation ends within its
        step, so none is under way between steps); adaptive: the c of the next step."""
        out = {"largest_force": self.largest_force,
               "last_force": self.stats.get("stabilization_force", 0.0),
               "relaxation_steps": self.relaxation_steps}
        if self.adaptive:
            out.update(current_damping=self.damping, largest_damping=self.largest_damping,
                       easy_steps=self.easy_steps)
        return out

    def restore(self, state):
        """A restart's scene may change the damping settings: an adaptive c continues where
        it was, within this scene's [damping, max_damping]."""
        self.largest_force = float(state["largest_force"])
        self.stats = {"stabilization_force": float(state["last_force"])}
        self.relaxation_steps = int(state["relaxation_steps"])
        if self.adaptive and "current_damping" in state:
            self.largest_damping = float(state["largest_damping"])
            self._change_damping(float(state["current_damping"]))
            self.easy_steps = int(state["easy_steps"])
            self.stats["stabilization_damping"] = self.damping
