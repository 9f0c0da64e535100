"""Adding dense blocks straight into the value arrays of a PETSc AIJ matrix.

``MatSetValues`` finds every entry by a search in its row, ≈ 12 ns per entry here: for the
tensile braid (1,920 beam blocks of 21 × 21) a tenth of a Newton iteration. Between two
pattern rebuilds the Jacobian's pattern is fixed and known exactly (the CSR it was
preallocated with, ``assembly.csr_pattern``), so the position of a block's entries in the
matrix's value arrays is found once, and every later assembly is a scatter-add
K_e[i, j] → a[pos_e[i, j]]. The layout of the values of the owned rows is

- SeqAIJ (one rank): the preallocation's CSR, row by row, columns ascending;
- MPIAIJ: the diagonal block A (columns in the owned range) and the off-diagonal block B
  (the other columns), each in the CSR order of its columns; B's compressed column numbering
  keeps the order of the global column indices.

petsc4py 3.18 wraps neither ``MatSeqAIJGetArray`` nor ``MatMPIAIJGetSeqAIJ`` (nor the COO
assembly of later PETSc): they are called through ctypes on the library petsc4py loaded.
Entries in rows another rank owns (a contact pair between wires of two ranks) have no place
in this rank's arrays: they still go through ``MatSetValues`` and the assembly's
communication. Writing the arrays of an MPIAIJ Mat does not change its object state (the
restore raises the state of the SeqAIJ blocks only), and the state is what tells the
factorization that the values changed: after writing, the caller raises it
(``Mat.stateIncrease``, or ``MatAssemblyEnd``).
"""
import ctypes
import functools
import glob
import os
from contextlib import contextmanager

import numba as nb
import numpy as np

import fdpetsc  # noqa: F401  (environment for petsc4py)
from petsc4py import PETSc


@functools.lru_cache(maxsize=None)
def petsc_library():
    """The PETSc shared library this process's petsc4py uses (ctypes), or None if it cannot
    be found: the one mapped into the process (Linux), else PETSC_DIR/PETSC_ARCH/lib."""
    paths = []
    try:
        with open("/proc/self/maps") as maps:
            for line in maps:
                path = line.split()[-1]
                if os.path.basename(path).startswith("libpetsc") and ".so" in path:
                    paths.append(path)
    except OSError:
        pass
    if not paths:
        import petsc4py

        cfg = petsc4py.get_config()
        paths = sorted(glob.glob(os.path.join(cfg["PETSC_DIR"], cfg.get("PETSC_ARCH") or "",
                                              "lib", "libpetsc*.so*")))
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        if hasattr(lib, "MatSeqAIJGetArray") and hasattr(lib, "MatMPIAIJGetSeqAIJ"):
            return lib
    return None


def _check(code, name):
    if code:
        raise RuntimeError(f"PETSc {name} failed with error code {code}")


class AIJArrays:
    """Positions of the owned rows' entries of an AIJ Mat preallocated with (indptr, indices)
    in its value arrays, and access to those arrays."""

    def __init__(self, J, indptr, indices, lo, hi, lib):
        self.J = J
        self.lo = lo
        self.indptr, self.indices = indptr, indices  # PETSc's integers, not copied
        self._lib = lib
        self._mpi = J.getType() == PETSc.Mat.Type.MPIAIJ
        # Slot of CSR entry k in [A values | B values]: its rank among the A (B) entries.
        # 32-bit while they fit: one slot per entry of the (large) PED pattern.
        self._index_type = np.int32 if indices.size < 2**31 else np.int64
        self.slot = np.empty(indices.size, dtype=self._index_type)
        if self._mpi:
            diag = (indices >= lo) & (indices < hi)
            self.n_a = int(diag.sum())
            self.slot[diag] = np.arange(self.n_a)
            self.slot[~diag] = self.n_a + np.arange(indices.size - self.n_a)
        else:
            self.n_a = indices.size
            self.slot[:] = np.arange(self.n_a)
        self.n_b = indices.size - self.n_a
        stored = int(J.getInfo(PETSc.Mat.InfoType.LOCAL)["nz_used"])
        wrong = J.getComm().tompi4py().allreduce(int(stored != indices.size))
        if wrong:  # on every rank, so that none waits in a collective
            raise RuntimeError(f"the Mat stores {stored} entries in the owned rows of this "
                               f"rank, its preallocation has {indices.size} ({wrong} ranks "
                               "differ)")

    @classmethod
    def of(cls, J, indptr, indices, lo, hi):
        """The arrays of J, or None when J is not (Seq|MPI)AIJ of real doubles or PETSc's
        library cannot be reached (then blocks go through MatSetValues)."""
        lib = petsc_library()
        if (lib is None or PETSc.ScalarType is not np.float64
                or J.getType() not in (PETSc.Mat.Type.SEQAIJ, PETSc.Mat.Type.MPIAIJ)):
            return None
        return cls(J, indptr, indices, lo, hi, lib)

    def positions(self, dofs):
        """pos (m, k, k) of the blocks coupling the DOFs ``dofs`` (m, k): the slot of entry
        (dofs[e, i], dofs[e, j]) in [A | B], −1 in rows other ranks own."""
        dofs = np.ascontiguousarray(dofs, dtype=np.int64)
        m, k = dofs.shape
        out = np.empty((m, k, k), dtype=self._index_type)
        missing = _block_positions(dofs, self.lo, self.indptr, self.indices, self.slot, out)
        if missing:
            raise RuntimeError(f"{missing} block entries lie outside the Jacobian's pattern")
        return out

    def entry_slots(self, where):
        """Slots of the CSR entries selected by the boolean mask ``where`` (CSR order)."""
        return self.slot[where]

    def assign(self, slots, value):
        """Set the entries at ``slots`` (in [A | B]) to ``value``."""
        with self.values() as (a, b):
            _assign(slots, value, a, b)

    @contextmanager
    def values(self):
        """(a, b): the value arrays of A and B (b empty on one rank), writable, as NumPy views."""
        lib, h = self._lib, ctypes.c_void_p(self.J.handle)
        if self._mpi:
            ad, ao = ctypes.c_void_p(), ctypes.c_void_p()
            colmap = ctypes.POINTER(ctypes.c_int)()
            _check(lib.MatMPIAIJGetSeqAIJ(h, ctypes.byref(ad), ctypes.byref(ao), ctypes.byref(colmap)),
                   "MatMPIAIJGetSeqAIJ")
            mats = [(ad, self.n_a), (ao, self.n_b)]
        else:
            mats = [(h, self.n_a)]
        opened, views = [], []
        try:
            for mat, n in mats:
                p = ctypes.POINTER(ctypes.c_double)()
                _check(lib.MatSeqAIJGetArray(mat, ctypes.byref(p)), "MatSeqAIJGetArray")
                opened.append((mat, p))
                views.append(np.ctypeslib.as_array(p, shape=(n,)) if n else np.zeros(0))
            if len(views) == 1:
                views.append(np.zeros(0))
            yield views
        finally:
            for mat, p in opened:
                _check(lib.MatSeqAIJRestoreArray(mat, ctypes.byref(p)), "MatSeqAIJRestoreArray")


@nb.njit(cache=True)
def _block_positions(dofs, lo, indptr, indices, slot, out):
    """Fill out[e, i, j] with the slot of entry (dofs[e, i], dofs[e, j]) (binary search in the
    row's ascending columns), −1 for rows outside [lo, lo + n_rows); returns how many entries
    of owned rows are not in the pattern."""
    m, k = dofs.shape
    n_rows = indptr.size - 1
    missing = 0
    for e in range(m):
        for i in range(k):
            r = dofs[e, i] - lo
            if r < 0 or r >= n_rows:
                for j in range(k):
                    out[e, i, j] = -1
                continue
            s, t = indptr[r], indptr[r + 1]
            for j in range(k):
                c = dofs[e, j]
                a, b = s, t
                while a < b:
                    h = (a + b) >> 1
                    if indices[h] < c:
                        a = h + 1
                    else:
                        b = h
                if a < t and indices[a] == c:
                    out[e, i, j] = slot[a]
                else:
                    out[e, i, j] = -1
                    missing += 1
    return missing


@nb.njit(cache=True)
def add_blocks(K, pos, a, b):
    """a[p] += K[e, i, j] (p = pos[e, i, j] < len(a)), b[p − len(a)] += K[e, i, j] otherwise;
    entries with p < 0 (rows of other ranks) are skipped."""
    m, k, _ = K.shape
    n_a = a.size
    for e in range(m):
        for i in range(k):
            for j in range(k):
                p = pos[e, i, j]
                if p < 0:
                    continue
                if p < n_a:
                    a[p] += K[e, i, j]
                else:
                    b[p - n_a] += K[e, i, j]


@nb.njit(cache=True)
def _assign(slots, value, a, b):
    n_a = a.size
    for p in slots:
        if p < n_a:
            a[p] = value
        else:
            b[p - n_a] = value
