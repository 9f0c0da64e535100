"""Line contact inside the solver: wires lying along each other, 1 vs 2 ranks."""
import numpy as np
import pytest

from tests.conftest import assert_same_monitors, read_run, run_cli, run_inprocess, write_scene
from tests.contact.test_contact_term import (EPS, R, crossing_beams, evaluate_all, run,
                                             term_at_start)

LINE = {"shift_angles": [10, 20], "gauss_points": 6}


def touching_at(angle_deg):
    """Wires crossing at angle_deg 2 µm closer than touching, with line contact."""
    scene = crossing_beams(2 * R - 0.002, n_a=6, n_b=6, angle_deg=angle_deg)
    scene["contact"]["beam_to_beam"]["line_contact"] = dict(LINE)
    return scene


@pytest.mark.parametrize("n_b", [5, 4])  # 4: b's nodes between a's, points change elements
@pytest.mark.parametrize("factor", [1.0, 0.5])
def test_parallel_overlap_gives_the_line_load(tmp_path, n_b, factor):
    """Parallel wires of length 2 held with a uniform overlap δ: point contact has no
    closest point; the line load c ε_p δ / l_a along a (5 elements, l_a = 0.4) sums to
    5 c ε_p δ on each wire, pushing them apart."""
    delta = 0.01
    scene = crossing_beams(2 * R - delta, n_a=5, n_b=n_b, angle_deg=0.0)
    scene["contact"]["beam_to_beam"]["line_contact"] = dict(LINE, penalty_factor=factor)
    rows, info = run(tmp_path, scene)
    total = 5 * factor * EPS * delta
    assert rows[-1]["fa.z"] == pytest.approx(-total, rel=1e-9)
    assert rows[-1]["fb.z"] == pytest.approx(total, rel=1e-9)
    assert abs(rows[-1]["fa.x"]) + abs(rows[-1]["fa.y"]) < 1e-9
    c = info["contact"]
    assert c["active_pairs"] == 0 and c["line_active_points"] == 5 * LINE["gauss_points"]
    assert c["min_gap"] == pytest.approx(-delta, rel=1e-9)


def alongside(drop, out="out"):
    """Wires crossing at 5° (between the shift angles' 10° and point contact's min_angle)
    0.01 mm apart, b's ends pressed down by ``drop`` (tests/hard/test_near_parallel.py)."""
    s = crossing_beams(2 * R + 0.01, n_a=6, n_b=6, hold="ends", displace_b=-drop, eps=1000.0,
                       angle_deg=5.0, steps=2, out=out)
    s["contact"]["beam_to_beam"]["line_contact"] = dict(LINE)
    s["solver"]["min_step"] = 1e-3
    return s


def test_alongside_one_vs_two_ranks(tmp_path):
    path = write_scene(tmp_path, alongside(0.5 * R, out=str(tmp_path / "o1")))
    assert run_inprocess("run", path) == 0
    r2 = run_cli(["run", path, "--out", str(tmp_path / "o2")], ranks=2)
    assert r2.returncode == 0, r2.stderr
    assert_same_monitors(tmp_path / "o1", tmp_path / "o2")
    one, two = read_run(tmp_path / "o1"), read_run(tmp_path / "o2")
    assert one["contact"]["line_active_points"] > 0
    assert two["contact"]["line_active_points"] == one["contact"]["line_active_points"]
    assert two["contact"]["min_gap"] == pytest.approx(one["contact"]["min_gap"], rel=1e-8)


def test_a_crossed_point_contact_takes_the_side_of_its_line_contact(tmp_path):
    """At 15° (between the shift angles 10° and 20°) a touching crossing has both a point
    contact and weighted Gauss points. A point history normal turned over (the stale normal
    of a closest point that slid along near-parallel wires) makes the point contact crossed,
    ḡ = −d − R1 − R2, while the Gauss points, judged against their own histories, are not:
    the converged state's point history takes the wires' side again. Turned over with the
    Gauss points' histories too (the wires did pass through each other), it stays. A restart
    turns such a point at its restored state."""
    from fdpetsc.contact.pairs import STATUS_ACTIVE

    problem, term, view = term_at_start(tmp_path, touching_at(15.0))
    U = problem.assembler.U

    def evaluate():
        pairs, out, line = evaluate_all(term, view)
        return pairs, out.result, line

    pairs, res, line = evaluate()
    rows = (res.status == STATUS_ACTIVE) & line.weighted.any(axis=1)
    assert rows.any() and (res.sign[rows] > 0).all()
    keys = term._key(pairs[rows])

    def turn_point_history():
        _, h = term.history.lookup(keys)
        term.history.store(keys, n=-h["n"], xi=h["xi"])

    def point_history_side():
        _, h = term.history.lookup(keys)
        return np.einsum("ij,ij->i", h["n"], evaluate()[1].normal[rows])

    turn_point_history()
    pairs, res, line = evaluate()
    assert (res.sign[rows] < 0).all()
    assert (res.gap[rows] < -2 * R).all()
    term.accept_step(view)
    assert (point_history_side() > 0).all()

    turn_point_history()
    _, lh = term.line_history.lookup(keys)
    term.line_history.store(keys, n=-lh["n"], has=lh["has"], eta=lh["eta"])
    evaluate()
    term.accept_step(view)
    assert (point_history_side() < 0).all()

    # A checkpoint written with a point turned over (line histories on the wires' side
    # again): the restarted run turns it back before its first step.
    term.line_history.store(keys, n=lh["n"], has=lh["has"], eta=lh["eta"])
    term.restore(term.checkpoint())
    problem.begin_step(U, 1.0)
    assert (point_history_side() > 0).all()


def test_a_gauss_point_is_judged_crossed_only_where_the_wires_touch(tmp_path):
    """At 15° the Gauss points of a touching crossing lie at d = √(h² + (u sin α)²) from
    b, u their distance from the crossing along a. A crossing sliding past one within a
    step turns its normal over with the wires on their sides; only Gauss points within
    d ≤ 2R (where wires can pass through each other) keep a history and are judged by it:
    with every weighted point's history turned over, those are crossed (ḡ = −d − 2R) and
    the others keep ḡ = d − 2R."""
    _, term, view = term_at_start(tmp_path, touching_at(15.0))

    pairs, _, line = evaluate_all(term, view)
    d = line.gap + 2 * R  # uncrossed: ḡ = d − 2R
    touching = line.weighted & (d <= 2 * R)
    far = line.weighted & (d > 2 * R)
    assert touching.sum() >= 2 and far.sum() >= 2
    term.accept_step(view)
    keys = term._key(pairs)
    _, hist = term.line_history.lookup(keys)
    assert (hist["has"] == (line.held & (d <= 2 * R))).all()

    term.line_history.store(keys, n=-line.normal_next, has=line.held, eta=line.eta)
    turned = evaluate_all(term, view)[2]
    assert turned.gap[touching] == pytest.approx(-d[touching] - 2 * R, rel=1e-9)
    assert turned.gap[far] == pytest.approx(d[far] - 2 * R, rel=1e-9)


def test_a_degenerate_pair_is_crossed_only_if_its_gauss_points_are(tmp_path):
    """At 1° (below min_angle) the point contact of overlapping wires is degenerate and the
    line contact carries them. Its point history normal turned over (the normal of near-
    parallel wires turns with every slide) makes it crossed against its history, but the
    Gauss points, judged by their own, are not: the state stands. Turned over with the
    Gauss points' histories too, the wires did pass through each other, and the state is
    rejected."""
    from fdpetsc.contact.pairs import STATUS_DEGENERATE

    _, term, view = term_at_start(tmp_path, touching_at(1.0))
    pairs, out, line = evaluate_all(term, view)
    term.accept_step(view)
    res = out.result
    rows = ((res.status == STATUS_DEGENERATE) & np.any(res.normal != 0.0, axis=1)
            & line.weighted.any(axis=1))
    assert rows.sum() >= 2
    keys = term._key(pairs[rows])
    _, h = term.history.lookup(keys)
    term.history.store(keys, n=-h["n"], xi=h["xi"])
    evaluate_all(term, view)
    assert term.inadmissible() == ""

    _, lh = term.line_history.lookup(keys)
    assert lh["has"].any()
    term.line_history.store(keys, n=-lh["n"], has=lh["has"], eta=lh["eta"])
    evaluate_all(term, view)
    assert term.inadmissible().startswith(f"{rows.sum()} degenerate contact pairs crossed")


def test_a_degenerate_pair_apart_is_not_crossed(tmp_path):
    """At 1°, 0.01 mm apart: the degenerate pairs' wires do not touch, so their Gauss
    points keep no history. With the point history normals turned over (as a slide along
    near-parallel wires turns them), the pairs are not crossed either: a crossing is judged
    only where the wires touch, for point and Gauss points alike."""
    from fdpetsc.contact.pairs import STATUS_DEGENERATE

    scene = crossing_beams(2 * R + 0.01, n_a=6, n_b=6, angle_deg=1.0)
    scene["contact"]["beam_to_beam"]["line_contact"] = dict(LINE)
    _, term, view = term_at_start(tmp_path, scene)
    pairs, out, _ = evaluate_all(term, view)
    term.accept_step(view)
    res = out.result
    rows = (res.status == STATUS_DEGENERATE) & np.any(res.normal != 0.0, axis=1)
    assert rows.sum() >= 2
    assert (res.gap[rows] > 0.0).all()
    keys = term._key(pairs[rows])
    assert not term.line_history.lookup(keys)[1]["has"].any()
    has, h = term.history.lookup(keys)
    assert has.all()
    term.history.store(keys, n=-h["n"], xi=h["xi"])
    turned = evaluate_all(term, view)[1].result
    assert (turned.gap[rows] < -2 * R).all()  # ḡ = −d − 2R against the turned normals
    assert term.inadmissible() == ""
    term.accept_step(view)
    assert term.stats["degenerate_penetrating"] == 0
