"""Line contact inside the solver: wires lying along each other, 1 vs 2 ranks."""
import pytest

from tests.conftest import assert_same_monitors, read_run, run_cli, run_inprocess, write_scene
from tests.contact.test_contact_term import EPS, R, crossing_beams, run

LINE = {"shift_angles": [10, 20], "gauss_points": 6}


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
