"""Near-parallel wires in contact.

Two 6-element beams cross at 1° (below the default ``min_angle`` = 2°) or 5° (above), b 0.01 mm
above contact, b's ends pressed down (tests/contact/test_contact_term.py). Below ``min_angle``
the pairs are skipped and counted as degenerate (docs/contact.md); above it they are point
contacts whose closest point is badly conditioned (the distance along both wires is nearly
constant). Every run must stay finite and keep b above a at the crossing node.
"""
import math

import numpy as np
import pytest

from tests.conftest import read_run, run_cli, run_inprocess, write_scene
from tests.contact.test_contact_term import R, crossing_beams
from tests.contact.test_line_term import alongside
from tests.hard._outcome import assert_converged_or_clean_stop, read_steps
from tests.hard.test_huge_increment_crossing import crossing_separation


def scene(angle_deg, drop):
    s = crossing_beams(2 * R + 0.01, n_a=6, n_b=6, hold="ends", displace_b=-drop, eps=1000.0,
                       angle_deg=angle_deg, steps=2)
    s["solver"]["min_step"] = 1e-3  # a stall stops after a few cuts, not after 20
    return s


def run(tmp_path, angle_deg, drop):
    code = run_inprocess("run", write_scene(tmp_path, scene(angle_deg, drop)))
    info = assert_converged_or_clean_stop(code, tmp_path / "out")
    dz, dist, gaps = crossing_separation(tmp_path / "out")
    return code, info, dz, dist, gaps


def test_below_min_angle_pairs_are_skipped_and_counted(tmp_path, capsys):
    """1°, pressed by 0.5 R: a 0.3 R overlap without any contact force, but no crossing; every
    step whose crossing nodes are closer than 2R reports its penetrating degenerate pair, in
    results.h5, run.json and a warning on the log."""
    code, info, dz, dist, _ = run(tmp_path, 1.0, 0.5 * R)
    assert code == 0
    assert info["contact"]["degenerate_pairs"] > 0 and info["contact"]["active_pairs"] == 0
    assert dist[-1] - 2 * R == pytest.approx(-0.3 * R, rel=1e-6)  # ends moved rigidly: no force
    assert (dz > 0).all()
    steps = read_steps(tmp_path / "out")[1:]
    overlapping = dist[1:] < 2 * R
    assert overlapping.all()
    assert [s["attrs"]["contact_degenerate_penetrating"] > 0 for s in steps] == list(overlapping)
    assert info["contact"]["degenerate_penetrating"] > 0
    assert info["contact"]["degenerate_penetrating_steps"] == len(steps)
    warnings = [line for line in capsys.readouterr().out.splitlines() if "warning" in line]
    assert len(warnings) == len(steps) and "degenerate contact pairs penetrate" in warnings[-1]


def test_below_min_angle_pressed_through(tmp_path):
    """1°, pressed by 4 R: b would pass through a at λ = 0.55 (nothing stops it). A state with
    crossed degenerate pairs is rejected like an unconverged one, so the run stops cleanly
    at the crossing with every converged step uncrossed."""
    code, info, dz, _, _ = run(tmp_path, 1.0, 4 * R)
    assert (dz > 0).all(), dz / R
    assert code == 1 and "degenerate contact pairs crossed" in info["message"]
    assert 0.5 < info["load_factor"] < 0.55  # centerlines cross at (2R + 0.01)/(4R) = 0.55
    assert info["contact"]["degenerate_penetrating"] > 0  # overlapping before the crossing


def test_above_min_angle_light_press_converges(tmp_path):
    code, info, dz, dist, gaps = run(tmp_path, 5.0, 0.5 * R)
    assert code == 0
    assert info["contact"]["active_pairs"] > 0 and info["contact"]["degenerate_penetrating_steps"] == 0
    assert (dz > 0).all() and (dist - 2 * R >= -0.1 * R).all()
    assert all(g >= -0.1 * R for g in gaps)


def test_above_min_angle_deep_press_converges_or_stops_cleanly(tmp_path):
    """5°, pressed by 4 R: the wires touch along most of their length, at six element pairs
    at once, whose projection Hessians are nearly singular (det H/(|r1'|²|r2'|²) down to 2e-6
    against sin²5° = 0.0076 for straight wires); the run stalls near λ ≈ 0.3. Whatever it
    reaches must be uncrossed and finite."""
    code, info, dz, dist, gaps = run(tmp_path, 5.0, 4 * R)
    assert (dz > 0).all() and (dist - 2 * R >= -0.1 * R).all()
    assert all(g is not None and math.isfinite(g) and g >= -0.1 * R for g in gaps)
    assert read_run(tmp_path / "out")["mallocs"] == 0


@pytest.mark.parametrize("angle_deg,drop", [(1.0, 4.0), (5.0, 0.5)], ids=["1deg-through", "5deg-light"])
def test_near_parallel_two_ranks(tmp_path, angle_deg, drop):
    """One wire per rank, the near-parallel pairs spanning both: the 2-rank run takes the same
    steps and stops (or converges) at the same λ as the serial one."""
    path = write_scene(tmp_path, scene(angle_deg, drop * R))
    one = run_inprocess("run", path)
    r = run_cli(["run", path, "--out", str(tmp_path / "o2")], ranks=2)
    info2 = assert_converged_or_clean_stop(r.returncode, tmp_path / "o2", r.stderr)
    info1 = read_run(tmp_path / "out")
    assert r.returncode == one and info2["ranks"] == 2
    assert info2["load_factor"] == pytest.approx(info1["load_factor"], abs=1e-12)
    assert info2["steps"] == info1["steps"]
    dz, _, _ = crossing_separation(tmp_path / "o2")
    assert (dz > 0).all()


def test_line_contact_carries_the_deep_press(tmp_path):
    """5°, pressed by 4 R, with line contact below 10°: the press that point contact cannot
    take (above) runs to λ = 1, uncrossed, the centerlines at the crossing node within 0.01 R
    of touching. Held ends impose an overlap of their own: b's end lies sin 5° beside a's
    axis, z_b = h − 4 R λ above it; no gap falls more than 0.1 R below it."""
    path = write_scene(tmp_path, alongside(4 * R))
    assert run_inprocess("run", path) == 0
    info = read_run(tmp_path / "out")
    dz, dist, gaps = crossing_separation(tmp_path / "out")
    assert info["status"] == "converged" and info["load_factor"] == 1.0
    assert info["contact"]["line_active_points"] > 10
    assert (dz > 0).all() and (dist[1:] - 2 * R > -0.01 * R).all()
    lam = np.array([s["attrs"]["load_factor"] for s in read_steps(tmp_path / "out")[1:]])
    imposed = np.hypot(math.sin(math.radians(5.0)), 2 * R + 0.01 - 4 * R * lam) - 2 * R
    assert (np.array(gaps) >= np.minimum(imposed, 0.0) - 0.1 * R).all()
    assert info["mallocs"] == 0
