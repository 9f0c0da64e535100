"""solver.max_gap_change and solver.max_range_entry: the linearized change of the contact gaps
an increment brings into or moves within the force range, against finite differences of the
gaps; the entry depth's scale against the closed form; the limits applied to the increment
Newton takes (PETSc's negative direction), and to the exact gaps of the step by halving;
both limits in a run (same solution, scaled iterations)."""
import numpy as np
import pytest

from fdpetsc.penalty_laws import entry_scale, gap_limit_margins, largest_gap_change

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


def largest_change(problem, X, dX, lam, limit):
    """max over the contact Terms of the largest linearized gap change (one rank)."""
    return max(largest_gap_change(g, dg, g_act, limit)
               for g, dg, g_act in problem.gap_increments(X, dX, lam, limit))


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
        assert largest_change(problem, U, dX, lam, limit) == pytest.approx(expected, rel=1e-5)
        counted.append(near.sum())
    assert counted[1] < counted[0]  # the tube's Gauss points far from it are left out


def test_entry_scale_closed_form():
    """g_act = 3, fraction 0.1: floor 2.7. Outside points at 5 and 3.5 µm would reach 1 and 2.5
    (scales (5 − 2.7)/4 and (3.5 − 2.7)/1); one inside the range, one stopping above the
    floor and a NaN gap (no surface) do not count."""
    g = np.array([5.0, 3.5, 2.0, 4.0, np.nan])
    dg = np.array([-4.0, -1.0, -2.0, -1.2, -5.0])
    assert entry_scale(g, dg, 3.0, 0.1) == pytest.approx(2.3 / 4.0, rel=1e-15)
    assert entry_scale(g[1:], dg[1:], 3.0, 0.1) == pytest.approx(0.8, rel=1e-15)
    assert entry_scale(g[2:], dg[2:], 3.0, 0.1) == 1.0
    assert entry_scale(g, dg, 3.0, 1.0) == 1.0  # the whole range: none would reach g = 0
    assert entry_scale(g, dg, 0.0, 0.1) == 1.0  # the linear law has no range


def test_step_scale_stops_entering_points_at_the_floor(tmp_path):
    """The problem's scale for the entry limit alone: after scaling, the deepest of the points
    that start outside the force range sits exactly at (1 − fraction) g_act (linearized),
    over both contact Terms."""
    from fdpetsc.driver import prepare

    _, _, problem, _, _ = prepare(write_scene(tmp_path, scene(tmp_path / "out")))
    asm = problem.assembler
    U = asm.U.duplicate()
    problem.begin_step(U, 1.0)
    dX = U.duplicate()
    arr = np.zeros(dX.getLocalSize())
    pos = problem.model.kinematics.pos_dofs
    arr[pos.ravel()] = 0.02 * np.random.default_rng(5).standard_normal(pos.size)
    dX.setArray(arr)
    s = problem.gap_step_scale(U, dX, 1.0, max_entry=0.1)
    assert 0.0 < s < 1.0
    lows = []
    for g, dg, g_act in problem.gap_increments(U, dX, 1.0, 0.0):
        out = g > g_act
        if out.any():
            lows.append(np.nanmin((g + s * dg)[out] - 0.9 * g_act))
    assert lows and min(lows) == pytest.approx(0.0, abs=1e-12)


def test_exact_gap_limits_closed_form():
    """g_act = 3, max_change 1, fraction 0.1: a point in range (g ≤ 3) may close by 1, one
    outside or new (+inf) may reach 2.7; the margin is the distance to that floor, +inf
    where no point is left (and for every point without limits)."""
    before = np.array([2.0, 3.0, 5.0, np.inf, 1.0])
    after = np.array([0.5, 2.5, 2.6, 2.8, np.inf])
    np.testing.assert_allclose(gap_limit_margins(before, after, 3.0, 1.0, 0.1),
                               [-0.5, 0.5, -0.1, 0.1, np.inf], rtol=0, atol=1e-14)
    # without the entry limit an outside point may close to g_act − max_change
    np.testing.assert_allclose(gap_limit_margins(before[2:4], [2.0, 1.5], 3.0, 1.0, None),
                               [0.0, -0.5], rtol=0, atol=1e-14)
    # without the change limit only entering points count
    assert np.all(gap_limit_margins(before[:2], [-5.0, -5.0], 3.0, None, 0.1) == np.inf)


def limited_stepper(tmp_path, **limits):
    """The scene with ``limits``, its Problem at λ = 1 and a LoadStepper, and an increment
    that takes many contact points into the force range."""
    from fdpetsc.driver import prepare
    from fdpetsc.solver import LoadStepper

    sc, _, problem, _, _ = prepare(write_scene(tmp_path, scene(tmp_path / "out", **limits)))
    U = problem.assembler.U.duplicate()
    problem.begin_step(U, 1.0)
    stepper = LoadStepper(problem, sc.solver, log=lambda *a, **k: None)
    stepper._lam_target = 1.0
    dX = U.duplicate()
    arr = np.zeros(dX.getLocalSize())
    pos = problem.model.kinematics.pos_dofs
    arr[pos.ravel()] = 0.02 * np.random.default_rng(5).standard_normal(pos.size)
    dX.setArray(arr)
    return problem, stepper, U, dX


def test_precheck_limits_the_increment_newton_takes(tmp_path, monkeypatch):
    """newtonls steps to X − λY: the pre-check scales Y by the entry limit's scale of −Y,
    the increment taken (which differs from the scale of Y itself)."""
    problem, stepper, U, dX = limited_stepper(tmp_path, max_range_entry=0.1)
    monkeypatch.setattr(problem, "exceeds_gap_limits", lambda *a, **k: False)
    s = problem.gap_step_scale(U, dX, 1.0, max_entry=0.1)
    reverse = -dX
    assert 0.0 < s < 1.0 and s != pytest.approx(problem.gap_step_scale(U, reverse, 1.0,
                                                                      max_entry=0.1))
    Y = reverse.copy()  # the Newton direction of the increment dX
    stepper._limit_increment(U, Y)
    np.testing.assert_allclose(Y.getArray(), -s * dX.getArray(), rtol=1e-14, atol=0.0)


def test_step_is_halved_until_its_exact_gaps_keep_the_limits(tmp_path):
    """Given the whole of a large increment, the first halving whose exact gaps keep the
    limits is returned, and twice it does not; the linearized scale of the same increment
    keeps them too. The point named as the worst of the whole step has that gap there, and
    its margin is its distance to its limit."""
    from fdpetsc.solver import EXACT_GAP_HALVINGS

    problem, stepper, U, dX = limited_stepper(tmp_path, max_gap_change=0.002,
                                              max_range_entry=0.1)

    def exceeds(scale):
        W = U.copy()
        W.axpy(scale, dX)
        return problem.exceeds_gap_limits(U, W, 1.0, 0.002, 0.1)

    s = stepper._halve_to_exact_gaps(U, dX, 1.0)
    scale, (margin, pair, before, after) = stepper.gap_violation  # of the first trial
    assert 2.0 ** -EXACT_GAP_HALVINGS < s < 1.0 and s == 2.0 ** round(np.log2(s))
    assert not exceeds(s) and exceeds(2.0 * s)
    assert not exceeds(problem.gap_step_scale(U, dX, 1.0, 0.002, 0.1))
    # the worst point of the whole step, as fdpetsc diagnose names it: its gap there
    W = U.copy()
    W.axpy(1.0, dX)
    problem.assembler.evaluate(W, 1.0)
    b2b = problem.terms[1]
    row = np.flatnonzero((b2b._evaluated == pair).all(axis=1))
    assert scale == 1.0 and margin < 0.0 and row.size == 1
    assert b2b._last.gap[row[0]] == pytest.approx(after, abs=1e-12)
    floor = before - 0.002 if before <= b2b.g_act else 0.9 * b2b.g_act
    assert margin == pytest.approx(after - floor, abs=1e-12)


def test_entry_limit_needs_a_law_with_a_force_range(tmp_path):
    from fdpetsc.scene import SceneError, load_scene

    s = scene(tmp_path / "out", max_range_entry=0.1)
    for c in ("beam_to_beam", "beam_to_surface"):
        s["contact"][c]["law"] = "linear"
        del s["contact"][c]["regularization"]
    with pytest.raises(SceneError, match=r"solver\.max_range_entry.*linear_quadratic"):
        load_scene(write_scene(tmp_path, s))


@pytest.mark.parametrize("limits", [{"max_gap_change": 0.002}, {"max_range_entry": 0.1}],
                         ids=["max_gap_change", "max_range_entry"])
def test_limits_scale_iterations_without_changing_the_solution(tmp_path, limits):
    """Limited steps take more iterations per distance, but the entry limit saves the
    iterations that points carried through the whole force range in one step cost (this
    scene: 43 instead of 128)."""
    free = tmp_path / "free"
    limited = tmp_path / "limited"
    assert run_inprocess("run", write_scene(tmp_path, scene(free), "free.yaml")) == 0
    assert run_inprocess("run", write_scene(tmp_path, scene(limited, max_iterations=60,
                                                           **limits),
                                            "limited.yaml")) == 0
    a, b = read_run(free), read_run(limited)
    assert a["limited_iterations"] == 0 < b["limited_iterations"]
    if "max_range_entry" in limits:
        assert b["newton_iterations"] < a["newton_iterations"]
    else:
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
    change = largest_change(problem, asm.U, dX, 1.0, 0.01)
    assert change == pytest.approx(0.3 / np.sqrt(2.0), rel=1e-12)


@pytest.mark.parametrize("line", [False, True], ids=["point", "line"])
def test_the_trial_state_evaluation_serves_the_next_iterate(tmp_path, monkeypatch, line):
    """With the basic line search the trial state of a Newton step's exact gap limits is the
    next iterate: beam-to-beam contact evaluates it once (``_contact_at``). The run takes
    the same iterates, bitwise, as one that evaluates it again. With line contact (at 60°
    crossings its Gauss points are not projected: no warm start, NaN) as well."""
    from fdpetsc.contact.term import BeamToBeamContact

    def run(name):
        out = tmp_path / name
        s = scene(out, max_iterations=60, max_gap_change=0.002)
        if line:
            s["contact"]["beam_to_beam"]["line_contact"] = {"shift_angles": [10, 20]}
        assert run_inprocess("run", write_scene(tmp_path, s, f"{name}.yaml")) == 0
        return read_run(out), read_monitors(out)

    kept, kept_rows = run("kept")
    contact_at = BeamToBeamContact._contact_at
    monkeypatch.setattr(BeamToBeamContact, "_contact_at",
                        lambda self, view, p, lam, keep=False: contact_at(self, view, p, lam))
    again, again_rows = run("again")
    assert again["contact"]["trial_reuses"] == 0
    assert kept["contact"]["trial_reuses"] >= kept["newton_iterations"] // 2
    assert kept["newton_iterations"] == again["newton_iterations"]
    for a, b in zip(kept_rows, again_rows):
        assert {k: v for k, v in a.items() if k != "wall_s"} == \
            {k: v for k, v in b.items() if k != "wall_s"}
