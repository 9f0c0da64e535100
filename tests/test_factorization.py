"""The default factorization: MUMPS LDLᵀ when every Term's tangent is symmetric, LU with a
dead moment load. The symmetry is checked on the assembled Jacobian at a perturbed state with
wire–wire contact, tube contact and couplings active, and the LDLᵀ solve against LU."""
import numpy as np
import pytest

import fdpetsc  # noqa: F401
from petsc4py import PETSc

from tests.beam.test_mechanics import cantilever
from tests.conftest import end_treatment_scene, write_scene
from tests.test_gap_limit import BRAID


def braid_in_tube(out):
    s = end_treatment_scene(BRAID, 8.0, 2.2, {"type": "uniform", "final_inner_radius": 1.9},
                            solver={"steps": 4}, output={"dir": str(out), "vtu": False})
    for c in ("beam_to_beam", "beam_to_surface"):
        s["contact"][c].update(law="linear_quadratic", regularization=0.01)
    return s


def perturbed_jacobian(path, lam, size, seed=1):
    """(problem, J at U = size · noise, U): displacements and rotation vectors alike."""
    from fdpetsc.driver import prepare

    _, _, problem, _, _ = prepare(path)
    asm = problem.assembler
    U = asm.U.duplicate()
    U.setArray(size * np.random.default_rng(seed).standard_normal(U.getLocalSize()))
    asm.impose_dirichlet(U, lam)
    problem.begin_step(U, lam)
    asm.jacobian(U, asm.J, lam)
    return problem, asm.J, U


def asymmetry(J):
    """‖J − Jᵀ‖∞ and ‖J − Jᵀ‖∞ / ‖J‖∞."""
    Jt = J.transpose(PETSc.Mat())
    Jt.axpy(-1.0, J, structure=PETSc.Mat.Structure.DIFFERENT_NONZERO_PATTERN)
    d = Jt.norm(PETSc.NormType.INFINITY)
    return d, d / J.norm(PETSc.NormType.INFINITY)


def solve(J, b, pc_type):
    ksp = PETSc.KSP().create(comm=J.getComm())
    ksp.setType("preonly")
    ksp.getPC().setType(pc_type)
    ksp.getPC().setFactorSolverType("mumps")
    ksp.setOperators(J)
    x = b.duplicate()
    ksp.solve(b, x)
    return x


def test_contact_jacobian_is_symmetric_and_ldlt_solves_it_like_lu(tmp_path):
    problem, J, U = perturbed_jacobian(write_scene(tmp_path, braid_in_tube(tmp_path / "out")),
                                       lam=1.0, size=2e-3)
    b2b, tube, coupling = problem.terms[1:4]
    assert [t.name for t in (b2b, tube, coupling)] == \
        ["beam-to-beam contact", "beam-to-surface contact", "positional coupling"]
    # The state exercises every Term's tangent: pairs and tube points in the force range.
    from fdpetsc.contact.pairs import STATUS_ACTIVE

    in_force_range = (b2b._last.status == STATUS_ACTIVE) & (b2b._last.gap < 0.01)
    assert in_force_range.sum() > 5 and np.count_nonzero(np.abs(tube._res).sum(1)) > 10
    assert problem.symmetric_tangent
    assert asymmetry(J)[1] < 1e-13
    b = J.createVecLeft()
    b.setArray(np.random.default_rng(2).standard_normal(b.getLocalSize()))
    x_lu, x_ldlt = solve(J, b, "lu"), solve(J, b, "cholesky")
    x_ldlt.axpy(-1.0, x_lu)
    assert x_ldlt.norm() < 1e-9 * x_lu.norm()


def test_moment_load_makes_the_tangent_unsymmetric_and_selects_lu(tmp_path):
    from fdpetsc.solver import LoadStepper

    path = write_scene(tmp_path, cantilever(4, moment=0.5, out=str(tmp_path / "out")))
    problem, J, _ = perturbed_jacobian(path, lam=1.0, size=0.3)
    assert not problem.symmetric_tangent
    # The flag is not merely conservative: the asymmetry is of the moment's size |M| |ψ|.
    assert asymmetry(J)[0] > 0.02
    from fdpetsc.scene import load_scene

    stepper = LoadStepper(problem, load_scene(path).solver, log=lambda *a: None)
    assert stepper.snes.getKSP().getPC().getType() == "lu"


@pytest.mark.parametrize("pc_type", [None, "lu"])
def test_symmetric_scene_defaults_to_ldlt_unless_the_scene_says_otherwise(tmp_path, pc_type):
    from fdpetsc.driver import prepare
    from fdpetsc.solver import LoadStepper

    scene = cantilever(4, load=1.0, out=str(tmp_path / "out"))
    if pc_type:
        scene["solver"]["petsc_options"] = {"pc_type": pc_type}
    path = write_scene(tmp_path, scene)
    s, _, problem, _, _ = prepare(path)
    assert problem.symmetric_tangent
    stepper = LoadStepper(problem, s.solver, log=lambda *a: None)
    assert stepper.snes.getKSP().getPC().getType() == (pc_type or "cholesky")
