"""Viscous stabilization (fdpetsc/stabilization.py): its lumped mass against the HRZ lumping of
the consistent cubic-Hermite mass, relaxation at λ = 1 back to the static solution (elastica
cantilever), and a mechanism (a hinged pendulum) that Newton cannot start without it."""
import math

import numpy as np
import pytest

from fdpetsc.layout import build_layout
from fdpetsc.stabilization import lumped_weights
from tests.beam.test_mechanics import E, L, R, cantilever, tip_after_run
from tests.conftest import read_monitors, read_run, run_inprocess, write_scene
from tests.references.elastica import cantilever_tip_load


def hermite_basis(xi, l):
    """Cubic Hermite centerline basis on [−1, 1] for [x_a, t_a, x_b, t_b], t = dx/ds."""
    return np.array([(1 - xi) ** 2 * (2 + xi) / 4, l / 2 * (1 - xi) ** 2 * (1 + xi) / 4,
                     (1 + xi) ** 2 * (2 - xi) / 4, l / 2 * (1 + xi) ** 2 * (xi - 1) / 4])


def test_lumped_mass_is_the_hrz_lumping_of_the_consistent_hermite_mass():
    l, r_w = 0.7, 0.05
    xi, w = np.polynomial.legendre.leggauss(6)
    M = sum(wq * l / 2 * np.outer(hermite_basis(x, l), hermite_basis(x, l)) for x, wq in zip(xi, w))
    # HRZ: the diagonal, scaled so that the translational entries sum to the element's mass.
    hrz = np.diag(M) * l / (M[0, 0] + M[2, 2])
    layout = build_layout([1], 1)
    pos, tan, rot = lumped_weights(layout, np.array([l]), np.array([r_w]))
    ends = layout.elements[0, :2]
    assert pos[ends] == pytest.approx(hrz[[0, 2]], rel=1e-13)
    assert tan[ends] == pytest.approx(hrz[[1, 3]], rel=1e-13)
    assert pos[layout.elements[0, 2]] == tan[layout.elements[0, 2]] == 0.0
    # Rotations: r_w²/2 per unit length (the polar radius of gyration) times the HRZ lumping
    # of the consistent mass of the quadratic Lagrange interpolation of the triads (nodes
    # end a at ξ = −1, end b at ξ = 1, middle at ξ = 0).
    lagrange = [np.array([x * (x - 1) / 2, x * (x + 1) / 2, 1 - x * x]) for x in xi]
    Mr = sum(wq * l / 2 * np.outer(n, n) for n, wq in zip(lagrange, w))
    hrz_r = np.diag(Mr) * l / np.trace(Mr)
    assert rot[layout.elements[0]] == pytest.approx(r_w**2 / 2 * hrz_r, rel=1e-13)


def test_lumped_mass_of_a_wire_sums_to_its_length():
    layout = build_layout([5, 3], 1)
    l_e = np.linspace(0.1, 0.8, 8)
    pos, _, rot = lumped_weights(layout, l_e, np.array([0.02, 0.03]))
    for w, (radius, length) in enumerate([(0.02, l_e[:5].sum()), (0.03, l_e[5:].sum())]):
        nodes = np.arange(layout.node_offset[w], layout.node_offset[w + 1])
        assert pos[nodes].sum() == pytest.approx(length, rel=1e-13)
        assert rot[nodes].sum() == pytest.approx(radius**2 / 2 * length, rel=1e-13)


def stabilized_cantilever(out, damping, relaxation_steps=None, relax=None,
                          relaxation_tolerance=None):
    scene = cantilever(16, load=5.0, steps=4, out=out)
    stab = {"damping": damping}
    if relaxation_steps is not None:
        stab["relaxation_steps"] = relaxation_steps
    if relax is not None:
        stab["relax"] = relax
    if relaxation_tolerance is not None:
        stab["relaxation_tolerance"] = relaxation_tolerance
    scene["solver"]["stabilization"] = stab
    return scene


def test_relaxation_recovers_the_static_cantilever(tmp_path):
    """c = 1 N/mm² drags the tip back by 0.24 % of its deflection (c M ΔU against the 5 N
    tip load). Relaxation steps remove the drag down to the convergence test: after every
    step (the default), every state is the unstabilized run's; with ``relax: final`` only
    the last one is."""
    ref = cantilever_tip_load(5.0)
    for d in ("plain", "held", "final", "every"):
        (tmp_path / d).mkdir()
    plain, _ = tip_after_run(tmp_path / "plain", cantilever(16, load=5.0, steps=4))
    held, held_run = tip_after_run(tmp_path / "held", stabilized_cantilever("out", 1.0, 0))
    final, final_run = tip_after_run(tmp_path / "final",
                                     stabilized_cantilever("out", 1.0, relax="final"))
    every, every_run = tip_after_run(tmp_path / "every", stabilized_cantilever("out", 1.0))
    held_error = abs(-held[-1]["tip.y"] - ref.deflection) / ref.deflection
    assert held_error > 2e-3  # the stabilization changed the unrelaxed state measurably
    assert held_run["stabilization"]["relaxation_steps"] == 0
    assert held_run["stabilization"]["last_force"] > 1e-3
    lam = [r["load_factor"] for r in plain]
    for rows, run in ((final, final_run), (every, every_run)):
        assert [r["load_factor"] for r in rows] == lam
        assert abs(-rows[-1]["tip.y"] - ref.deflection) / ref.deflection < 1e-3
        # Both runs pass the same convergence test, |R| ≤ rtol × force scale: 1e-6 apart.
        assert rows[-1]["tip.y"] == pytest.approx(plain[-1]["tip.y"], rel=1e-6)
        # The last stabilization force passes the convergence test: rtol × (|reaction| + |load|).
        assert run["stabilization"]["last_force"] <= 1e-8 * 2 * 5.0
        assert rows[-1]["root.y"] == pytest.approx(5.0, rel=1e-8)  # equilibrium
        assert run["terms"] == ["beam elasticity", "nodal loads"]  # no Term of the physics
    # relax: final leaves the intermediate states dragged; every_step relaxes each one.
    assert abs(final[1]["tip.y"] - plain[1]["tip.y"]) > 1e-3 * abs(plain[1]["tip.y"])
    for r, p in zip(every, plain):
        assert r["tip.y"] == pytest.approx(p["tip.y"], rel=1e-6)
    assert 1 <= final_run["stabilization"]["relaxation_steps"] <= 8
    assert every_run["stabilization"]["relaxation_steps"] >= 4  # at least one per step


def test_relaxation_tolerance_keeps_some_drag_before_the_last_step(tmp_path):
    """``relaxation_tolerance: 0.01``: before λ = 1 a state may keep a stabilization force of
    1 % of the force scale (|reaction| + |load| = 2 × 5 λ N), so fewer repeats; the intermediate
    tips lie between the unrelaxed and the relaxed ones, and λ = 1 is relaxed to the
    convergence test: the plain run's tip."""
    for d in ("plain", "every", "loose", "held"):
        (tmp_path / d).mkdir()
    plain, _ = tip_after_run(tmp_path / "plain", cantilever(16, load=5.0, steps=4))
    every, every_run = tip_after_run(tmp_path / "every", stabilized_cantilever("out", 1.0))
    held, _ = tip_after_run(tmp_path / "held", stabilized_cantilever("out", 1.0, 0))
    loose, loose_run = tip_after_run(
        tmp_path / "loose", stabilized_cantilever("out", 1.0, relaxation_tolerance=0.01))
    assert loose_run["stabilization"]["relaxation_steps"] < every_run["stabilization"]["relaxation_steps"]
    assert [r["load_factor"] for r in loose] == [r["load_factor"] for r in plain]
    for k in range(1, len(plain) - 1):  # 0 < λ < 1
        # The drag left: at most 1 % of the force scale; more than the relaxed run's.
        off = abs(loose[k]["tip.y"] - plain[k]["tip.y"])
        assert abs(every[k]["tip.y"] - plain[k]["tip.y"]) < off < abs(held[k]["tip.y"] - plain[k]["tip.y"])
    assert loose[-1]["tip.y"] == pytest.approx(plain[-1]["tip.y"], rel=1e-6)
    assert loose_run["stabilization"]["last_force"] <= 1e-8 * 2 * 5.0


def test_relaxation_of_a_step_before_the_last_ends_after_two_failed_repeats(tmp_path, monkeypatch,
                                                                           capsys):
    """Every relaxation repeat is made to fail: before λ = 1 a step's relaxation ends after
    two in a row (keeping the step's drag, with a warning); at λ = 1 all relaxation_steps are
    tried."""
    from petsc4py import PETSc

    from fdpetsc import solver

    (tmp_path / "failing").mkdir()
    repeats = []
    original = solver.LoadStepper._solve_step

    def solve_step(self, U, U_n, target, step):
        if self.problem.stabilization.scale < 1.0:  # a relaxation repeat
            repeats.append(target)
            return solver.Attempt(PETSc.SNES.ConvergedReason.DIVERGED_MAX_IT, 0, [1.0])
        return original(self, U, U_n, target, step)

    monkeypatch.setattr(solver.LoadStepper, "_solve_step", solve_step)
    rows, run = tip_after_run(tmp_path / "failing", stabilized_cantilever("out", 1.0))
    log = capsys.readouterr().out
    lams = [r["load_factor"] for r in rows[1:]]
    assert lams == [0.25, 0.5, 0.75, 1.0]
    assert [repeats.count(lam) for lam in lams] == [2, 2, 2, 8]
    assert log.count("after 2 repeats in a row did not converge") == 3
    assert log.count("after 8 repeats in a row did not converge") == 1  # λ = 1
    assert run["stabilization"]["relaxation_steps"] == 0


def pendulum(out, stabilization=None):
    """A bar hinged about z at its root (positions and the x, y rotations held), a dead tip
    force −F e_y: a mechanism in its straight reference, where nothing resists the swing."""
    solver = {"steps": 10, "max_cuts": 4}
    if stabilization is not None:
        solver["stabilization"] = stabilization
    return {
        "beams": [{"name": "bar", "curve": {"type": "line", "start": [0, 0, 0], "end": [L, 0, 0]},
                   "elements": 8, "section": {"radius": R}, "material": {"E": E, "nu": 0.0}}],
        "node_sets": {"root": {"beam": "bar", "at": "start"}, "tip": {"beam": "bar", "at": "end"}},
        "boundary": [{"set": "root", "fix": ["x", "y", "z", "rx", "ry"]}],
        "loads": [{"set": "tip", "force": [0.0, -1.0, 0.0]}],
        "solver": solver,
        "output": {"dir": out, "vtu": False,
                   "monitors": [{"name": "tip", "set": "tip", "quantity": "position"}]},
    }


def test_hinged_pendulum_swings_down_only_with_stabilization(tmp_path):
    """Hanging straight down is the only equilibrium: the tip at (0, −L (1 + F/EA)) (Γ₁ = F/EA
    of a bar in tension). Without stabilization the first tangent is singular in the swing and
    the run stops cleanly; with it the bar swings down over the load steps and relaxes there."""
    free = write_scene(tmp_path, pendulum("free"), "free.yaml")
    assert run_inprocess("run", free) == 1
    assert read_run(tmp_path / "free")["status"] == "failed"
    path = write_scene(tmp_path, pendulum("stab", {"damping": 0.1}), "stab.yaml")
    assert run_inprocess("run", path) == 0
    tip = read_monitors(tmp_path / "stab")[-1]
    EA = E * math.pi * R**2
    assert tip["tip.x"] == pytest.approx(0.0, abs=1e-7)
    assert tip["tip.y"] == pytest.approx(-L * (1 + 1.0 / EA), rel=1e-9)
    run = read_run(tmp_path / "stab")
    # Every step was relaxed to the convergence test's level (rtol × |F| plus round-off).
    assert run["stabilization"]["relaxation_steps"] >= 1
    assert run["stabilization"]["largest_force"] < 1e-7


def test_adaptive_damping_raises_c_where_a_small_one_fails_and_lowers_it_after(tmp_path):
    """c = 1e-5 is too small to hold the pendulum's swing: the run stops after its cuts (as
    1e-4 does; 1e-3 swings). With ``max_damping`` c is raised tenfold from the second failed
    attempt of the increment on, until the swing converges, and lowered again after four
    easy steps in a row, back to the scene's c; the bar ends hanging at (0, −L(1 + F/EA))."""
    import h5py

    small = {"damping": 1e-5}
    path = write_scene(tmp_path, pendulum("small", small), "small.yaml")
    assert run_inprocess("run", path) == 1
    adaptive = {**small, "max_damping": 0.1, "damping_factor": 10}
    path = write_scene(tmp_path, pendulum("adaptive", adaptive), "adaptive.yaml")
    assert run_inprocess("run", path) == 0
    tip = read_monitors(tmp_path / "adaptive")[-1]
    assert tip["tip.x"] == pytest.approx(0.0, abs=1e-7)
    assert tip["tip.y"] == pytest.approx(-L * (1 + 1.0 / (E * math.pi * R**2)), rel=1e-9)
    with h5py.File(tmp_path / "adaptive" / "results.h5", "r") as h5:
        steps = h5["steps"]
        c = [steps[k].attrs["stabilization_damping"] for k in sorted(steps)[1:]]
    # Raised twice before the first step converged (in more than easy_iterations), then ten
    # times lower after steps 2–5 and 6–9, the predictor-solved (easy) steps that follow.
    assert c == pytest.approx([1e-3] * 5 + [1e-4] * 4 + [1e-5] * 2)
    stab = read_run(tmp_path / "adaptive")["stabilization"]
    assert stab["damping"] == 1e-5 and stab["current_damping"] == pytest.approx(1e-5)
    assert stab["largest_damping"] == pytest.approx(1e-3)


def lagged_tip(tmp_path, name, steps, damping, pseudo_time, momentum=0.0):
    """The tip deflection's lag behind the elastica at λ = 1 of the 5 N cantilever, ``steps``
    equal steps, the drag kept (no relaxation); every step easy (≤ 10 iterations)."""
    (tmp_path / name).mkdir()
    scene = stabilized_cantilever("out", damping, 0)
    scene["solver"].update(steps=steps, max_step=1.0 / steps, easy_iterations=10)
    scene["solver"]["stabilization"].update(pseudo_time=pseudo_time, momentum=momentum)
    rows, run = tip_after_run(tmp_path / name, scene)
    assert run["steps"] == steps
    ref = cantilever_tip_load(5.0).deflection
    return (ref + rows[-1]["tip.y"]) / ref


def test_damping_per_unit_load_factor_drags_by_the_load_rate_not_the_step_count(tmp_path):
    """``pseudo_time: load_factor`` is r_S = (c/Δλ) M (U − U_n): with four steps and c = 0.25
    it is the step form with c = 1, to the last digit. Halving Δλ halves the lag of the step
    form (r_S ∝ ΔU), while the load-factor form converges to a lag of its own, the backward
    Euler limit of the gradient flow c M dU/dλ = −R (for a linear R = K U − λ f the lag
    c K⁻¹ M K⁻¹ f of the ramp is even exact at any Δλ once the start has decayed)."""
    step = [lagged_tip(tmp_path, f"step{n}", n, 1.0, "step") for n in (4, 8, 16)]
    rate = [lagged_tip(tmp_path, f"rate{n}", n, 0.25, "load_factor") for n in (4, 8, 16)]
    assert rate[0] == pytest.approx(step[0], rel=1e-10)
    assert 2e-3 < step[0] < 3e-3  # the drag of the held run above
    assert step[1] / step[0] == pytest.approx(0.5, abs=0.07)
    assert step[2] / step[1] == pytest.approx(0.5, abs=0.07)
    # First order: each halving removes about half of the remaining difference.
    assert 0.85 < rate[1] / rate[0] < 0.95 and 0.9 < rate[2] / rate[1] < 0.98
    assert (rate[1] - rate[2]) / (rate[0] - rate[1]) == pytest.approx(0.5, abs=0.15)


def test_momentum_removes_its_share_of_the_drag_of_a_steady_motion(tmp_path):
    """``momentum: β`` shifts the reference by β × the last step's motion: for a linear ramp
    the lag becomes (1 − β) × the lag without it, at any Δλ. The cantilever is not linear (its
    rate dU/dλ falls as it stiffens, and the shift of a step is the motion of the one before),
    so the ratio approaches 1 − β as Δλ is halved, to first order."""
    ratios = {}
    for beta in (0.5, 0.9):
        for n in (16, 32, 64):
            plain = lagged_tip(tmp_path, f"plain{n}{beta}", n, 0.25, "load_factor")
            lag = lagged_tip(tmp_path, f"beta{n}{beta}", n, 0.25, "load_factor", beta)
            ratios[beta, n] = lag / plain
    for beta in (0.5, 0.9):
        errors = [abs(ratios[beta, n] - (1 - beta)) for n in (16, 32, 64)]
        assert errors[0] < 0.1 and errors[2] < 0.025
        assert errors[2] / errors[1] == pytest.approx(0.5, abs=0.15)
        assert errors[1] / errors[0] == pytest.approx(0.5, abs=0.15)


def test_momentum_records_the_steps_rotation_before_the_triads_are_rebased(tmp_path,
                                                                           monkeypatch):
    """The shift of the next step is the motion of this one, rotations included: in the
    plane cantilever every triad turns about z, so the step's rotation increment ψ at the
    tip is the change of its total rotation log(Λ Λ_0ᵀ) over the step (results.h5); after
    the re-base ψ = 0 in U, which a record taken then would hold instead."""
    import h5py

    from fdpetsc.stabilization import ViscousStabilization

    recorded = []
    after_step = ViscousStabilization.after_step

    layout = build_layout([16], 1)
    tip = layout.rotation_dofs(layout.elements[-1:, 1])[0]

    def spy(self, easy):
        if self.last_step is not None:
            row = np.nonzero((self.dofs == tip).all(axis=1))[0][0]
            recorded.append(self.last_step[0][row].copy())
        return after_step(self, easy)

    monkeypatch.setattr(ViscousStabilization, "after_step", spy)
    scene = stabilized_cantilever("out", 0.25, 0)
    scene["solver"].update(steps=8, max_step=0.125, easy_iterations=10)
    scene["solver"]["stabilization"].update(pseudo_time="load_factor", momentum=0.5)
    path = write_scene(tmp_path, scene)
    assert run_inprocess("run", path) == 0
    with h5py.File(tmp_path / "out" / "results.h5", "r") as h5:
        steps = h5["steps"]
        theta = np.array([steps[k]["rotation_vector"][-1] for k in sorted(steps)])
    psi = np.diff(theta, axis=0)
    assert len(recorded) == len(psi) >= 8  # every accepted step (one of them after a cut)
    assert np.abs(psi[:, 2]).min() > 1e-2 and np.abs(psi[:, :2]).max() < 1e-12
    assert np.array(recorded) == pytest.approx(psi, abs=1e-9)


def test_a_hard_step_passes_no_momentum_on(tmp_path, monkeypatch):
    """Only an easy step's motion is the path's: after a hard one the next step starts from
    U_n itself."""
    from fdpetsc.driver import _prepare_or_report

    path = write_scene(tmp_path, pendulum("out", {"damping": 0.1, "momentum": 0.5}))
    stab = _prepare_or_report(path, None)[2].stabilization
    n = stab.dofs.shape
    stab.last_step = (np.ones(n), 0.1)
    stab.after_step(True)
    assert stab.last_step is not None
    stab.after_step(False)
    assert stab.last_step is None


def test_momentum_with_relaxation_ends_at_the_static_solution(tmp_path):
    """The pendulum with momentum, every step relaxed: it swings down in its first step
    (after cuts) and every state after is the hanging one, to the relaxation's tolerance."""
    path = write_scene(tmp_path, pendulum("out", {"damping": 0.1, "momentum": 0.9}))
    assert run_inprocess("run", path) == 0
    tip = read_monitors(tmp_path / "out")
    for row in tip[1:]:
        assert row["tip.x"] == pytest.approx(0.0, abs=1e-6)
    assert tip[-1]["tip.y"] == pytest.approx(-L * (1 + 1.0 / (E * math.pi * R**2)), rel=1e-9)


def test_damping_per_unit_load_factor_stiffens_a_cut_step(tmp_path):
    """The pendulum that c = 1e-5 per step cannot swing (the adaptive test above): per unit
    of λ the first cut doubles c/Δλ, and the bar swings down and hangs at (0, −L(1 + F/EA))."""
    path = write_scene(tmp_path, pendulum("out", {"damping": 1e-5, "pseudo_time": "load_factor"}))
    assert run_inprocess("run", path) == 0
    run = read_run(tmp_path / "out")
    assert run["cut_steps"] == 1
    tip = read_monitors(tmp_path / "out")[-1]
    assert tip["tip.x"] == pytest.approx(0.0, abs=1e-7)
    assert tip["tip.y"] == pytest.approx(-L * (1 + 1.0 / (E * math.pi * R**2)), rel=1e-9)


def test_a_restart_continues_the_adaptive_damping_within_the_scenes_bounds(tmp_path):
    from fdpetsc.driver import _prepare_or_report

    path = write_scene(tmp_path, pendulum("out", {"damping": 0.01, "max_damping": 0.1}))
    stab = _prepare_or_report(path, None)[2].stabilization
    assert stab.damping == 0.01 and stab.damping_factor == 3.0  # the default factor
    saved = {"largest_force": 0.0, "last_force": 0.0, "relaxation_steps": 0,
             "current_damping": 0.05, "largest_damping": 0.05, "easy_steps": 2}
    stab.restore(saved)
    assert stab.damping == 0.05 and stab.easy_steps == 2
    assert stab.checkpoint()["current_damping"] == 0.05
    stab.restore({**saved, "current_damping": 0.5, "largest_damping": 0.5})  # above max_damping
    assert stab.damping == 0.1 and stab.largest_damping == 0.5
    assert stab.after_failure(2) is None  # at max_damping
    assert [stab.after_step(True) for _ in range(4)][-1] == (0.1, pytest.approx(0.1 / 3))


def test_nodes_with_dirichlet_conditions_are_not_damped(tmp_path):
    """A damped support would add c M ΔŪ to its reaction (the tensile force)."""
    from fdpetsc.driver import _prepare_or_report

    path = write_scene(tmp_path, pendulum("out", {"damping": 0.1}))
    _, model, problem, _, _ = _prepare_or_report(path, None)
    stab = problem.stabilization
    lay = model.layout
    root = model.node_sets["root"]
    assert not np.isin(stab.dofs, problem.dirichlet.dofs).any()
    assert not np.isin(stab.dofs, lay.position_dofs(root[lay.is_end[root]])).any()
    # The triples without a constrained DOF stay: positions of the 8 other end nodes, all 9
    # tangents (the root's is free), rotations of the 8 other end and the 8 middle nodes.
    assert stab.dofs.shape == (8 + 9 + 16, 3)


def test_a_restart_may_switch_the_stabilization_on(tmp_path):
    """The stabilization is no Term of the checkpoint: the pendulum that stopped without it
    continues from its last converged step (λ = 0) with it (``--set``, the scene file
    unchanged), and ends hanging."""
    free = write_scene(tmp_path, pendulum("out"), "pendulum.yaml")
    assert run_inprocess("run", free) == 1
    from fdpetsc.cli import main

    assert main(["run", free, "--restart", "--set", "solver.stabilization={damping: 0.1}"]) == 0
    run = read_run(tmp_path / "out")
    assert run["status"] == "converged" and run["terms"] == ["beam elasticity", "nodal loads"]
    assert run["overrides"] == {"solver.stabilization": {"damping": 0.1}}
    tip = read_monitors(tmp_path / "out")[-1]
    assert tip["tip.y"] == pytest.approx(-L * (1 + 1.0 / (E * math.pi * R**2)), rel=1e-9)


def test_a_relaxation_repeat_that_fails_is_undone_and_retried_gentler(tmp_path, monkeypatch):
    """The first relaxation repeat of the run is made to fail (as the PED's did): the state
    goes back to the last converged one, the next repeat uses √0.1 of the damping, the
    repeats after it keep √0.1, and the run still ends at the plain run's tip."""
    from petsc4py import PETSc

    from fdpetsc import solver

    (tmp_path / "plain").mkdir()
    (tmp_path / "failing").mkdir()
    plain, _ = tip_after_run(tmp_path / "plain", cantilever(16, load=5.0, steps=4))
    scales = []
    original = solver.LoadStepper._solve_step

    def solve_step(self, U, U_n, target, step):
        stab = self.problem.stabilization
        if stab.scale < 1.0:  # a relaxation repeat
            scales.append(stab.scale)
            if len(scales) == 1:
                return solver.Attempt(PETSc.SNES.ConvergedReason.DIVERGED_MAX_IT, 0, [1.0])
        return original(self, U, U_n, target, step)

    monkeypatch.setattr(solver.LoadStepper, "_solve_step", solve_step)
    rows, run = tip_after_run(tmp_path / "failing", stabilized_cantilever("out", 1.0))
    # scales: 0.1 (failed), then √0.1, then √0.1 × √0.1 (the gentler factor kept), …
    assert scales[0] == pytest.approx(0.1) and scales[1] == pytest.approx(math.sqrt(0.1))
    assert scales[2] == pytest.approx(0.1)
    assert run["stabilization"]["relaxation_steps"] == len(scales) - 1  # the failed one undone
    assert rows[-1]["tip.y"] == pytest.approx(plain[-1]["tip.y"], rel=1e-6)


def repeats_at_full_reduction_fail(monkeypatch, tried):
    """Make every relaxation repeat whose factor (damping against that of the last converged
    solve of its step) is 0.1 fail; record (step, factor) of every repeat in ``tried``."""
    from petsc4py import PETSc

    from fdpetsc import solver

    original = solver.LoadStepper._solve_step
    base = {}

    def solve_step(self, U, U_n, target, step):
        scale = self.problem.stabilization.scale
        if scale == 1.0:  # the step's own solve
            base["scale"] = 1.0
            return original(self, U, U_n, target, step)
        factor = scale / base["scale"]
        tried.append((step, factor))
        if factor == pytest.approx(0.1):
            return solver.Attempt(PETSc.SNES.ConvergedReason.DIVERGED_MAX_IT, 0, [1.0])
        attempt = original(self, U, U_n, target, step)
        if attempt.accepted:
            base["scale"] = scale
        return attempt

    monkeypatch.setattr(solver.LoadStepper, "_solve_step", solve_step)


def first_factors(tried):
    """Per step, the factors of its repeats up to the first that converged (0.1 fails)."""
    per_step = {}
    for step, factor in tried:
        per_step.setdefault(step, []).append(factor)
    return [f[:2] if f[0] == pytest.approx(0.1) else f[:1] for _, f in sorted(per_step.items())]


def eight_step_cantilever(tmp_path):
    """The stabilized cantilever in 8 load steps; its monitor rows."""
    scene = stabilized_cantilever("out", 1.0)
    scene["solver"]["steps"] = 8
    (tmp_path / "failing").mkdir()
    rows, _ = tip_after_run(tmp_path / "failing", scene)
    return rows


def test_the_gentler_relaxation_factor_stays_until_four_relaxations_pass(tmp_path, monkeypatch):
    """Repeats that reduce the damping by the full factor 0.1 are made to fail. The first one
    does, √0.1 converges and stays for the next steps; after four relaxations without a
    failed repeat (steps 2–5) the factor is squared back to 0.1, fails again in step 6, and
    √0.1 stays for steps 7 and 8."""
    tried = []
    repeats_at_full_reduction_fail(monkeypatch, tried)
    rows = eight_step_cantilever(tmp_path)
    assert len(rows) == 9 and rows[-1]["load_factor"] == 1.0
    g = math.sqrt(0.1)
    assert first_factors(tried) == [pytest.approx(x) for x in
                                    ([0.1, g], [g], [g], [g], [g], [0.1, g], [g], [g])]
    assert all(f == pytest.approx(g) for _, f in tried if f != pytest.approx(0.1))


def test_steps_that_need_no_relaxation_repeat_do_not_restore_the_full_reduction(tmp_path,
                                                                             monkeypatch):
    """As above, but steps 2–5 keep their drag (a tolerance they always pass): they repeat
    nothing, so they say nothing of the factor, and step 6 starts with √0.1 again."""
    from fdpetsc import solver

    tried = []
    repeats_at_full_reduction_fail(monkeypatch, tried)
    original = solver.LoadStepper._drag_tolerance

    def drag_tolerance(self, target):
        return math.inf if 0.2 < target < 0.7 else original(self, target)

    monkeypatch.setattr(solver.LoadStepper, "_drag_tolerance", drag_tolerance)
    rows = eight_step_cantilever(tmp_path)
    assert rows[-1]["load_factor"] == 1.0
    g = math.sqrt(0.1)
    assert sorted({step for step, _ in tried}) == [0, 5, 6, 7]
    assert first_factors(tried) == [pytest.approx(x) for x in ([0.1, g], [g], [g], [g])]
