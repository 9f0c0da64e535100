"""Blocks added straight into the AIJ value arrays (fdpetsc/aij_arrays.py) give the Jacobian
MatSetValues gives, entry for entry, with and without the Dirichlet rows and columns, on one
rank and on two (where contact pairs between wires of both ranks take the communicating
path): a braid in a tube at a perturbed state with wire–wire contact, tube contact and
couplings active."""
import json
import sys

import numpy as np
import pytest

import fdpetsc  # noqa: F401
from petsc4py import PETSc

from tests.conftest import run_cli, write_scene
from tests.test_factorization import braid_in_tube


def mumps_lu(J):
    ksp = PETSc.KSP().create(comm=J.getComm())
    ksp.setType("preonly")
    ksp.getPC().setType("lu")
    ksp.getPC().setFactorSolverType("mumps")
    ksp.setOperators(J)
    return ksp


# The two insertions evaluate the same state twice, and each contact projection starts from
# the last evaluation's point (contact/term.py): equal to the projections' round-off (a few
# 1e-15 of ‖J‖∞), not bit for bit; solutions with them differ by that times the condition
# number (a few 1e-12). A misplaced block, or a factorization blind to new values, is of
# the order of 1.
ROUNDOFF = 1e-13


def compare(path):
    """Largest |J_direct − J_setvalues| / ‖J‖∞ of the raw and the constrained Jacobian, the
    number of blocks reaching another rank's rows, and the Jacobian's nnz."""
    from fdpetsc.driver import prepare

    _, _, problem, _, _ = prepare(path)
    asm = problem.assembler
    U = asm.U.duplicate()
    U.setArray(2e-3 * np.random.default_rng(1).standard_normal(U.getLocalSize()))
    asm.impose_dirichlet(U, 1.0)
    problem.begin_step(U, 1.0)
    out = {}
    for name in ("raw_jacobian", "jacobian"):
        mats = []
        for direct in (True, False):
            asm.direct_insertion = direct
            asm.invalidate()
            getattr(asm, name)(U, asm.J, 1.0)
            mats.append(asm.J.copy())
        diff = mats[0].copy()
        diff.axpy(-1.0, mats[1], structure=PETSc.Mat.Structure.SAME_NONZERO_PATTERN)
        out[name] = diff.norm(PETSc.NormType.INFINITY) / mats[1].norm(PETSc.NormType.INFINITY)
    mpi = PETSc.COMM_WORLD.tompi4py()
    asm.direct_insertion = True
    crossing = sum(int(c[2].sum()) for c in asm._positions.values())
    out["crossing_blocks"] = mpi.allreduce(crossing)
    out["nnz"] = int(asm.J.getInfo(PETSc.Mat.InfoType.GLOBAL_SUM)["nz_used"])
    out["direct"] = asm._arrays is not None
    # Dirichlet columns in the off-diagonal block B (a coupling or pair across ranks).
    out["dirichlet_in_b"] = mpi.allreduce(int((asm._bc_zero >= asm._arrays.n_a).sum()))
    # A factorization kept from the last Jacobian sees the new values of the next one, and
    # a rebuilt (grown) pattern gets its slots anew.
    ksp = mumps_lu(asm.J)
    b = asm.F.duplicate()
    b.setArray(np.random.default_rng(3).standard_normal(b.getLocalSize()))
    x = b.duplicate()
    ksp.solve(b, x)
    V = U.copy()
    V.axpy(0.5, U)
    asm.impose_dirichlet(V, 1.0)
    problem.terms[1].pattern_reach = np.inf  # every candidate pair into the pattern
    problem.begin_step(V, 1.0)
    asm.invalidate()
    asm.jacobian(V, asm.J, 1.0)
    ksp.setOperators(asm.J)
    ksp.solve(b, x)
    asm.direct_insertion = False
    asm.invalidate()
    asm.jacobian(V, asm.J, 1.0)
    fresh = mumps_lu(asm.J.copy())
    y = b.duplicate()
    fresh.solve(b, y)
    y.axpy(-1.0, x)
    out["kept_factorization"] = y.norm() / x.norm()
    out["nnz_grown"] = int(asm.J.getInfo(PETSc.Mat.InfoType.GLOBAL_SUM)["nz_used"])
    return out


@pytest.fixture(scope="module")
def scene_path(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("aij")
    return write_scene(tmp, braid_in_tube(tmp / "out"))


def test_direct_insertion_equals_matsetvalues_on_one_rank(scene_path):
    r = compare(scene_path)
    assert r["direct"]
    assert r["raw_jacobian"] < ROUNDOFF and r["jacobian"] < ROUNDOFF, r
    assert r["crossing_blocks"] == 0
    assert r["nnz_grown"] > r["nnz"] and r["kept_factorization"] < 1e3 * ROUNDOFF, r


def test_direct_insertion_equals_matsetvalues_on_two_ranks(scene_path):
    p = run_cli([scene_path], ranks=2, timeout=300, module="tests.test_aij_arrays")
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout.strip().splitlines()[-1])
    assert r["direct"] and r["crossing_blocks"] > 0 and r["dirichlet_in_b"] > 0, r
    assert r["raw_jacobian"] < ROUNDOFF and r["jacobian"] < ROUNDOFF, r
    assert r["nnz_grown"] > r["nnz"] and r["kept_factorization"] < 1e3 * ROUNDOFF, r


def test_a_block_outside_the_pattern_is_an_error(scene_path):
    from fdpetsc.driver import prepare

    _, _, problem, _, _ = prepare(scene_path)
    arrays = problem.assembler._arrays
    n = problem.assembler.layout.n_dofs
    with pytest.raises(RuntimeError, match="outside the Jacobian's pattern"):
        arrays.positions(np.array([[0, n - 1]]))


if __name__ == "__main__":
    result = compare(sys.argv[1])
    if PETSc.COMM_WORLD.getRank() == 0:
        print(json.dumps(result))
