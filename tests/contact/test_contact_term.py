"""Beam-to-beam contact inside the solver: two crossing beams, crossing prevention by the
history normal, near-parallel wires, the braid's crossings, and 1 vs 2 ranks."""
import math

import h5py
import numpy as np
import pytest

from tests.conftest import assert_same_monitors, read_monitors, read_run, run_cli, run_inprocess, write_scene

R = 0.05
EPS = 100.0


def crossing_beams(h, n_a=5, n_b=5, hold="all", load=None, displace_b=None, steps=1,
                   history=True, eps=EPS, angle_deg=90.0, out="out"):
    """Beam a along x at z = 0, beam b at height h crossing it at angle_deg in the x-y plane."""
    c, s = math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))
    beam = lambda name, start, end, n: {
        "name": name, "curve": {"type": "line", "start": start, "end": end}, "elements": n,
        "section": {"radius": R}, "material": {"E": 1.0e4, "nu": 0.3}}
    scene = {
        "beams": [beam("a", [-1, 0, 0], [1, 0, 0], n_a),
                  beam("b", [-c, -s, h], [c, s, h], n_b)],
        "node_sets": {"a_all": {"beam": "a", "at": "all"}, "b_all": {"beam": "b", "at": "all"},
                      "a0": {"beam": "a", "at": "start"}, "a1": {"beam": "a", "at": "end"},
                      "b0": {"beam": "b", "at": "start"}, "b1": {"beam": "b", "at": "end"},
                      "a_mid": {"beam": "a", "at": {"near": [0, 0, 0]}},
                      "b_mid": {"beam": "b", "at": {"near": [0, 0, h]}}},
        "boundary": [],
        "loads": [],
        "contact": {"beam_to_beam": {"penalty": eps, "history_normal": history}},
        "solver": {"steps": steps, "max_step": 1.0 / steps},
        "output": {"dir": out, "vtu": False, "monitors": [
            {"name": "fa", "set": "a_all", "quantity": "contact_force"},
            {"name": "fb", "set": "b_all", "quantity": "contact_force"},
            {"name": "ra", "set": "a_all", "quantity": "reaction_force"},
            {"name": "rb", "set": "b_all", "quantity": "reaction_force"},
            {"name": "a_mid", "set": "a_mid", "quantity": "position"},
            {"name": "b_mid", "set": "b_mid", "quantity": "position"}]},
    }
    if hold == "all":
        scene["boundary"] += [{"set": "a_all", "fix": "all"}, {"set": "b_all", "fix": "all"}]
    else:
        scene["boundary"] += [{"set": n, "fix": ["x", "y", "z", "rx", "ry", "rz"]}
                              for n in ("a0", "a1", "b0", "b1") if not (displace_b and n[0] == "b")]
    if displace_b is not None:
        scene["boundary"] += [{"set": n, "fix": ["rx", "ry", "rz"], "displace": [0, 0, displace_b]}
                              for n in ("b0", "b1")]
    if load is not None:
        scene["loads"].append({"set": "b_mid", "force": [0, 0, -load]})
    return scene


def term_at_start(tmp_path, scene):
    """(problem, its beam-to-beam contact term, a view of U) at the scene's initial state,
    the first step begun."""
    from fdpetsc.driver import prepare

    _, _, problem, _, _ = prepare(write_scene(tmp_path, scene))
    U = problem.assembler.U
    problem.begin_step(U, 1.0)
    term = next(t for t in problem.terms if t.name == "beam-to-beam contact")
    return problem, term, problem.assembler.view(U)


def evaluate_all(term, view):
    """Every candidate pair of ``term`` evaluated at ``view`` (λ = 1): (pairs, their
    ``ElementPairs``, their ``LineResult``, None without line contact)."""
    term.evaluate(view, 1.0, False, every_candidate=True)
    return term._evaluated, term._evaluation, term._line


def run(tmp_path, scene, code=0):
    path = write_scene(tmp_path, scene)
    assert run_inprocess("run", path) == code
    return read_monitors(tmp_path / "out"), read_run(tmp_path / "out")


@pytest.mark.parametrize("n", [5, 4])  # 4 elements: the crossing sits exactly on a node
def test_prescribed_overlap_gives_penalty_times_penetration(tmp_path, n):
    delta = 0.01
    rows, info = run(tmp_path, crossing_beams(2 * R - delta, n_a=n, n_b=n))
    last = rows[-1]
    assert last["fa.z"] == pytest.approx(-EPS * delta, rel=1e-9)  # a is pushed down
    assert last["fb.z"] == pytest.approx(EPS * delta, rel=1e-9)
    assert abs(last["fa.x"]) + abs(last["fa.y"]) < 1e-12
    assert info["contact"]["active_pairs"] == 1  # counted once, also at a shared node
    with h5py.File(tmp_path / "out" / "results.h5") as h5:
        pairs = h5["steps"]["000001"]["contact_pairs"][()]
    active = pairs[pairs[:, 4] < 0]
    assert active[:, 4] == pytest.approx([-delta], rel=1e-9)  # gap
    assert active[:, 5] == pytest.approx([EPS * delta], rel=1e-9)  # force


def test_penalty_ramp_in_the_load_factor(tmp_path):
    delta = 0.01
    scene = crossing_beams(2 * R - delta, steps=2)
    scene["contact"]["beam_to_beam"]["penalty"] = {"start": 1.0, "end": 201.0}
    rows, info = run(tmp_path, scene)
    for row in rows[1:]:  # ε_p(λ) = 1 + 200 λ
        assert -row["fa.z"] == pytest.approx((1.0 + 200.0 * row["load_factor"]) * delta, rel=1e-9)
    assert info["contact"]["active_pairs_per_step"] == [1, 1]
    with h5py.File(tmp_path / "out" / "results.h5") as h5:
        assert h5["steps"]["000002"].attrs["contact_active_pairs"] == 1
        assert h5["steps"]["000002"].attrs["contact_min_gap"] == pytest.approx(-delta)


def pressed_scene(out="out"):
    return crossing_beams(2 * R + 0.001, n_a=5, n_b=6, hold="ends", load=0.5, steps=4, out=out)


def test_pressed_beams_equilibrium(tmp_path):
    rows, info = run(tmp_path, pressed_scene())
    last = rows[-1]
    fc = -last["fa.z"]  # contact force pushing a down
    assert fc > 0.05
    assert last["fb.z"] == pytest.approx(fc, rel=1e-9)  # action = reaction
    assert last["ra.z"] == pytest.approx(fc, rel=1e-7)  # a's supports carry the contact force
    assert last["ra.z"] + last["rb.z"] == pytest.approx(0.5, rel=1e-7)  # all supports: the load
    # Penetration from the contact points: the centerlines are 2R + g apart with g = −f/ε.
    with h5py.File(tmp_path / "out" / "results.h5") as h5:
        pairs = h5["steps"][sorted(h5["steps"])[-1]]["contact_pairs"][()]
    act = pairs[pairs[:, 5] > 0]
    assert len(act) == 1
    d = np.linalg.norm(act[0, 6:9] - act[0, 9:12])
    assert d - 2 * R == pytest.approx(-fc / EPS, rel=1e-9)
    assert info["mallocs"] == 0 and info["status"] == "converged"


def test_pressed_beams_one_vs_two_ranks(tmp_path):
    path = write_scene(tmp_path, pressed_scene(out=str(tmp_path / "o1")))
    assert run_inprocess("run", path) == 0
    r2 = run_cli(["run", path, "--out", str(tmp_path / "o2")], ranks=2)
    assert r2.returncode == 0, r2.stderr
    assert_same_monitors(tmp_path / "o1", tmp_path / "o2")
    assert read_run(tmp_path / "o2")["ranks"] == 2


def test_newton_quadratic_with_contact(tmp_path):
    from fdpetsc.driver import prepare
    from fdpetsc.solver import LoadStepper

    scene = pressed_scene()
    scene["solver"].update(steps=1, max_step=1.0, rtol=1e-13, atol=1e-14)
    path = write_scene(tmp_path, scene)
    sc, model, problem, _, _ = prepare(path)
    records = []
    LoadStepper(problem, sc.solver, on_step=records.append, log=lambda *a: None).run()
    h = np.array(records[-1].residual_history)
    h = h[h > 1e-12]
    rel = h / h[0]
    rates = np.log(rel[2:]) / np.log(rel[1:-1])
    assert rates[-1] > 1.7, h


@pytest.mark.parametrize("history", [True, False])
def test_history_normal_prevents_crossing(tmp_path, history):
    """Beam b is driven down through a by 6R in one step."""
    scene = crossing_beams(2 * R + 0.01, hold="ends", displace_b=-6 * R, history=history,
                           eps=1000.0)
    rows, info = run(tmp_path, scene)
    last = rows[-1]
    above = last["b_mid.z"] > last["a_mid.z"]
    assert above == history
    if history:  # resting on a: the centerlines' signed distance stays positive
        with h5py.File(tmp_path / "out" / "results.h5") as h5:
            pairs = h5["steps"][sorted(h5["steps"])[-1]]["contact_pairs"][()]
        act = pairs[pairs[:, 5] > 0]
        assert len(act) == 1 and -2 * R < act[0, 4] < 0
        assert act[0, 11] > act[0, 8]  # beam 1 is a (lower element ids): b stays above
    else:
        assert -last["fa.z"] == 0.0  # passed through: no contact force at all


def test_a_point_across_a_node_takes_its_holders_history(tmp_path):
    """b's node 2 µm past the crossing (b: 4 elements): pair (a, b1) holds the point at
    η = 0.992, pair (a, b2) finds it just outside, at η = −1.008. Given a stale history
    normal turned over, (a, b2) would see the wires crossed (ḡ = −d − 2R) as soon as the
    point moved across the node; at the converged state it takes (a, b1)'s normal, and the
    point moved 4 µm into b2 has the wires' gap h − 2R there."""
    from fdpetsc.contact.pairs import STATUS_ACTIVE, STATUS_OUTSIDE, outside_holders

    h = 2 * R - 0.002
    scene = crossing_beams(h, n_a=5, n_b=4)
    scene["beams"][1]["curve"].update(start=[0, -0.998, h], end=[0, 1.002, h])
    problem, term, view = term_at_start(tmp_path, scene)

    pairs, out, _ = evaluate_all(term, view)
    rows, holders = outside_holders(out, term.l_e, term.radius, term.wire)
    assert rows.size == 1 and holders.size == 1
    o, held = rows[0], holders[0]
    res = out.result
    assert res.status[o] == STATUS_OUTSIDE and res.status[held] == STATUS_ACTIVE
    assert pairs[o, 1] == pairs[held, 1] + 1 and pairs[o, 0] == pairs[held, 0]
    assert out.own[o, 1] == pytest.approx(-1.008, abs=1e-9)
    key = term._key(pairs[[o]])
    n_held = res.normal[held]

    def turn_stale():
        term.history.store(key, n=-res.normal[[o]], xi=out.own[[o]])

    moved = problem.assembler.view(problem.assembler.U)
    b_y = np.unique(term.cl_dofs[term.wire == 1][:, [1, 7]])
    moved.owned[b_y] -= 0.004  # the crossing 2 µm into b2: η = −0.992

    turn_stale()
    assert evaluate_all(term, moved)[1].result.gap[o] == pytest.approx(-h - 2 * R, rel=1e-9)
    turn_stale()
    evaluate_all(term, view)
    term.accept_step(view)
    _, hist = term.history.lookup(key)
    assert hist["n"][0] == pytest.approx(n_held, abs=1e-12)
    after = evaluate_all(term, moved)[1].result
    assert after.status[o] == STATUS_ACTIVE
    assert after.gap[o] == pytest.approx(h - 2 * R, rel=1e-9)


def test_a_pair_back_among_the_candidates_starts_from_its_present_normal(tmp_path):
    """b (at h above a) is moved away beyond the search margin, one step begun there, and
    brought back below a (at −h): the wires went around each other while apart, which the
    history normal of their crossing, kept from the start, would judge crossed
    (ḡ = −h − 2R); the pair left the candidates, so its history went with it and the
    pair comes back with ḡ = h − 2R."""
    h = 2 * R + 0.01
    problem, term, view = term_at_start(tmp_path, crossing_beams(h))
    pairs, out, _ = evaluate_all(term, view)
    crossing = int(np.argmin(out.result.gap))
    key = term._key(pairs[[crossing]])
    assert term.history.lookup(key)[0][0]

    b_z = np.unique(term.cl_dofs[term.wire == 1][:, [2, 8]])

    def b_at(dz):
        moved = problem.assembler.view(problem.assembler.U)
        moved.owned[b_z] += dz
        return moved

    below = b_at(-2 * h)
    term.begin_step(below, 1.0)  # still a candidate: its history stays and judges
    assert evaluate_all(term, below)[1].result.gap[crossing] == pytest.approx(-h - 2 * R)

    term.begin_step(b_at(1.0), 1.0)
    assert not np.isin(key, term._key(term.pairs)).any()
    assert not term.history.lookup(key)[0][0]
    term.begin_step(below, 1.0)
    term.init_history(below)
    pairs, out, _ = evaluate_all(term, below)
    back = term._rows(pairs[[crossing]])[0]
    assert out.result.gap[back] == pytest.approx(h - 2 * R)


def test_near_parallel_approach_stays_finite(tmp_path):
    scene = crossing_beams(2 * R + 0.02, hold="ends", displace_b=-0.03, angle_deg=0.05, steps=3)
    rows, info = run(tmp_path, scene)
    assert rows[-1]["load_factor"] == 1.0
    assert all(math.isfinite(v) for r in rows for v in r.values())
    assert info["contact"]["candidate_pairs"] > 0
    assert info["contact"]["degenerate_pairs"] > 0  # 0.05° < min_angle: skipped, not NaN


def test_braid_search_finds_every_crossing(tmp_path):
    from fdpetsc.contact.pairs import STATUS_ACTIVE, STATUS_INACTIVE
    from fdpetsc.driver import prepare

    n_w, r, l, beta = 12, 8.355, 87.5, math.radians(61.73)
    scene = {"braid": {"wires_per_family": n_w, "radius": r, "length": l, "pitch_angle": 61.73,
                       "wire_radius": 0.11, "interweave": {"amplitude": 0.2, "every": 1},
                       "elements_per_wire": 80, "material": {"E": 206000, "G": 81500}},
             "contact": {"beam_to_beam": {"penalty": 500, "candidates": "opposite_families"}},
             "output": {"dir": "out"}}
    _, _, problem, _, _ = prepare(write_scene(tmp_path, scene))
    term = problem.terms[-1]
    view = problem.assembler.view(problem.assembler.U)
    term.begin_step(view, 0.0)
    problem.assembler.rebuild_pattern()
    term.evaluate(problem.assembler.view(problem.assembler.U), 0.0, False, every_candidate=True)
    found = np.isin(term._last.status, (STATUS_ACTIVE, STATUS_INACTIVE)).sum()
    # Opposite-family wires cross where t l_h sin β / r_fd = jπ/n_w; j = 0 is the wire start.
    per_wire = math.floor(l * math.tan(beta) * n_w / (math.pi * r))
    assert found == n_w * per_wire == 888
    assert np.all(term._last.gap[np.isin(term._last.status, (STATUS_ACTIVE, STATUS_INACTIVE))] > 0)


@pytest.mark.parametrize("touching", [False, True], ids=["apart", "touching"])
def test_a_crossing_judged_with_the_wires_apart_takes_the_present_normal(tmp_path, touching):
    """The crossing's history normal turned over by hand: the pair is judged crossed,
    ḡ = −h − 2R. At the converged state, with the wires apart (h = 2R + 0.01) they cannot
    have passed through each other, and the pair takes its present normal (a warning says
    so): ḡ = h − 2R again. Touching (h = 2R − 0.002), the turned normal stays: those
    wires may have crossed."""
    h = 2 * R - 0.002 if touching else 2 * R + 0.01
    _, term, view = term_at_start(tmp_path, crossing_beams(h))
    pairs, out, _ = evaluate_all(term, view)
    crossing = int(np.argmin(out.result.gap))
    key = term._key(pairs[[crossing]])
    _, hist = term.history.lookup(key)
    term.history.store(key, n=-hist["n"], xi=hist["xi"])
    assert evaluate_all(term, view)[1].result.gap[crossing] == pytest.approx(-h - 2 * R)
    term.accept_step(view)
    after = evaluate_all(term, view)[1].result.gap[crossing]
    warnings = term.step_warnings()
    if touching:
        assert after == pytest.approx(-h - 2 * R) and not warnings
    else:
        assert after == pytest.approx(h - 2 * R)
        assert term.stats["crossed_apart"] == 1
        assert warnings and warnings[0].startswith("1 point contacts judged crossed")


def test_a_pair_that_holds_no_point_loses_its_history(tmp_path, monkeypatch):
    """With a search margin that makes (a0, b) a candidate, its projection lies outside a0
    (on a's line, at the crossing, 4 parameter units past its end). Were that point not the
    one its neighbour holds (on curved wires the two differ), nothing would keep its
    history up to date: at the converged state it loses it, the holder keeps its own."""
    from fdpetsc.contact import pairs as contact_pairs
    from fdpetsc.contact.pairs import STATUS_ACTIVE, STATUS_OUTSIDE

    scene = crossing_beams(2 * R - 0.002)
    scene["contact"]["beam_to_beam"]["search_margin"] = 1.0
    _, term, view = term_at_start(tmp_path, scene)
    pairs, out, _ = evaluate_all(term, view)
    res = out.result
    far = np.flatnonzero((res.status == STATUS_OUTSIDE) & (pairs[:, 0] == 0))
    held = np.flatnonzero(res.status == STATUS_ACTIVE)
    assert far.size >= 1 and held.size == 1
    keys = term._key(pairs[far])
    term.history.store(keys, n=res.normal[far], xi=out.own[far])  # kept from an earlier visit
    monkeypatch.setattr(contact_pairs, "outside_holders",
                        lambda *a: (np.zeros(0, np.int64), np.zeros(0, np.int64)))
    term.accept_step(view)
    assert not term.history.lookup(keys)[0].any()
    assert term.history.lookup(term._key(pairs[held]))[0].all()
