"""The round-off floor of the convergence test (docs/solver.md) accepts what round-off allows
and nothing more.

At converged states of the hard cases whose residual stagnates on round-off (a 15 µm wire
10 mm from the origin, a wall with ε_C = 1e10; ``atol`` = 0 so only the floor can accept),
the convergence test must accept the state itself and refuse it after a perturbation far
below any physical tolerance but far above round-off: every free position moved by ±1e-12 mm
(≈ 500 ulps of a 10 mm coordinate), or the load factor off by 1e-4.
"""
import numpy as np
import pytest

import fdpetsc  # noqa: F401
from petsc4py import PETSc

from tests.conftest import write_scene
from tests.hard import test_stiff_wall, test_thin_wires

ITERATING = PETSc.SNES.ConvergedReason.CONVERGED_ITERATING


def converged_stepper(tmp_path, scene):
    from fdpetsc.driver import prepare
    from fdpetsc.solver import LoadStepper

    scene["solver"]["atol"] = 0.0
    _, _, problem, _, _ = prepare(write_scene(tmp_path, scene))
    stepper = LoadStepper(problem, problem.scene.solver, log=lambda *a: None)
    stepper.run()
    assert stepper.lam == 1.0
    return stepper


def convergence_test(stepper, U, lam):
    """The stepper's convergence test at the state U and load factor λ (first iteration:
    only atol = 0 and the floor can accept); returns (reason, |R|, floor)."""
    asm = stepper.assembler
    asm.residual(U, asm.F, lam)
    fnorm = asm.F.norm()
    return stepper._converged(None, 0, (0.0, 0.0, fnorm)), fnorm, stepper.residual_floor


@pytest.mark.parametrize("case", ["thin wire 10 mm from the origin", "wall with ε_C = 1e10"])
def test_floor_accepts_round_off_and_refuses_a_perturbed_state(tmp_path, case):
    scene = (test_thin_wires.scene(origin=10.0) if case.startswith("thin")
             else test_stiff_wall.scene(1.0e10))
    stepper = converged_stepper(tmp_path, scene)
    asm = stepper.assembler
    reason, fnorm, floor = convergence_test(stepper, asm.U, 1.0)
    assert reason > 0 and fnorm <= floor  # the converged state itself

    kin = stepper.problem.model.kinematics
    free = np.setdiff1d(kin.pos_dofs.ravel(), asm.bc_dofs)
    moved = asm.U.duplicate()
    asm.U.copy(moved)
    arr = moved.getArray()
    arr[free] += 1e-12 * np.random.default_rng(0).choice([-1.0, 1.0], free.size)
    moved.setArray(arr)
    reason, fnorm, floor = convergence_test(stepper, moved, 1.0)
    assert reason == ITERATING and fnorm > 10.0 * floor, (fnorm, floor)

    reason, fnorm, floor = convergence_test(stepper, asm.U, 1.0 + 1e-4)
    assert reason == ITERATING and fnorm > 10.0 * floor, (fnorm, floor)
