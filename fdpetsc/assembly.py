"""Assembly of Term contributions into PETSc Vec/Mat, with Dirichlet conditions in nodal frames.

Every Term returns dense blocks ``(dofs (m, k), r (m, k), K (m, k, k))``: m contributions of
k coupled DOFs each (an element, a contact pair, a coupled node pair). This module

- preallocates the Jacobian exactly from the Terms' block patterns (``setPreallocationCSR``),
  so assembly causes no mallocs, and adds the blocks straight into its value arrays at
  positions found once per pattern (``aij_arrays``);
- imports the DOF values a rank reads but does not own (ghosts: the other wire of a contact
  pair or a coupling) through one PETSc Scatter;
- rotates the position DOFs of nodes that carry a local frame R (rows e_x, e_y, e_z) into
  that frame, u_loc = R u_glob, so Dirichlet conditions act on local components;
- applies Dirichlet conditions by replacing the constrained residual rows with U - Ū(λ) and
  zeroing their rows and columns in the Jacobian (the constrained values are set before each
  solve, so the zeroed columns multiply zero increments and the Newton step is unchanged).
"""
from dataclasses import dataclass, field

import numba as nb
import numpy as np

import fdpetsc  # noqa: F401  (environment for petsc4py)
from petsc4py import PETSc

from fdpetsc import rotations
from fdpetsc.aij_arrays import AIJArrays, add_blocks


@dataclass
class Blocks:
    """m dense contributions of k coupled global DOFs each."""

    dofs: np.ndarray  # (m, k) int64
    r: np.ndarray  # (m, k)
    K: np.ndarray = None  # (m, k, k)


class StateView:
    """Values of the solution vector a rank can read: its owned range plus its ghosts."""

    def __init__(self, owned, lo, ghost_dofs, ghost_values):
        self.owned = owned
        self.lo = lo
        self.hi = lo + owned.size
        self.ghost_dofs = ghost_dofs
        self.ghost_values = ghost_values

    def values(self, dofs):
        dofs = np.asarray(dofs)
        out = np.empty(dofs.shape)
        mine = (dofs >= self.lo) & (dofs < self.hi)
        out[mine] = self.owned[dofs[mine] - self.lo]
        if not mine.all():
            pos = np.searchsorted(self.ghost_dofs, dofs[~mine])
            if np.any(pos >= self.ghost_dofs.size) or np.any(self.ghost_dofs[np.minimum(pos, self.ghost_dofs.size - 1)] != dofs[~mine]):
                raise RuntimeError("a Term read a DOF that is neither owned nor a declared ghost")
            out[~mine] = self.ghost_values[pos]
        return out


# Base triads within this angle of the prescribed path at λ_n count as on it: the re-basing
# Λ_n ← exp(ψ) Λ_n keeps them there to round-off (≈ 1e-16 rad per step).
ON_PATH_TOL = 1.0e-11


def nearest_spin_vector(q, d):
    """The rotation vector ψ of the unit quaternion q (exp ψ = q) nearest to d.

    The rotation vectors of q are ψ₀ + 2πk ψ̂₀ (k integer), ψ₀ = log q with |ψ₀| ≤ π;
    |ψ − d|² = (|ψ₀| + 2πk)² − 2(|ψ₀| + 2πk) ψ̂₀·d + |d|² is least for the integer k nearest
    (ψ̂₀·d − |ψ₀|)/2π. Where ψ₀ = 0 (the identity, no axis) ψ₀ itself.
    """
    psi0 = rotations.log(q)
    phi = np.linalg.norm(psi0, axis=-1)
    axis = psi0 / np.where(phi > 0.0, phi, 1.0)[..., None]
    k = np.where(phi > 0.0, np.round((np.sum(axis * d, axis=-1) - phi) / (2.0 * np.pi)), 0.0)
    return psi0 + (2.0 * np.pi * k)[..., None] * axis


@dataclass
class Dirichlet:
    """Constrained DOFs (global, sorted; in the nodal frame where one is set) and their targets.

    Positions, tangents and fixed rotations: Ū(λ) = λ v. Prescribed rotations Λ(λ) = exp(λθ) Λ_0
    (θ a global rotation vector): the unknowns are ψ relative to the base triad Λ_n of the last
    converged state (at λ_n), so their target is a rotation vector of exp(λθ) Λ_0 Λ_nᵀ (all
    three components), the one nearest the increment (λ − λ_n) θ: that increment itself when
    Λ_n is on the path (exp(λθ) = exp((λ − λ_n)θ) exp(λ_nθ)), which may exceed π.
    """

    dofs: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    values: np.ndarray = field(default_factory=lambda: np.zeros(0))
    rot_nodes: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    rot_index: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), dtype=np.int64))
    rot_theta: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    def targets(self, lam, Q0, Qn, lam_base):
        """Ū(λ) for every constrained DOF, given the reference triads Λ_0 and the base triads
        Λ_n of the converged state at λ_n = ``lam_base``."""
        t = lam * self.values
        if self.rot_nodes.size:
            n = self.rot_nodes
            increment = (lam - lam_base) * self.rot_theta
            # exp(λ_nθ) Λ_0 Λ_nᵀ: the identity when Λ_n lies on the prescribed path.
            off = rotations.multiply(rotations.multiply(rotations.exp(lam_base * self.rot_theta),
                                                        Q0[n]), rotations.conjugate(Qn[n]))
            on_path = np.linalg.norm(rotations.log(off), axis=-1) <= ON_PATH_TOL
            psi = nearest_spin_vector(rotations.multiply(rotations.exp(increment), off), increment)
            t[self.rot_index] = np.where(on_path[:, None], increment, psi)
        return t


class NodalFrames:
    """Local frames R (rows = local basis vectors) for the position DOFs of selected end nodes."""

    def __init__(self, n_dofs):
        self.first_dof = np.zeros(0, dtype=np.int64)  # x-DOF of each framed node
        self.R = np.zeros((0, 3, 3))
        self._frame_of_dof = None
        self._n_dofs = n_dofs

    def set(self, first_dofs, R):
        first_dofs = np.asarray(first_dofs, dtype=np.int64)
        keep = ~np.isin(self.first_dof, first_dofs)
        self.first_dof = np.concatenate([self.first_dof[keep], first_dofs])
        self.R = np.concatenate([self.R[keep], np.asarray(R)])
        self._frame_of_dof = None

    @property
    def frame_of_dof(self):
        if self._frame_of_dof is None:
            self._frame_of_dof = np.full(self._n_dofs, -1, dtype=np.int64)
            self._frame_of_dof[self.first_dof] = np.arange(self.first_dof.size)
        return self._frame_of_dof

    def __bool__(self):
        return self.first_dof.size > 0

    def to_local(self, blocks):
        """Rotate r and K of blocks whose DOF triples are framed position DOFs (in place)."""
        if not self or blocks.dofs.size == 0:
            return blocks
        fod = self.frame_of_dof
        k = blocks.dofs.shape[1]
        for j in range(k - 2):
            f = fod[blocks.dofs[:, j]]
            hit = np.nonzero(f >= 0)[0]
            if hit.size == 0:
                continue
            R = self.R[f[hit]]
            sl = slice(j, j + 3)
            blocks.r[hit, sl] = np.einsum("mab,mb->ma", R, blocks.r[hit, sl])
            if blocks.K is not None:
                blocks.K[hit, sl, :] = np.einsum("mab,mbc->mac", R, blocks.K[hit, sl, :])
                blocks.K[hit, :, sl] = np.einsum("mcb,mab->mca", blocks.K[hit, :, sl], R)
        return blocks

    def to_global(self, first_dofs, vectors):
        """Rotate local-frame triples back to global components: v_glob = Rᵀ v_loc."""
        f = self.frame_of_dof[first_dofs] if self else np.full(len(first_dofs), -1)
        out = np.array(vectors, dtype=float, copy=True)
        hit = f >= 0
        out[hit] = np.einsum("mba,mb->ma", self.R[f[hit]], out[hit])
        return out


def csr_pattern(block_dofs, lo, hi, mpi_comm=None):
    """CSR (indptr, indices) of the owned rows [lo, hi) coupled by the given DOF blocks.

    A block may reach rows of other ranks (a contact pair or coupling between wires on two
    ranks, evaluated by one of them): those entries are sent to every rank, which keeps the
    ones in its rows, so each rank preallocates all that will be added to its rows.
    """
    blocks = [np.ascontiguousarray(d, dtype=np.int64) for d in block_dofs if d.size]
    diag = np.arange(lo, hi, dtype=np.int64)  # Dirichlet rows keep their diagonal
    pairs = [(diag, diag)]
    if mpi_comm is not None and mpi_comm.Get_size() > 1:
        off_r, off_c = [], []
        for dofs in blocks:
            k = dofs.shape[1]
            foreign = dofs[((dofs < lo) | (dofs >= hi)).any(axis=1)]
            rows = np.repeat(foreign, k, axis=1).ravel()
            cols = np.tile(foreign, (1, k)).ravel()
            off = (rows < lo) | (rows >= hi)
            off_r.append(rows[off])
            off_c.append(cols[off])
        off = (np.concatenate(off_r) if off_r else np.zeros(0, np.int64),
               np.concatenate(off_c) if off_c else np.zeros(0, np.int64))
        pairs += mpi_comm.allgather(off)
    # Counting sort by row of every entry (repeats included), then each row sorted and
    # deduplicated in place: memory of one index per entry, no (row, col) key arrays.
    counts = np.zeros(hi - lo, dtype=np.int64)
    for dofs in blocks:
        _count_block_rows(dofs, lo, hi, counts)
    for r, _ in pairs:
        _count_pair_rows(r, lo, hi, counts)
    start = np.concatenate([[0], np.cumsum(counts)])
    cols = np.empty(start[-1], dtype=PETSc.IntType)
    pos = start[:-1].copy()
    for dofs in blocks:
        _fill_block_rows(dofs, lo, hi, pos, cols)
    for r, c in pairs:
        _fill_pair_rows(r, c, lo, hi, pos, cols)
    indptr = _sort_unique_rows(start, cols)
    return indptr.astype(PETSc.IntType), cols[:indptr[-1]].copy()


@nb.njit(cache=True)
def _count_block_rows(dofs, lo, hi, counts):
    m, k = dofs.shape
    for i in range(m):
        for a in range(k):
            if lo <= dofs[i, a] < hi:
                counts[dofs[i, a] - lo] += k


@nb.njit(cache=True)
def _fill_block_rows(dofs, lo, hi, pos, cols):
    m, k = dofs.shape
    for i in range(m):
        for a in range(k):
            r = dofs[i, a] - lo
            if 0 <= r < hi - lo:
                for b in range(k):
                    cols[pos[r] + b] = dofs[i, b]
                pos[r] += k


@nb.njit(cache=True)
def _count_pair_rows(rows, lo, hi, counts):
    for r in rows:
        if lo <= r < hi:
            counts[r - lo] += 1


@nb.njit(cache=True)
def _fill_pair_rows(rows, cols_in, lo, hi, pos, cols):
    for i in range(rows.size):
        r = rows[i] - lo
        if 0 <= r < hi - lo:
            cols[pos[r]] = cols_in[i]
            pos[r] += 1


@nb.njit(cache=True)
def _sort_unique_rows(start, cols):
    """Sort the columns of every row segment start[r]:start[r + 1] and drop repeats,
    compacting to the front of ``cols``; returns the CSR row pointer."""
    n = start.size - 1
    indptr = np.zeros(n + 1, dtype=np.int64)
    w = 0
    for r in range(n):
        seg = cols[start[r]:start[r + 1]]
        seg.sort()
        for j in range(seg.size):
            if j == 0 or seg[j] != seg[j - 1]:
                cols[w] = seg[j]
                w += 1
        indptr[r + 1] = w
    return indptr


def coordinate_sizes(kinematics):
    """Per DOF, the size of the coordinate it changes, in the reference configuration: |X| of
    the node at position DOFs, |t_0| at tangent DOFs, 1 at rotation DOFs (ψ turns triads whose
    entries are at most 1); and whether the current size adds |U| (positions, tangents:
    additive DOFs; ψ is relative to the base triads)."""
    n_dofs = kinematics.layout.n_dofs
    size = np.ones(n_dofs)
    additive = np.zeros(n_dofs)
    ends = kinematics.end_nodes
    size[kinematics.pos_dofs] = np.linalg.norm(kinematics.X[ends], axis=1)[:, None]
    size[kinematics.tan_dofs] = np.linalg.norm(kinematics.tangents[ends], axis=1)[:, None]
    additive[kinematics.pos_dofs] = 1.0
    additive[kinematics.tan_dofs] = 1.0
    return size, additive


@nb.njit(cache=True)
def _absolute_terms(K, r, dofs, values, size, additive):
    """|r_e| + |K_e| m_e of every block, m_e = size + additive |value| at its DOFs (no |K|
    temporary: the beam's are 21 × 21 per element)."""
    n, k, _ = K.shape
    out = np.empty((n, k))
    m = np.empty(k)
    for e in range(n):
        for j in range(k):
            d = dofs[e, j]
            m[j] = size[d] + additive[d] * abs(values[e, j])
        for i in range(k):
            acc = abs(r[e, i])
            for j in range(k):
                acc += abs(K[e, i, j]) * m[j]
            out[e, i] = acc
    return out


class Assembler:
    """Owns the PETSc objects of a run: solution, residual, Jacobian, ghost scatter."""

    def __init__(self, comm, layout, terms, dirichlet, frames, timers, kinematics):
        self.comm = comm
        self.layout = layout
        self.kinematics = kinematics
        self.terms = terms
        self.dirichlet = dirichlet
        self.frames = frames
        self.timers = timers
        rank = comm.getRank()
        self.lo, self.hi = layout.owned_range(rank)
        n_local, n = self.hi - self.lo, layout.n_dofs
        self.U = PETSc.Vec().createMPI((n_local, n), comm=comm)
        self.F = self.U.duplicate()
        self.W = self.U.duplicate()  # work vector (predictor BC increments, output)
        self._absolute = self.U.duplicate()  # Σ_e (|r_e| + |K_e| m_e), see raw_residual
        self._bc_mine = (dirichlet.dofs >= self.lo) & (dirichlet.dofs < self.hi)
        self.bc_dofs = dirichlet.dofs[self._bc_mine]
        self.reaction = np.zeros(self.bc_dofs.size)
        self.force_scale = 0.0
        self.roundoff_scale = 0.0
        self._size, self._additive = coordinate_sizes(kinematics)
        self._free_rows = np.ones(self.hi - self.lo, dtype=bool)
        self._free_rows[self.bc_dofs - self.lo] = False
        self.lam_base = 0.0  # λ_n of the base triads Λ_n (kept by the LoadStepper)
        self._cache = None
        self.J = None
        self._scatter = None
        self.direct_insertion = True  # False: every block through MatSetValues (reference)
        self.rebuild_pattern()

    # -- pattern and ghosts -------------------------------------------------------------
    def rebuild_pattern(self):
        """Preallocate the Jacobian with the exact pattern of the Terms' current blocks and
        import their ghosts. The Mat is re-preallocated in place, so SNES and the KSP keep
        it, also within a Newton solve; PETSc's nonzero state tells the factorization to
        redo its analysis."""
        patterns = [p for t in self.terms for p in t.pattern()]
        indptr, indices = csr_pattern(patterns, self.lo, self.hi, self.comm.tompi4py())
        if self.J is None:
            n_local, n = self.hi - self.lo, self.layout.n_dofs
            self.J = PETSc.Mat().create(comm=self.comm)
            self.J.setSizes(((n_local, n), (n_local, n)))
            self.J.setType(PETSc.Mat.Type.AIJ)
        J = self.J
        J.setPreallocationCSR((indptr, indices))
        J.setOption(PETSc.Mat.Option.NEW_NONZERO_ALLOCATION_ERR, True)
        self._pattern_nnz = indices.size
        self._arrays = AIJArrays.of(J, indptr, indices, self.lo, self.hi)
        self._positions = {}
        if self._arrays is not None:
            self._dirichlet_slots(indptr, indices)
        ghosts = [np.asarray(t.ghost_dofs(), dtype=np.int64) for t in self.terms]
        g = np.unique(np.concatenate(ghosts)) if ghosts else np.zeros(0, dtype=np.int64)
        g = g[(g < self.lo) | (g >= self.hi)]
        self.ghost_dofs = g
        if self._scatter is not None:
            self._scatter.destroy()
            self._ghost_vec.destroy()
        self._ghost_vec = PETSc.Vec().createSeq(g.size, comm=PETSc.COMM_SELF)
        is_from = PETSc.IS().createGeneral(g.astype(PETSc.IntType), comm=PETSc.COMM_SELF)
        self._scatter = PETSc.Scatter().create(self.U, is_from, self._ghost_vec, None)
        is_from.destroy()
        return J

    def _dirichlet_slots(self, indptr, indices):
        """Slots of the entries a Dirichlet condition zeroes (its row or its column) and of
        the diagonals it sets to 1, as ``zeroRowsColumns(rows, diag=1)`` would."""
        constrained = np.zeros(self.layout.n_dofs, dtype=bool)
        constrained[self.dirichlet.dofs] = True
        in_row = np.repeat(constrained[self.lo:self.hi], np.diff(indptr))
        self._bc_zero = self._arrays.entry_slots(in_row | constrained[indices])
        self._bc_diag = self._arrays.positions(self.bc_dofs[:, None]).ravel()

    def bc_target(self, lam):
        """Ū(λ) at the constrained DOFs this rank owns."""
        kin = self.kinematics
        return self.dirichlet.targets(lam, kin.Q0, kin.Qn, self.lam_base)[self._bc_mine]

    def view(self, X):
        self._scatter.scatter(X, self._ghost_vec, addv=PETSc.InsertMode.INSERT_VALUES,
                              mode=PETSc.ScatterMode.FORWARD)
        owned = X.getArray(readonly=True).copy()
        ghost = self._ghost_vec.getArray(readonly=True).copy()
        if self.frames:
            # Terms see global components; framed position DOFs are stored in the local frame.
            f, R = self.frames.first_dof, self.frames.R
            mine = (f >= self.lo) & (f < self.hi)
            idx = (f[mine] - self.lo)[:, None] + np.arange(3)
            owned[idx] = np.einsum("mba,mb->ma", R[mine], owned[idx])
            pos = np.searchsorted(self.ghost_dofs, f)
            pos = np.minimum(pos, max(self.ghost_dofs.size - 1, 0))
            seen = (self.ghost_dofs.size > 0) & (self.ghost_dofs[pos] == f) if self.ghost_dofs.size else np.zeros(f.size, bool)
            gidx = pos[seen][:, None] + np.arange(3)
            ghost[gidx] = np.einsum("mba,mb->ma", R[seen], ghost[gidx])
        return StateView(owned, self.lo, self.ghost_dofs, ghost)

    # -- evaluation -----------------------------------------------------------------------
    def _blocks(self, X, lam):
        """All Term blocks at X. SNES asks for R(X) and then J(X) at the same X: the kernels
        give both at once, so the blocks of the last X are kept and reused."""
        view = self.view(X)  # the blocks depend on the ghosts too, not only on the owned part
        c = self._cache
        if (c is not None and c[0] == lam and np.array_equal(c[1].owned, view.owned)
                and np.array_equal(c[1].ghost_values, view.ghost_values)):
            return c[2]
        out = []
        for term in self.terms:
            with self.timers.section(term.timer):
                for b in term.evaluate(view, lam, True):
                    out.append(self.frames.to_local(b))
        self._cache = (lam, view, out)
        return out

    def evaluate(self, X, lam):
        """Let every Term evaluate at X (nothing is recomputed if X was the last state
        evaluated), so that what the Terms keep of their last evaluation is X's."""
        self._blocks(X, lam)

    def invalidate(self):
        """Forget the cached blocks (Term state such as contact history changed)."""
        self._cache = None

    def _absolute_contribution(self, b, view):
        """|r_e| + |K_e| m_e of a block, m_e the current sizes of its coordinates (|X| + |u|,
        |t_0| + |Δt|, 1 for ψ): the size of the terms whose sum r_e is, and of the change of
        r_e when every coordinate moves by its own round-off."""
        if b.K is None or b.dofs.size == 0:
            return np.abs(b.r)
        return _absolute_terms(np.ascontiguousarray(b.K), b.r, b.dofs, view.values(b.dofs),
                               self._size, self._additive)

    def raw_residual(self, X, F, lam):
        """F = f_int + f_contact + f_coupling − f_ext on every DOF; keeps the reactions, the
        force scale and the round-off scale of the convergence test.

        Round-off scale: ‖Σ_e (|r_e| + |K_e| m_e)‖ over the free rows, the blocks assembled
        in absolute value into a work vector. Computing r_e loses ε_mach of the terms it adds
        (|r_e|) and ε_mach of every coordinate it reads (|K_e| m_e: N = EA Γ of a wire far from
        the origin, a penalty force ε_C g with g a difference of coordinates), so no residual
        can be trusted below a small multiple of ε_mach times this.
        """
        blocks = self._blocks(X, lam)
        view = self._cache[1]
        with self.timers.section("assembly"):
            F.zeroEntries()
            A = self._absolute
            A.zeroEntries()
            for b in blocks:
                idx = b.dofs.ravel().astype(PETSc.IntType)
                F.setValues(idx, b.r.ravel(), addv=PETSc.InsertMode.ADD_VALUES)
                A.setValues(idx, self._absolute_contribution(b, view).ravel(),
                            addv=PETSc.InsertMode.ADD_VALUES)
            F.assemble()
            A.assemble()
            arr = F.getArray(readonly=True)
            self.reaction = arr[self.bc_dofs - self.lo].copy()
            free = A.getArray(readonly=True)[self._free_rows]
            # Force scale of the convergence test: reactions plus the applied forces.
            force2 = float(self.reaction @ self.reaction) + sum(
                t.applied_force_norm2(lam) for t in self.terms if hasattr(t, "applied_force_norm2"))
            force2, roundoff2 = self.comm.tompi4py().allreduce(np.array([force2, free @ free]))
            self.force_scale = np.sqrt(force2)
            self.roundoff_scale = np.sqrt(roundoff2)

    def residual(self, X, F, lam):
        """The raw residual with the constrained rows replaced by U − Ū(λ)."""
        self.raw_residual(X, F, lam)
        with self.timers.section("assembly"):
            arr = F.getArray()
            idx = self.bc_dofs - self.lo
            x = X.getArray(readonly=True)
            arr[idx] = x[idx] - self.bc_target(lam)
            F.setArray(arr)

    def refresh_pattern(self):
        """Re-preallocate when a Term's pattern grew (it sets ``changed``), e.g. a contact
        pair that became active outside its pattern in a Newton iteration; collective.
        True if the pattern was rebuilt."""
        grown = [t for t in self.terms if getattr(t, "changed", False)]
        for t in grown:
            t.changed = False
        if not self.comm.tompi4py().allreduce(len(grown)):
            return False
        self.rebuild_pattern()
        return True

    def raw_jacobian(self, X, J, lam):
        blocks = self._blocks(X, lam)
        with self.timers.section("assembly"):
            self.refresh_pattern()  # J is self.J: the blocks may reach beyond its pattern
            J.zeroEntries()
            arrays = self._direct_arrays(J)
            # (index in the Terms' block list, DOFs, K) of the blocks with a tangent
            blocks = [(i, b.dofs, np.ascontiguousarray(b.K)) for i, b in enumerate(blocks)
                      if b.K is not None and b.dofs.size]
            if arrays is not None:
                slots = {i: self._block_slots(i, d) for i, d, _ in blocks}
                with arrays.values() as (a, b):
                    for i, _, K in blocks:
                        add_blocks(K, slots[i][0], a, b)
            for i, d, K in blocks:
                if arrays is not None:
                    # Only the blocks reaching rows of other ranks, their owned rows zeroed
                    # (added above): those entries need the assembly's communication.
                    crossing = slots[i][1]
                    if not crossing.any():
                        continue
                    owned = (d[crossing] >= self.lo) & (d[crossing] < self.hi)
                    d, K = d[crossing], K[crossing] * ~owned[:, :, None]
                d = np.ascontiguousarray(d, dtype=PETSc.IntType)
                J.setValuesRCV(d, d, np.ascontiguousarray(K), addv=PETSc.InsertMode.ADD_VALUES)
            J.assemble()

    def _direct_arrays(self, J):
        """The value arrays blocks are added to directly, if J is the Mat they belong to."""
        if self.direct_insertion and self._arrays is not None and J.handle == self.J.handle:
            return self._arrays
        return None

    def _block_slots(self, i, dofs):
        """(slots, crossing) of block list i: its entries' slots in the Mat's arrays and
        which blocks reach rows of other ranks; found again only when its DOFs changed (the
        beam's never do between pattern rebuilds)."""
        known = self._positions.get(i)
        if known is None or known[0].shape != dofs.shape or not np.array_equal(known[0], dofs):
            pos = self._arrays.positions(dofs)
            known = (dofs.copy(), pos, (pos[:, :, 0] < 0).any(axis=1))
            self._positions[i] = known
        return known[1:]

    def jacobian(self, X, J, lam):
        self.raw_jacobian(X, J, lam)
        with self.timers.section("assembly"):
            if self._direct_arrays(J) is not None:
                self._arrays.assign(self._bc_zero, 0.0)
                self._arrays.assign(self._bc_diag, 1.0)
                J.stateIncrease()  # new values for whatever factors J next
            else:
                J.zeroRowsColumns(self.bc_dofs.astype(PETSc.IntType), diag=1.0)

    def tangent_predictor(self, X, lam_new, ksp, dX):
        """dX solving K_ff dX_f = −R_f(X; λ_new) − K_fc ΔŪ_c with dX_c = ΔŪ_c = Ū(λ_new) − X_c,
        at the last converged state X: the load and the prescribed increments carried through
        the tangent, instead of moving the constrained nodes alone."""
        self.raw_residual(X, self.F, lam_new)
        self.raw_jacobian(X, self.J, lam_new)
        with self.timers.section("assembly"):
            step = self.W
            step.zeroEntries()
            arr = step.getArray()
            idx = self.bc_dofs - self.lo
            arr[idx] = self.bc_target(lam_new) - X.getArray(readonly=True)[idx]
            step.setArray(arr)
            self.F.scale(-1.0)
            self.J.zeroRowsColumns(self.bc_dofs.astype(PETSc.IntType), 1.0, step, self.F)
        with self.timers.section("linear_solve"):
            ksp.setOperators(self.J)
            ksp.solve(self.F, dX)

    def impose_dirichlet(self, X, lam):
        """Set the constrained DOFs of X to Ū(λ) (before a solve)."""
        arr = X.getArray()
        arr[self.bc_dofs - self.lo] = self.bc_target(lam)
        X.setArray(arr)

    def mallocs(self):
        return int(self.J.getInfo()["mallocs"])
