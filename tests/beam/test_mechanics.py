"""Whole-solver beam mechanics against independent references (elastica, closed forms,
Bathe & Bolourchi), quadratic convergence, and the load-step controller."""
import math

import numpy as np
import pytest

from tests.conftest import read_monitors, read_run, run_inprocess, write_scene
from tests.references import bathe_bolourchi as bb
from tests.references.elastica import cantilever_end_moment, cantilever_tip_load

L = 1.0
R = 1.0e-3  # slenderness L/R = 1000: locking would show here
E = 1.0 / (math.pi * R**4 / 4.0)  # EI = 1


def cantilever(elements, load=None, moment=None, steps=5, out="out", **solver):
    loads = []
    if load is not None:
        loads.append({"set": "tip", "force": [0.0, -load, 0.0]})
    if moment is not None:
        loads.append({"set": "tip", "moment": [0.0, 0.0, moment]})
    return {
        "beams": [{"name": "bar", "curve": {"type": "line", "start": [0, 0, 0], "end": [L, 0, 0]},
                   "elements": elements, "section": {"radius": R}, "material": {"E": E, "nu": 0.0}}],
        "node_sets": {"root": {"beam": "bar", "at": "start"}, "tip": {"beam": "bar", "at": "end"}},
        "boundary": [{"set": "root", "fix": "all"}],
        "loads": loads,
        "solver": {"steps": steps, **solver},
        "output": {"dir": out, "vtu": False,
                   "monitors": [{"name": "tip", "set": "tip", "quantity": "displacement"},
                                {"name": "root", "set": "root", "quantity": "reaction_force"}]},
    }


def tip_after_run(tmp_path, scene):
    path = write_scene(tmp_path, scene)
    assert run_inprocess("run", path) == 0
    rows = read_monitors(tmp_path / "out")
    return rows, read_run(tmp_path / "out")


@pytest.mark.parametrize("k", [1.0, 5.0, 10.0])
def test_tip_loaded_cantilever_matches_elastica(tmp_path, k):
    rows, run = tip_after_run(tmp_path, cantilever(16, load=k, steps=4))
    ref = cantilever_tip_load(k)
    tip = rows[-1]
    assert rows[-1]["load_factor"] == 1.0
    assert abs(-tip["tip.y"] - ref.deflection) / ref.deflection < 1e-3
    assert abs(-tip["tip.x"] - ref.shortening) / ref.shortening < 1e-3
    # Equilibrium: the root reaction balances the tip load.
    assert tip["root.y"] == pytest.approx(k, rel=1e-8)
    assert run["mallocs"] == 0


def test_cantilever_error_decreases_with_refinement(tmp_path):
    k = 5.0
    ref = cantilever_tip_load(k).deflection
    errors = []
    for n in (2, 4, 8):
        d = tmp_path / f"n{n}"
        d.mkdir()
        rows, _ = tip_after_run(d, cantilever(n, load=k, steps=4))
        errors.append(abs(-rows[-1]["tip.y"] - ref))
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    # Hermite centerline with reduced (Lobatto) force integration: second order at least.
    assert np.all(rates > 1.8), (errors, rates)


@pytest.mark.parametrize("fraction,steps", [(1.0, 8), (0.5, 4)])
def test_roll_up_under_end_moment(tmp_path, fraction, steps):
    M = fraction * 2.0 * math.pi  # EI = L = 1
    rows, _ = tip_after_run(tmp_path, cantilever(16, moment=M, steps=steps, max_step=1.0 / steps))
    ref = cantilever_end_moment(M, L, 1.0)
    tip = np.array([L + rows[-1]["tip.x"], rows[-1]["tip.y"]])
    assert np.linalg.norm(tip - np.asarray(ref.position)[:2]) < 2e-3 * L
    if fraction == 1.0:
        assert np.linalg.norm(tip) < 2e-3  # back at the root


def test_roll_up_tip_rotation_reaches_two_pi(tmp_path):
    import h5py

    path = write_scene(tmp_path, cantilever(16, moment=2 * math.pi, steps=8, max_step=0.125))
    assert run_inprocess("run", path) == 0
    with h5py.File(tmp_path / "out" / "results.h5") as h5:
        angles = [np.arctan2(h5["steps"][s]["tangents"][-1][1], h5["steps"][s]["tangents"][-1][0])
                  for s in sorted(h5["steps"])]
    total = np.unwrap(angles)[-1]
    assert total == pytest.approx(2 * math.pi, abs=2e-3)


def bend_scene(P, elements=16, steps=6):
    return {
        "beams": [{"name": "bend", "curve": dict(bb.SCENE_CURVE), "elements": elements,
                   "section": dict(bb.CROSS_SECTION), "material": {"E": bb.E, "G": bb.G}}],
        "node_sets": {"root": {"beam": "bend", "at": "start"}, "tip": {"beam": "bend", "at": "end"}},
        "boundary": [{"set": "root", "fix": "all"}],
        "loads": [{"set": "tip", "force": [0.0, 0.0, P]}],
        "solver": {"steps": steps},
        "output": {"dir": "out", "vtu": False,
                   "monitors": [{"name": "tip", "set": "tip", "quantity": "position"}]},
    }


@pytest.mark.parametrize("P", [300.0, 450.0, 600.0])
def test_bathe_bolourchi_bend(tmp_path, P):
    rows, _ = tip_after_run(tmp_path, bend_scene(P))
    tip = np.array([rows[-1]["tip.x"], rows[-1]["tip.y"], rows[-1]["tip.z"]])
    exact = bb.reissner_tip_position(P, bb.CROSS_SECTION)
    assert np.linalg.norm(tip - exact) < 0.05  # the rod-theory solution (solve_bvp)
    published = np.array(bb.SIMO_VU_QUOC_1986[P])  # 8 elements in the paper: ~1 %
    assert np.linalg.norm(tip - published) / np.linalg.norm(published) < 0.015


def test_newton_converges_quadratically(tmp_path):
    from fdpetsc.driver import prepare
    from fdpetsc.solver import LoadStepper

    path = write_scene(tmp_path, cantilever(8, load=3.0, steps=1, rtol=1e-14, atol=1e-13))
    scene, model, problem, _, _ = prepare(path)
    records = []
    LoadStepper(problem, scene.solver, on_step=records.append, log=lambda *a: None).run()
    h = np.array(records[0].residual_history)
    h = h[h > 1e-11]  # round-off floor
    # Terminal rate: log(r_{k+1}) / log(r_k) → 2 for relative residuals.
    rel = h / h[0]
    rates = np.log(rel[2:]) / np.log(rel[1:-1])
    assert rates[-1] > 1.8, h


def test_step_cut_recovers(tmp_path):
    rows, run = tip_after_run(tmp_path, cantilever(8, load=10.0, steps=1, max_iterations=6))
    assert run["status"] == "converged"
    assert run["cut_steps"] >= 1
    assert rows[-1]["load_factor"] == 1.0
    assert -rows[-1]["tip.y"] == pytest.approx(cantilever_tip_load(10.0).deflection, rel=5e-3)


def test_hopeless_load_stops_with_status_1_and_keeps_steps(tmp_path):
    scene = cantilever(8, load=10.0, steps=4, max_iterations=3, min_step=0.05, grow_factor=1.0)
    path = write_scene(tmp_path, scene)
    assert run_inprocess("run", path) == 1
    run = read_run(tmp_path / "out")
    assert run["status"] == "failed"
    assert "did not converge" in run["message"]
    rows = read_monitors(tmp_path / "out")
    assert run["last_converged_step"] == rows[-1]["step"]
    assert 0.0 <= rows[-1]["load_factor"] < 1.0


def test_max_increment_limits_newton_steps_without_changing_the_solution(tmp_path):
    free_dir, limited_dir = tmp_path / "free", tmp_path / "limited"
    free_dir.mkdir()
    limited_dir.mkdir()
    free, free_run = tip_after_run(free_dir, cantilever(8, load=5.0, steps=2))
    limited, lim_run = tip_after_run(limited_dir, cantilever(8, load=5.0, steps=2, max_increment=0.02,
                                                             max_iterations=60))
    assert free_run["limited_iterations"] == 0
    assert lim_run["limited_iterations"] > 0  # tip moves ~0.7: many iterations were scaled
    assert lim_run["newton_iterations"] > free_run["newton_iterations"]
    assert limited[-1]["tip.y"] == pytest.approx(free[-1]["tip.y"], rel=1e-8)
    assert -limited[-1]["tip.y"] == pytest.approx(cantilever_tip_load(5.0).deflection, rel=2e-3)


@pytest.mark.parametrize("line_search", ["basic", "l2", "cp"])
def test_line_search_does_not_lengthen_a_limited_step(tmp_path, line_search):
    """A bar pulled axially has a residual linear in the increment, so l2's quadratic fit and
    cp's secant find the minimum far beyond a step shortened by max_increment (λ = 1/scale:
    1–2 iterations uncapped). Capped at λ = 1, each iteration and the predictor move the tip
    at most max_increment: reaching u_tip takes at least u_tip / max_increment of them."""
    limit = 1.0e-8
    scene = cantilever(8, steps=1, max_increment=limit, max_iterations=200,
                       line_search=line_search)
    scene["loads"] = [{"set": "tip", "force": [1.0, 0.0, 0.0]}]
    rows, run = tip_after_run(tmp_path, scene)
    u_tip = rows[-1]["tip.x"]
    assert u_tip > 10 * limit
    assert run["newton_iterations"] + run["steps"] + run["cut_steps"] >= u_tip / limit
    # 1/EA = R²/4 for this bar; the clamp also holds |t| at the root (no axial strain there),
    # which stiffens the first of the 8 elements.
    assert u_tip == pytest.approx(R**2 / 4.0, rel=0.03)
