"""solver.max_gap_change: the linearized change of the contact gaps an increment brings into
or moves within the force range, against finite differences of the gaps, and the limit in a
run (same solution, scaled iterations)."""
import numpy as np
import pytest

from tests.conftest import end_treatment_scene, read_monitors, read_run, run_inprocess, write_scene

BRAID = {"wires_per_family": 4, "radius": 2.0, "length": 6.0, "pitch_angle": 60,
         "wire_radius": 0.05, "interweave": {"amplitude": 0.08, "every": 1},
         "elements_per_wire": 12, "material": {"E": 206000, "G": 81500}}


def scene(out, **solver):
    s = end_treatment_scene(BRAID, 8.0, 2.2, {"type": "uniform", "final_inner_radius": 1.9},
                            solver={"steps": 4, **solver},
                            output={"dir": str(out), "vtu": False,
                                    "monitors": [{"name": "back", "set": "back",
                                                  "quantity": "position"}]})
    s["boundary"] = [{"set": "front", "fix": ["x", "z", "rx", "ry", "rz", "tx", "ty", "tz"],
                      "frame": "local"},
                     {"set": "back", "fix": ["x"], "frame": "local"}]
    for c in ("beam_to_beam", "beam_to_surface"):
        s["contact"][c].update(law="linear_quadratic", regularization=0.01)
    return s


def gaps(problem):
    """Gaps of the converged wire pairs and of the tube's Gauss points at the last evaluation."""
    b2b, tube = problem.terms[1], problem.terms[2]
    ok = np.isin(b2b._last.status, (0, 1))
    return b2b._last.gap[ok], tube._info["gap"].ravel()


def test_linearized_gap_change_matches_finite_differences(tmp_path):
    from fdpetsc.driver import prepare

    _, _, problem, _, _ = prepare(write_scene(tmp_path, scene(tmp_path / "out")))
    assert [t.name for t in problem.terms][1:3] == ["beam-to-beam contact", "beam-to-surface contact"]
    asm = problem.assembler
    lam = 1.0  # the tube at 1.9 presses every wire in: Gauss points within force range
    U = asm.U.duplicate()
    problem.begin_step(U, lam)
    dX = U.duplicate()
    # Increments of 0.1 µm: only points within the limit of the force range count.
    dX.setArray(1e-4 * np.random.default_rng(3).standard_normal(dX.getLocalSize()))
    asm.evaluate(U, lam)
    g0_pairs, g0_tube = gaps(problem)
    assert g0_pairs.size > 10 and np.isfinite(g0_tube).sum() > 100
    counted = []
    for limit in (1.0, 1e-3):
        h = 1e-3
        U_h = U.copy()
        U_h.axpy(h, dX)
        asm.evaluate(U_h, lam)
        g1_pairs, g1_tube = gaps(problem)
        fd = np.concatenate([(g1_pairs - g0_pairs) / h, (g1_tube - g0_tube) / h])
        g0 = np.concatenate([g0_pairs, g0_tube])
        near = np.minimum(g0, g0 + fd) <= 0.01 + limit
        expected = np.nanmax(np.abs(fd[near]))
        assert problem.largest_gap_change(U, dX, lam, limit) == pytest.approx(expected, rel=1e-5)
        counted.append(near.sum())
    assert counted[1] < counted[0]  # the tube's Gauss points far from it are left out


def test_gap_limit_scales_iterations_without_changing_the_solution(tmp_path):
    free = tmp_path / "free"
    limited = tmp_path / "limited"
    assert run_inprocess("run", write_scene(tmp_path, scene(free), "free.yaml")) == 0
    assert run_inprocess("run", write_scene(tmp_path, scene(limited, max_gap_change=0.002,
                                                           max_iterations=60),
                                            "limited.yaml")) == 0
    a, b = read_run(free), read_run(limited)
    assert a["limited_iterations"] == 0 < b["limited_iterations"]
    assert b["newton_iterations"] > a["newton_iterations"]
    last_a, last_b = read_monitors(free)[-1], read_monitors(limited)[-1]
    for k in ("back.x", "back.y", "back.z"):
        assert last_b[k] == pytest.approx(last_a[k], rel=1e-7, abs=1e-9)


def test_limit_counts_the_candidates_an_iterate_skipped(tmp_path):
    """A Newton iterate evaluates only the contact pairs within reach of the force range
    (docs/contact.md); the limit must also see the skipped ones its increment brings near.
    The slanted crossing of tests/contact/test_pattern.py: at the search state its one
    candidate pair is outside the pattern and not evaluated; moving beam b down by 0.3 brings
    it into contact, and the gap changes by n · Δr = 0.3/√2 (n = (0, 1, 1)/√2, normal to a
    along x and b along (0, 1, −1)/√2)."""
    from fdpetsc.driver import prepare
    from tests.contact.test_pattern import slanted_crossing

    _, model, problem, _, _ = prepare(write_scene(tmp_path, slanted_crossing(tmp_path / "out")))
    asm, b2b = problem.assembler, problem.terms[-1]
    problem.begin_step(asm.U, 1.0)
    asm.evaluate(asm.U, 1.0)
    assert b2b.pairs.shape[0] == 1 and b2b._evaluated.shape[0] == 0
    dX = asm.U.duplicate()
    arr = np.zeros(dX.getLocalSize())
    lay = model.layout
    b_ends = model.kinematics.end_nodes[lay.node_wire[model.kinematics.end_nodes] == 1]
    arr[lay.position_dofs(b_ends)[:, 2]] = -0.3
    dX.setArray(arr)
    change = problem.largest_gap_change(asm.U, dX, 1.0, 0.01)
    assert change == pytest.approx(0.3 / np.sqrt(2.0), rel=1e-12)
