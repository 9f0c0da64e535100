"""The contact Jacobian pattern restricted to pairs near contact: the distance bound it is
built from, a pair that comes into contact outside it, and restricted vs full-pattern runs."""
import h5py
import numpy as np
import pytest
from scipy.optimize import minimize

from fdpetsc.beam._hermite import evaluate
from fdpetsc.contact.search import _segment_distance, centerline_distance_bounds
from tests.conftest import write_scene


def true_distance(xt1, l1, xt2, l2):
    """min over [−1, 1]² of |r1(ξ) − r2(η)| by SciPy from a grid of starts (independent of
    the chord bound)."""
    f = lambda p: float(np.sum((evaluate(xt1, l1, p[0])[0] - evaluate(xt2, l2, p[1])[0]) ** 2))
    g = np.linspace(-1, 1, 9)
    starts = sorted(((f((a, b)), (a, b)) for a in g for b in g))[:4]
    best = min(minimize(f, s, bounds=[(-1, 1), (-1, 1)], method="L-BFGS-B",
                        options={"ftol": 1e-15, "gtol": 1e-12}).fun for _, s in starts)
    return np.sqrt(best)


def random_elements(rng, m):
    """m curved Hermite elements (length ~1, tangents of varying length and direction)."""
    xa = rng.uniform(-0.6, 0.6, (m, 3))
    xb = xa + rng.normal(size=(m, 3))
    ta = rng.normal(size=(m, 3)) * 0.5 + (xb - xa)
    tb = rng.normal(size=(m, 3)) * 0.5 + (xb - xa)
    l_e = np.linalg.norm(xb - xa, axis=1)
    ta /= l_e[:, None]
    tb /= l_e[:, None]
    return np.concatenate([xa, ta, xb, tb], axis=1), l_e


def test_segment_distance_matches_scipy():
    rng = np.random.default_rng(3)
    for k in range(200):
        E = rng.normal(size=(2, 2, 3))
        if k % 4 == 1:  # parallel segments
            E[1, 1] = E[1, 0] + 0.7 * (E[0, 1] - E[0, 0])
        if k % 4 == 2:  # a segment shrunk to a point
            E[1, 1] = E[1, 0]
        f = lambda p: np.sum((E[0, 0] + p[0] * (E[0, 1] - E[0, 0])
                              - E[1, 0] - p[1] * (E[1, 1] - E[1, 0])) ** 2)
        ref = min(minimize(f, s, bounds=[(0, 1), (0, 1)], method="L-BFGS-B",
                           options={"ftol": 1e-16, "gtol": 1e-14}).fun
                  for s in ((0, 0), (1, 1), (0.5, 0.5), (0, 1), (1, 0)))
        assert _segment_distance(E, 0, 0, 1, 0) == pytest.approx(np.sqrt(ref), abs=1e-7)


def test_distance_bound_is_below_and_converges_to_the_distance():
    rng = np.random.default_rng(5)
    xt, l_e = random_elements(rng, 40)
    pairs = np.array([(i, i + 20) for i in range(20)])
    d = np.array([true_distance(xt[a], l_e[a], xt[b], l_e[b]) for a, b in pairs])
    lb4 = centerline_distance_bounds(xt, l_e, pairs, pieces=4)
    lb16 = centerline_distance_bounds(xt, l_e, pairs, pieces=16)
    assert np.all(lb4 <= d + 1e-9) and np.all(lb16 <= d + 1e-9)
    # The chord deviation falls with the square of the piece length: 4× the pieces, about
    # 16× closer (where the bound is not clipped at 0); linear convergence would give 4×.
    err4, err16 = d - lb4, d - lb16
    open_ = lb4 > 0
    assert open_.sum() >= 10
    ratio = err4[open_] / err16[open_]
    assert ratio.min() > 5 and np.median(ratio) > 12
    assert err16.max() < 2e-2 * l_e.mean()


def slanted_crossing(out, h=0.3, slope=1.0, drop=0.2, reach=None):
    """Beam a along x; beam b above it in the y–z plane, descending with ``slope``, crossing
    a at height h (centerline distance h / √(1 + slope²)). b's ends are driven down by
    ``drop`` in one step. The slant makes b's boxes reach down to a although the beams are
    apart: a candidate pair outside the pattern."""
    R = 0.05
    beam = lambda name, start, end: {"name": name, "curve": {"type": "line", "start": start,
                                                             "end": end},
                                     "elements": 5, "section": {"radius": R},
                                     "material": {"E": 1.0e4, "nu": 0.3}}
    return {"beams": [beam("a", [-1, 0, 0], [1, 0, 0]),
                      beam("b", [0, -1, h + slope], [0, 1, h - slope])],
            "node_sets": {n: {"beam": n[0], "at": "start" if n[1] == "0" else "end"}
                          for n in ("a0", "a1", "b0", "b1")} | {
                "a_all": {"beam": "a", "at": "all"}},
            "boundary": [{"set": n, "fix": ["x", "y", "z", "rx", "ry", "rz"]} for n in ("a0", "a1")]
            + [{"set": n, "fix": ["rx", "ry", "rz"], "displace": [0, 0, -drop]}
               for n in ("b0", "b1")],
            "contact": {"beam_to_beam": {"penalty": 100.0}},
            "solver": {"steps": 1, "max_step": 1.0, "rtol": 1e-12, "atol": 1e-13},
            "output": {"dir": str(out), "vtu": False, "monitors": [
                {"name": "fa", "set": "a_all", "quantity": "contact_force"}]}}


def solve(path, reach=None):
    """Solve with the contact Term's pattern_reach replaced (None: the default); returns
    (solution, residual histories, contact stats, mallocs)."""
    from fdpetsc.driver import prepare
    from fdpetsc.solver import LoadStepper

    sc, model, problem, _, _ = prepare(path)
    term = problem.terms[-1]
    if reach is not None:
        term.pattern_reach = reach
    records = []
    LoadStepper(problem, sc.solver, on_step=records.append, log=lambda *a: None).run()
    U = problem.assembler.U.getArray().copy()
    return U, [r.residual_history for r in records], dict(term.stats), problem.assembler.mallocs()


def assert_same_run(a, b):
    """Same Newton iterates up to the round-off of differently structured factorizations."""
    (Ua, Ha, _, _), (Ub, Hb, _, _) = a, b
    assert [len(h) for h in Ha] == [len(h) for h in Hb]
    for ha, hb in zip(Ha, Hb):
        np.testing.assert_allclose(ha, hb, rtol=1e-6, atol=1e-9 * ha[0])
    np.testing.assert_allclose(Ua, Ub, rtol=0, atol=1e-10 * np.abs(Ua).max())


def test_pair_coming_into_contact_outside_the_pattern(tmp_path):
    path = write_scene(tmp_path, slanted_crossing(tmp_path / "out"))
    from fdpetsc.driver import prepare

    _, _, problem, _, _ = prepare(path)
    term = problem.terms[-1]
    view = problem.assembler.view(problem.assembler.U)
    term.begin_step(view, 1.0)
    # Candidates, but their gap bound exceeds the reach 2 m: none is in the pattern.
    assert term.pairs.shape[0] >= 1 and term.pattern_pairs.shape[0] == 0
    restricted = solve(path)
    full = solve(path, reach=np.inf)
    U, _, stats, mallocs = restricted
    assert stats["pattern_growths"] >= 1 and full[2]["pattern_growths"] == 0
    assert stats["active_pairs"] == 1 and stats["re_solves"] == 0
    assert mallocs == 0 and full[3] == 0
    assert_same_run(restricted, full)
    # Driven down by 0.2: the beams really are in contact at the end.
    assert stats["min_gap"] < 0


def small_braid(out):
    """2 × 4 wires stretched by 0.05 mm: two dozen crossings pressed together."""
    return {"braid": {"wires_per_family": 4, "radius": 2.0, "length": 6.0, "pitch_angle": 60.0,
                      "wire_radius": 0.1, "interweave": {"amplitude": 0.15, "every": 1},
                      "elements_per_wire": 16, "material": {"E": 206000, "G": 81500}},
            "node_sets": {"front": {"braid": "ends_start"}, "back": {"braid": "ends_end"}},
            "boundary": [{"set": "front", "fix": "all"},
                         {"set": "back", "displace": [None, None, 0.05]}],
            "contact": {"beam_to_beam": {"penalty": 500, "candidates": "opposite_families",
                                         "law": "linear_quadratic", "regularization": 0.02}},
            "solver": {"steps": 2, "max_step": 0.5, "max_increment": 0.05, "rtol": 1e-10},
            "output": {"dir": str(out), "vtu": False}}


def test_restricted_pattern_run_equals_full_pattern_run(tmp_path):
    path = write_scene(tmp_path, small_braid(tmp_path / "out"))
    restricted = solve(path)
    full = solve(path, reach=np.inf)
    stats = restricted[2]
    assert stats["active_pairs"] > 0
    assert stats["pattern_pairs"] < full[2]["pattern_pairs"] == stats["candidate_pairs"]
    assert restricted[3] == 0 and full[3] == 0
    assert_same_run(restricted, full)


def test_pattern_growth_on_two_ranks(tmp_path):
    """Each beam on its own rank: the pair's rows and ghosts cross ranks, and the in-step
    re-preallocation is collective."""
    from tests.conftest import read_monitors, read_run, run_cli, run_inprocess

    path = write_scene(tmp_path, slanted_crossing(tmp_path / "o1"))
    assert run_inprocess("run", path) == 0
    r2 = run_cli(["run", path, "--out", str(tmp_path / "o2")], ranks=2)
    assert r2.returncode == 0, r2.stderr
    info = read_run(tmp_path / "o2")
    with h5py.File(tmp_path / "o2" / "results.h5") as h5:
        assert list(h5["reference"]["wire_rank"][()]) == [0, 1]
    assert info["ranks"] == 2 and info["mallocs"] == 0
    assert info["contact"]["pattern_growths"] >= 1 and info["contact"]["active_pairs"] == 1
    a, b = read_monitors(tmp_path / "o1")[-1], read_monitors(tmp_path / "o2")[-1]
    assert a["newton_iterations"] == b["newton_iterations"]
    assert a["fa.z"] < 0  # a is pushed down
    for k in ("fa.x", "fa.y", "fa.z"):
        assert b[k] == pytest.approx(a[k], rel=1e-8, abs=1e-12)


def test_iterates_skip_only_candidates_out_of_force_range(tmp_path):
    """A Newton iterate evaluates the candidates whose elements moved since the search by more
    than their slack (gap bound − g_act): at random states of
    the small braid, from unmoved to moved far beyond the margin, the active pairs and their
    residuals and tangents are exactly those of evaluating every candidate, also where a pair
    outside the pattern is active and other candidates are skipped (to round-off)."""
    from fdpetsc.driver import prepare

    _, model, problem, _, _ = prepare(write_scene(tmp_path, small_braid(tmp_path / "out")))
    asm, term = problem.assembler, problem.terms[-1]
    term.begin_step(asm.view(asm.U), 1.0)
    pattern = term.pattern_pairs.copy()
    n_all, n_pattern = term.pairs.shape[0], pattern.shape[0]
    assert 0 < n_pattern < n_all
    kin, lay = model.kinematics, model.layout
    wire0 = lay.position_dofs(kin.end_nodes[lay.node_wire[kin.end_nodes] == 0]).ravel()
    counts, outside = [], []
    # Every position DOF moved at random, and (last) those of wire 0 alone: far enough to
    # bring a pair outside the pattern into contact while other far pairs stay skipped.
    for seed, amplitude, pos in [(0, 0.0, kin.pos_dofs.ravel()), (1, 0.01, kin.pos_dofs.ravel()),
                                 (2, 0.03, kin.pos_dofs.ravel()), (3, 0.05, kin.pos_dofs.ravel()),
                                 (4, 0.3, kin.pos_dofs.ravel()), (0, 0.3, wire0)]:
        arr = np.zeros(asm.U.getLocalSize())
        arr[pos] = amplitude * np.random.default_rng(seed).standard_normal(pos.size)
        U = asm.U.duplicate()
        U.setArray(arr)
        view = asm.view(U)
        within = term.evaluate(view, 1.0, True)[0]
        counts.append(term._evaluated.shape[0])
        every = term.evaluate(view, 1.0, True, every_candidate=True)[0]
        active = term.pairs[term._last.active]
        outside.append(int((~np.isin(active[:, 0] * term.n_el + active[:, 1],
                                     pattern[:, 0] * term.n_el + pattern[:, 1])).sum()))
        assert np.array_equal(within.dofs, every.dofs) and within.dofs.shape[0] > 0
        # the same points; the projections started from different points (each evaluation
        # starts from the last one's), so equal to the round-off of the projection (1.3e-12
        # of the largest entry on one machine, 1e-12 on another)
        np.testing.assert_allclose(within.r, every.r, rtol=0, atol=1e-11 * np.abs(every.r).max())
        np.testing.assert_allclose(within.K, every.K, rtol=0, atol=1e-11 * np.abs(every.K).max())
        term.pattern_pairs = pattern  # undo the pattern's growth
    # Unmoved: the candidates whose gap bound is already in the force range (slack ≤ 0),
    # fewer than the pattern's; then more the further the wires moved.
    assert counts[0] == int((term._slack <= 0).sum()) < n_pattern
    assert counts[0] < counts[1] < counts[2] < counts[3] < n_all == counts[4]
    assert counts[5] < n_all and outside[5] >= 1


def test_projections_start_from_the_last_evaluation_of_the_step(tmp_path):
    """Within a step each pair's projection starts from its own point of the last
    evaluation; a step (and its retry) starts from the history, the last converged step's
    points, so rejected iterates leave nothing behind."""
    from fdpetsc.driver import prepare

    _, model, problem, _, _ = prepare(write_scene(tmp_path, small_braid(tmp_path / "out")))
    asm, term = problem.assembler, problem.terms[-1]
    view = asm.view(asm.U)
    term.begin_step(view, 1.0)
    term.init_history(view)
    history = term._history(term.pairs)[2]  # NaN: no converged point yet (chord start)
    assert np.isfinite(history).any()
    np.testing.assert_array_equal(term._start[np.isfinite(history)],
                                  history[np.isfinite(history)])
    arr = np.zeros(asm.U.getLocalSize())
    pos = model.kinematics.pos_dofs.ravel()
    arr[pos] = 0.02 * np.random.default_rng(5).standard_normal(pos.size)
    U = asm.U.duplicate()
    U.setArray(arr)
    term.evaluate(asm.view(U), 1.0, False, every_candidate=True)
    moved = term._start.copy()
    assert not np.allclose(moved, history, equal_nan=True)
    term.evaluate(asm.view(U), 1.0, False, every_candidate=True)
    np.testing.assert_allclose(term._start, moved, atol=1e-9)  # started there, stayed there
    term.begin_step(view, 1.0)
    np.testing.assert_array_equal(term._start, history)  # NaN where NaN
