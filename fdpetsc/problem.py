"""Problem: the Terms a scene calls for, its Dirichlet conditions and nodal frames, and the
nodal fields and monitors of a converged state.

Only what the scene asks for is built: no loads Term without loads, no contact search without
``contact.beam_to_beam``, no surface without ``contact.beam_to_surface``.
"""
import time

import numpy as np

import fdpetsc  # noqa: F401
from petsc4py import PETSc

from fdpetsc import rotations
from fdpetsc.assembly import Assembler, Dirichlet, NodalFrames
from fdpetsc.beam.term import BeamElasticity
from fdpetsc.loads import NodalLoads
from fdpetsc.penalty_laws import entry_scale, gap_limit_margins, largest_gap_change
from fdpetsc.reductions import global_max, global_min
from fdpetsc.timers import Timers

DOF_NAMES = {"x": ("pos", 0), "y": ("pos", 1), "z": ("pos", 2),
             "rx": ("rot", 0), "ry": ("rot", 1), "rz": ("rot", 2),
             "tx": ("tan", 0), "ty": ("tan", 1), "tz": ("tan", 2)}


def local_frames(points, axis_start, axis_direction):
    """The paper's nodal frames, rows (e_x, e_y, e_z): e_y radial from the axis through the
    point, e_z = axis direction, e_x = e_y × e_z / |e_y × e_z|."""
    d = np.asarray(axis_direction, float) / np.linalg.norm(axis_direction)
    rel = np.asarray(points, float) - np.asarray(axis_start, float)
    radial = rel - np.outer(rel @ d, d)
    ey = radial / np.linalg.norm(radial, axis=1, keepdims=True)
    ez = np.tile(d, (len(ey), 1))
    ex = np.cross(ey, ez)
    ex /= np.linalg.norm(ex, axis=1, keepdims=True)
    return np.stack([ex, ey, ez], axis=1)


def _node_dofs(layout, nodes, kind):
    return {"pos": layout.position_dofs, "rot": layout.rotation_dofs,
            "tan": layout.tangent_dofs}[kind](nodes)


def build_dirichlet(model, boundary, axis=((0, 0, 0), (0, 0, 1))):
    """Constrained DOFs, their values per unit λ, and the nodal frames they act in."""
    layout = model.layout
    frames = NodalFrames(layout.n_dofs)
    dofs, values = [], []
    rot_nodes, rot_theta = [], []
    for bc in boundary:
        nodes = model.node_sets[bc.set]
        if getattr(bc, "frame", "global") == "local":
            ends = nodes[layout.is_end[nodes]]
            start, direction = (bc.axis.start, bc.axis.direction) if bc.axis else axis
            R = local_frames(model.kinematics.X[ends], start, direction)
            frames.set(layout.position_dofs(ends)[:, 0], R)
        fix = bc.fix
        if fix is not None:
            names = list(DOF_NAMES) if fix == "all" else list(fix)
            for n in names:
                kind, c = DOF_NAMES[n]
                sel = nodes if kind == "rot" else nodes[layout.is_end[nodes]]
                dofs.append(_node_dofs(layout, sel, kind)[:, c])
                values.append(np.zeros(sel.size))
        if getattr(bc, "rotate", None) is not None:
            rot_nodes.append(nodes)
            rot_theta.append(np.tile(np.asarray(bc.rotate, float), (nodes.size, 1)))
            dofs.append(layout.rotation_dofs(nodes).ravel())
            values.append(np.zeros(3 * nodes.size))  # replaced by Dirichlet.targets
        if getattr(bc, "displace", None) is not None:
            ends = nodes[layout.is_end[nodes]]
            for c, v in enumerate(bc.displace):
                if v is None:
                    continue
                dofs.append(layout.position_dofs(ends)[:, c])
                values.append(np.full(ends.size, float(v)))
    if not dofs:
        return Dirichlet(), frames
    dofs = np.concatenate(dofs)
    values = np.concatenate(values)
    # A DOF named twice keeps its last prescription (later boundary entries win).
    order = np.arange(dofs.size)[::-1]
    _, first = np.unique(dofs[order], return_index=True)
    keep = np.sort(order[first])
    sort = np.argsort(dofs[keep])
    dofs, values = dofs[keep][sort], values[keep][sort]
    if not rot_nodes:
        return Dirichlet(dofs, values), frames
    rn = np.concatenate(rot_nodes)
    rot_index = np.searchsorted(dofs, layout.rotation_dofs(rn))
    return Dirichlet(dofs, values, rn, rot_index, np.concatenate(rot_theta)), frames


def _exclusive_phases(seconds):
    """A checkpoint's timers as the exclusive phases of ``Timers``: checkpoints written before
    the phases became exclusive hold SNES's whole time as ``solve_total``; its part outside
    assembly and contact was taken as the linear solve."""
    seconds = dict(seconds)
    total = seconds.pop("solve_total", None)
    if total is not None:
        inside = (seconds["assembly"] + seconds["contact_evaluation"]
                  + seconds["contact_search"])
        seconds["linear_solve"] = seconds.get("linear_solve", 0.0) + max(total - inside, 0.0)
    return seconds


class Problem:
    def __init__(self, comm, model, scene, extra_terms=(), timers=None, stabilization=None):
        self.comm = comm
        self.model = model
        self.scene = scene
        self.rank = comm.getRank()
        self.lam = 0.0
        self.timers = timers or Timers()
        layout = model.layout
        lo, hi = layout.owned_range(self.rank)
        self.owned_nodes = model.owned_nodes(self.rank)
        self.beam = BeamElasticity(model.kinematics, model.owned_elements(self.rank), model.CF, model.CM)
        self.terms = [self.beam]
        loads = NodalLoads(layout, lo, hi)
        for ld in scene.loads:
            nodes = model.node_sets[ld.set]
            if getattr(ld, "force", None) is not None:
                loads.add_force(nodes, ld.force)
            if getattr(ld, "moment", None) is not None:
                loads.add_moment(nodes, ld.moment)
        if scene.loads:
            self.terms.append(loads)
        self.terms += list(extra_terms)
        # The viscous stabilization belongs to how the scene is solved, not to what is solved:
        # a restart may switch it on or off (``solver`` may change), so it is assembled last
        # and is no Term of the checkpoint (its figures are the LoadStepper's).
        self._state_terms = list(self.terms)
        self.stabilization = stabilization
        self.gap_violation = None  # ``exceeds_gap_limits``
        if stabilization is not None:
            self.terms.append(stabilization)
        self.symmetric_tangent = self._symmetric_tangent()
        self.dirichlet, self.frames = build_dirichlet(model, scene.boundary)
        if self.stabilization is not None:
            self.stabilization.exclude(self.dirichlet.dofs)
        self.assembler = Assembler(comm, layout, self.terms, self.dirichlet, self.frames, self.timers,
                                   model.kinematics)
        self._full_scatter, self._full = PETSc.Scatter.toZero(self.assembler.U)

    def _symmetric_tangent(self):
        """Whether the Jacobian is symmetric, so that LDLᵀ can factor it: every Term says so
        (``symmetric_tangent``; a Term that does not is taken as unsymmetric). The Dirichlet
        rows and columns are eliminated together (``zeroRowsColumns``), which keeps it.
        Collective (a moment load lives on the rank owning its node, and all ranks must pick
        the same factorization): evaluated once, in ``__init__``."""
        local = all(getattr(t, "symmetric_tangent", False) for t in self.terms)
        return bool(global_min(self.comm.tompi4py(), int(local)))

    @property
    def term_names(self):
        """The Terms of the scene's physics (those a checkpoint holds)."""
        return [t.name for t in self._state_terms]

    # step protocol used by the LoadStepper ---------------------------------------------------
    def begin_step(self, U, lam):
        self._pending_lam = lam
        self.assembler.invalidate()
        view = None
        for t in self.terms:
            if hasattr(t, "begin_step"):
                view = view or self.assembler.view(U)
                t.begin_step(view, lam)
        return self._refresh_pattern(U)

    def _refresh_pattern(self, U):
        """Re-create the Jacobian (and ghosts) when a Term's block pattern grew, then let
        Terms initialize state that reads the new ghosts; True if the Jacobian is new."""
        rebuilt = self.assembler.refresh_pattern()
        view = None
        for t in self.terms:
            if hasattr(t, "init_history"):
                view = view or self.assembler.view(U)
                t.init_history(view)
        return rebuilt

    def _each(self, method, *args):
        """Results of the Terms that have the optional ``method``, in Term order."""
        return [getattr(t, method)(*args) for t in self.terms if hasattr(t, method)]

    def verify_step(self, U):
        """Whether the converged state is valid for every Term (collective)."""
        return all(self._each("verify_step", self.assembler.view(U)))

    def inadmissible(self):
        """Why the converged state is no valid state ('' if it is), from the Terms that can
        tell (collective: every rank asks every Term), e.g. wires that passed through each
        other where contact has no force."""
        return "; ".join(r for r in self._each("inadmissible") if r)

    def gap_increments(self, X, dX, lam, reach):
        """[(g, Δg, g_act)] of every contact Term on this rank: the gaps of its contact points
        at X and their linearized changes by the increment dX (``reach``: how far outside
        the force range a point counts, see the Terms' ``gap_increments``)."""
        self.assembler.evaluate(X, lam)
        view, dview = self.assembler.view(X), self.assembler.view(dX)
        return [(*t.gap_increments(view, dview, reach), t.g_act)
                for t in self.terms if hasattr(t, "gap_increments")]

    def gap_step_scale(self, X, dX, lam, max_change=None, max_entry=None):
        """The largest s ∈ (0, 1] for which the increment s dX at X changes no contact gap
        within reach of the force range by more than ``max_change`` and takes no point
        outside the range deeper into it than ``max_entry`` × the range (``penalty_laws``;
        None: that limit is off). Collective."""
        s = 1.0
        for gap, dgap, g_act in self.gap_increments(X, dX, lam, max_change or 0.0):
            if max_change is not None:
                m = largest_gap_change(gap, dgap, g_act, max_change)
                if m > max_change:
                    s = min(s, max_change / m)
            if max_entry is not None:
                s = min(s, entry_scale(gap, dgap, g_act, max_entry))
        return global_min(self.comm.tompi4py(), s)

    def exceeds_gap_limits(self, X, W, lam, max_change, max_entry):
        """Whether the exact contact gaps at the trial state W break the limits of
        ``gap_step_scale`` against those at X (``penalty_laws.gap_limit_margins``, the
        Terms' ``gaps_at``). It catches what the linearized limits cannot see: a minimum of
        the wires' distance that the step creates away from every closest point at X.
        ``gap_violation`` keeps this rank's worst point, (margin, element pair, ḡ at X, ḡ at
        W), None if it broke no limit. Collective."""
        self.assembler.evaluate(X, lam)
        view = self.assembler.view(W)
        broken = []
        for t in self.terms:  # every Term, no short cut: gaps_at evaluates on every rank
            if hasattr(t, "gaps_at"):
                pairs, before, after = t.gaps_at(view)
                margin = gap_limit_margins(before, after, t.g_act, max_change, max_entry)
                if margin.size and margin.min() < 0.0:
                    k = int(np.argmin(margin))
                    broken.append((float(margin[k]), tuple(int(e) for e in pairs[k]),
                                   float(before[k]), float(after[k])))
        self.gap_violation = min(broken) if broken else None
        return bool(global_max(self.comm.tompi4py(), int(bool(broken))))

    def step_warnings(self):
        return [w for ws in self._each("step_warnings") for w in ws]

    def begin_retry(self, U):
        """Prepare to solve the step again from its start state U; True if the Jacobian is new."""
        self.assembler.invalidate()
        return self._refresh_pattern(U)

    def accept_step(self, U):
        self.lam = self._pending_lam
        self.assembler.invalidate()  # the blocks depend on the base triads re-based here
        if self.stabilization is not None:
            self.stabilization.record_step(self.assembler.view(U))  # ψ before the re-base
        kin = self.model.kinematics
        lo = self.assembler.lo
        idx = kin.rot_dofs[self.owned_nodes] - lo
        arr = U.getArray()
        kin.rebase(arr[idx], self.owned_nodes)
        arr[idx] = 0.0
        U.setArray(arr)
        # Other ranks' base triads are needed only for output; share them every step.
        mpi = self.comm.tompi4py()
        parts = mpi.allgather((self.owned_nodes, kin.Qn[self.owned_nodes]))
        for nodes, q in parts:
            kin.Qn[nodes] = q
        view = self.assembler.view(U)
        for t in self.terms:
            if hasattr(t, "accept_step"):
                t.accept_step(view)
        if self.stabilization is not None:
            # The fields written for this step evaluate the residual again: with the reference
            # at the re-based state r_S vanishes there, and the free DOFs show the physics
            # residual (the drag the step carried) instead of a stale c M (U − U_n).
            self.stabilization.hold(view)

    def reject_step(self):
        self.assembler.invalidate()
        for t in self.terms:
            if hasattr(t, "reject_step"):
                t.reject_step()

    # fields and monitors ------------------------------------------------------------------------
    def gather(self, vec):
        """The whole vector on rank 0 (None elsewhere)."""
        self._full_scatter.scatter(vec, self._full, addv=PETSc.InsertMode.INSERT_VALUES,
                                   mode=PETSc.ScatterMode.FORWARD)
        return self._full.getArray(readonly=True).copy() if self.rank == 0 else None

    def _global_components(self, U):
        """U with framed position triples rotated back to global components (rank 0)."""
        f = self.frames.first_dof
        if f.size:
            idx = f[:, None] + np.arange(3)
            U[idx] = self.frames.to_global(f, U[idx])
        return U

    def nodal_fields(self):
        """Fields of the current converged state (rank 0; None elsewhere)."""
        asm = self.assembler
        U = self.gather(asm.U)
        # The whole DOF vector in global components, for Terms' fields (rank 0).
        self.U_full = None if U is None else self._global_components(U)
        asm.residual(asm.U, asm.F, self.lam)  # reactions of the converged state at its λ
        F_full = self._internal_force_vector()
        extra = {}
        for t in self.terms:
            if hasattr(t, "nodal_fields"):
                for key, value in t.nodal_fields(self).items():
                    # Fields of the same name from several Terms add up (contact_force of
                    # beam-to-beam and beam-to-surface contact).
                    extra[key] = extra[key] + value if key in extra else value
        if self.rank != 0:
            return None
        kin = self.model.kinematics
        U = self.U_full
        F_full = self._global_components(F_full)
        n = self.model.layout.n_nodes
        x = kin.node_positions(U)
        reaction = np.zeros((n, 3))
        reaction[kin.end_nodes] = F_full[kin.pos_dofs]
        # After re-basing ψ = 0, so T(ψ) = I: the rotational residual is the spatial moment.
        reaction_moment = F_full[kin.rot_dofs]
        fields = {"positions": x, "displacement": x - kin.X, "quaternions": kin.Qn.copy(),
                  "tangents": kin.node_tangents(U), "rotation_vector": kin.rotation_vectors(np.arange(n)),
                  "reaction_force": reaction, "reaction_moment": reaction_moment}
        fields.update(extra)
        return fields

    def nodal_forces(self, blocks):
        """Forces −r of a Term's blocks on the end nodes, (n_nodes, 3) on rank 0 (collective)."""
        W = self.assembler.W
        W.zeroEntries()
        for b in blocks:
            W.setValues(b.dofs.ravel().astype(PETSc.IntType), -b.r.ravel(),
                        addv=PETSc.InsertMode.ADD_VALUES)
        W.assemble()
        full = self.gather(W)
        if full is None:
            return None
        kin = self.model.kinematics
        f = np.zeros((self.model.layout.n_nodes, 3))
        f[kin.end_nodes] = full[kin.pos_dofs]
        return f

    def _internal_force_vector(self):
        """Residual without the Dirichlet replacement: f_int − f_ext (+ contact) on every DOF;
        at constrained DOFs it is the reaction force."""
        asm = self.assembler
        arr = asm.F.getArray(readonly=True).copy()
        arr[asm.bc_dofs - asm.lo] = asm.reaction
        asm.W.setArray(arr)
        return self.gather(asm.W)

    def monitors(self, fields):
        """Monitor name → (3,) value: positions/displacements averaged over the set's end nodes,
        forces summed over the set's nodes."""
        out = {}
        for m in self.scene.output.monitors:
            nodes = self.model.node_sets[m.set]
            ends = nodes[self.model.layout.is_end[nodes]]
            q = m.quantity
            if q in ("position", "displacement"):
                out[m.name] = fields["positions" if q == "position" else "displacement"][ends].mean(axis=0)
            elif q == "rotation_vector":
                out[m.name] = fields["rotation_vector"][nodes].mean(axis=0)
            elif q == "reaction_force":
                out[m.name] = fields["reaction_force"][ends].sum(axis=0)
            elif q == "reaction_moment":
                out[m.name] = fields["reaction_moment"][nodes].sum(axis=0)
            elif q == "contact_force":
                cf = fields.get("contact_force")
                out[m.name] = np.zeros(3) if cf is None else cf[nodes].sum(axis=0)
        return out

    def step_attrs(self):
        return {k: v for d in self._each("step_attrs") for k, v in d.items()}

    def reports(self):
        return {k: v for d in self._each("report") for k, v in d.items()}

    # restart ----------------------------------------------------------------------------------
    def checkpoint(self):
        """The converged state for a restart (collective; rank 0 gets it, None elsewhere): the
        gathered U, the base triads Λ_n, λ, the timers and each Term's ``checkpoint()``. A
        Term's arrays are its rows on each rank, concatenated in rank order (so they must
        carry what identifies them, e.g. pair keys); its other values are rank 0's."""
        U = self.gather(self.assembler.U)
        parts = [self.comm.tompi4py().gather(t.checkpoint()) for t in self._state_terms]
        momentum = (self.stabilization.momentum_checkpoint()
                    if self.stabilization is not None else None)
        if self.rank != 0:
            return None
        terms = {f"{i:02d}": {k: np.concatenate([p[k] for p in ranks]) if isinstance(v, np.ndarray)
                              else v for k, v in ranks[0].items()}
                 for i, ranks in enumerate(parts)}
        out = {"U": U, "Qn": self.model.kinematics.Qn.copy(), "lam": self.lam,
               "term_names": self.term_names, "terms": terms,
               "timers": dict(self.timers.seconds), "wall_total": self.timers.summary()["total"]}
        if momentum:
            out["momentum"] = momentum
        return out

    def line_contact_changed(self, step):
        """A restart at ``step`` added or changed line contact (``checkpoint.LINE_CONTACT``)."""
        for t in self.terms:
            if hasattr(t, "line_contact_since"):
                t.line_contact_since(step)

    def restore(self, state):
        """Continue from a ``checkpoint()`` state, on any number of ranks (every rank gets the
        whole state; each Term keeps its rows). The Jacobian is preallocated again for the
        restored block patterns."""
        asm = self.assembler
        asm.U.setArray(state["U"][asm.lo:asm.hi])
        self.model.kinematics.Qn[:] = state["Qn"]
        self.lam = state["lam"]
        for i, t in enumerate(self._state_terms):
            t.restore(state["terms"][f"{i:02d}"])
        if self.stabilization is not None and "momentum" in state:
            self.stabilization.momentum_restore(state["momentum"])
        asm.rebuild_pattern()
        asm.invalidate()
        self.timers.seconds.update(_exclusive_phases(state["timers"]))
        self.timers.start = time.perf_counter() - state["wall_total"]
