"""The solver's PETSc options: the default factorization (MUMPS LDLᵀ when every Term's
tangent is symmetric and the package is MUMPS, LU otherwise: the symmetry is checked on the
assembled Jacobian at a perturbed state with wire–wire contact, tube contact and couplings
active, and the LDLᵀ solve against LU), the cap of the secant line searches, and scene MUMPS
controls kept for the whole run."""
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


def _settings(tmp_path, line_search="basic", **petsc_options):
    from fdpetsc.scene import load_scene

    scene = cantilever(4, load=1.0, out=str(tmp_path / "out"), line_search=line_search)
    if petsc_options:
        scene["solver"]["petsc_options"] = petsc_options
    return load_scene(write_scene(tmp_path, scene)).solver


@pytest.mark.parametrize("line_search, petsc_options, capped", [
    ("l2", {}, True),
    ("cp", {}, True),
    ("basic", {}, False),
    ("basic", {"snes_linesearch_type": "l2"}, True),      # the search that runs is l2
    ("l2", {"snes_linesearch_type": "bt"}, False),        # bt reads maxstep as a length
    ("l2", {"snes_linesearch_maxstep": "3"}, False),      # the scene's own cap stays
])
def test_the_line_search_that_runs_decides_the_cap(tmp_path, line_search, petsc_options, capped):
    from fdpetsc.solver import solver_options

    opts = solver_options(_settings(tmp_path, line_search, **petsc_options), True)
    assert (opts.get("snes_linesearch_maxstep") == 1.0) == capped


@pytest.mark.parametrize("package, pc_type", [("mumps", "cholesky"), ("umfpack", "lu"),
                                              ("petsc", "lu")])
def test_ldlt_only_with_mumps(tmp_path, package, pc_type):
    from fdpetsc.solver import solver_options

    opts = solver_options(_settings(tmp_path, pc_factor_mat_solver_type=package), True)
    assert opts["pc_type"] == pc_type


def test_scene_mumps_controls_reach_every_factorization(tmp_path):
    """MUMPS reads ICNTL at each analysis, after setFromOptions: the scene's value must still
    be in the database then, and a later run in the process must not inherit it."""
    from fdpetsc.driver import prepare
    from fdpetsc.solver import LoadStepper

    scene = cantilever(4, load=1.0, steps=2, out=str(tmp_path / "a"))
    scene["solver"]["petsc_options"] = {"mat_mumps_icntl_14": 55}
    s, _, problem, _, _ = prepare(write_scene(tmp_path, scene, "a.yaml"))
    stepper = LoadStepper(problem, s.solver, log=lambda *a: None)
    stepper.run()
    assert stepper.snes.getKSP().getPC().getFactorMatrix().getMumpsIcntl(14) == 55
    s, _, problem, _, _ = prepare(write_scene(tmp_path, cantilever(4, load=1.0, steps=2,
                                                                   out=str(tmp_path / "b")), "b.yaml"))
    stepper = LoadStepper(problem, s.solver, log=lambda *a: None)
    stepper.run()
    assert stepper.snes.getKSP().getPC().getFactorMatrix().getMumpsIcntl(14) != 55


@pytest.mark.parametrize("loads, pc_type", [({"load": 1.0}, "cholesky"), ({"moment": 0.5}, "lu")])
def test_run_json_names_the_factorization(tmp_path, loads, pc_type):
    from tests.conftest import read_run, run_inprocess

    path = write_scene(tmp_path, cantilever(4, steps=2, out=str(tmp_path / "out"), **loads))
    assert run_inprocess("run", path) == 0
    # LDLᵀ counts the tangent's negative eigenvalues: none for a stable cantilever.
    assert read_run(tmp_path / "out")["linear_solver"] == {
        "ksp_type": "preonly", "pc_type": pc_type, "package": "mumps",
        **({"negative_pivots": 0} if pc_type == "cholesky" else {})}


def test_negative_pivots_count_the_buckling_modes_of_a_compressed_column(tmp_path, capsys):
    """A straight cantilever (EI = 1, L = 1, round, L/R = 1000) compressed along its axis
    stays straight, and its tangent has as many negative eigenvalues as buckling modes below
    the load: none below Euler's P_cr = π² EI / (4 L²), two (one per bending plane) between
    P_cr and the second mode at 9 P_cr. Each step here is solved by the tangent predictor (a
    linear axial response), so the last tangent factored in step k is the one at the start
    state, λ P = 0, 0.4, 0.8, 1.2 P_cr. The run reports the count per step and warns when
    it grows."""
    import h5py

    from tests.conftest import read_run, run_inprocess

    p_cr = np.pi**2 / 4.0
    scene = cantilever(8, steps=4, grow_factor=1.0, out=str(tmp_path / "out"))
    scene["loads"] = [{"set": "tip", "force": [-1.6 * p_cr, 0.0, 0.0]}]  # λ P = 0.4 … 1.6 P_cr
    assert run_inprocess("run", write_scene(tmp_path, scene)) == 0
    with h5py.File(tmp_path / "out" / "results.h5", "r") as h5:
        steps = h5["steps"]
        counts = [int(steps[f"{k:06d}"].attrs["tangent_negative_pivots"]) for k in (1, 2, 3, 4)]
        iterations = [int(steps[f"{k:06d}"].attrs["newton_iterations"]) for k in (1, 2, 3, 4)]
    assert iterations == [0, 0, 0, 0]
    assert counts == [0, 0, 0, 2]
    assert read_run(tmp_path / "out")["linear_solver"]["negative_pivots"] == 2
    log = capsys.readouterr().out
    assert log.count("the tangent has 2 negative eigenvalue(s)") == 1
    assert "step    4  warning: the tangent has 2 negative eigenvalue(s)" in log


def test_no_negative_pivot_count_without_a_factorization(tmp_path):
    """After a failed factorization the PC is reset (``_linear_solve_failure``): a step
    accepted then (its last relaxation repeat undone) reports no count instead of failing."""
    from fdpetsc.driver import prepare
    from fdpetsc.solver import LoadStepper

    s, _, problem, _, _ = prepare(write_scene(tmp_path, cantilever(4, load=1.0, steps=2,
                                                                   out=str(tmp_path / "o"))))
    stepper = LoadStepper(problem, s.solver, log=lambda *a: None)
    stepper.run()
    assert stepper.negative_pivots == 0
    stepper.snes.getKSP().getPC().reset()
    assert stepper._count_negative_pivots() is None
