"""Wires driven through each other by one huge increment.

Beam b crosses beam a at 90°, 0.01 mm above contact (tests/contact/test_contact_term.py,
r_w = R = 0.05 mm, 6 elements each so both cross at an end node: x = 0 on a, y = 0 on b).
a's ends are held, b's ends are moved down by 20–40 R in a single load step. Without the
history normal the wires end up on the wrong side of each other; with it (docs/contact.md) b
must stay on a at every step: the centerlines' distance at the crossing node ≥ 2R − 0.1 R,
b above a, and results.h5 ``contact_min_gap`` ≥ −0.1 R.
"""
import numpy as np
import pytest

from tests.contact.test_contact_term import R, crossing_beams
from tests.conftest import read_monitors, run_cli, run_inprocess, write_scene
from tests.hard._outcome import assert_converged_or_clean_stop, read_steps, reference

CROSSING_NODE = 6  # wire-order index of the end node at the middle of a 6-element wire


def scene(drop, eps, history=True, out="out"):
    return crossing_beams(2 * R + 0.01, n_a=6, n_b=6, hold="ends", displace_b=-drop, eps=eps,
                          history=history, out=out)


def crossing_separation(out_dir):
    """z_b − z_a and the distance of the two crossing nodes at every step."""
    wire = reference(out_dir, "node_wire")
    a = np.flatnonzero(wire == 0)[CROSSING_NODE]
    b = np.flatnonzero(wire == 1)[CROSSING_NODE]
    steps = read_steps(out_dir)
    dz = np.array([s["positions"][b, 2] - s["positions"][a, 2] for s in steps])
    dist = np.array([np.linalg.norm(s["positions"][b] - s["positions"][a]) for s in steps])
    gaps = [s["attrs"].get("contact_min_gap") for s in steps[1:]]
    return dz, dist, gaps


def assert_not_crossed(out_dir):
    dz, dist, gaps = crossing_separation(out_dir)
    assert np.all(dz > 0), dz  # b never gets below a
    assert np.all(dist - 2 * R >= -0.1 * R), (dist - 2 * R) / R
    assert all(g is not None and g >= -0.1 * R for g in gaps), gaps


@pytest.mark.parametrize("drop,eps", [(20 * R, 1.0e4), (40 * R, 1.0e5)])
def test_history_normal_holds_a_huge_increment(tmp_path, drop, eps):
    code = run_inprocess("run", write_scene(tmp_path, scene(drop, eps)))
    run = assert_converged_or_clean_stop(code, tmp_path / "out")
    assert code == 0 and run["steps"] == 1  # one increment, as asked
    assert_not_crossed(tmp_path / "out")
    # Action = reaction through the single contact.
    last = read_monitors(tmp_path / "out")[-1]
    assert last["fb.z"] == pytest.approx(-last["fa.z"], rel=1e-9) and last["fb.z"] > 0


def test_without_history_normal_the_same_press_crosses(tmp_path):
    """The check above can fail: the plain gap lets b pass through a."""
    code = run_inprocess("run", write_scene(tmp_path, scene(20 * R, 1.0e4, history=False)))
    assert code == 0
    dz, _, _ = crossing_separation(tmp_path / "out")
    assert dz[-1] < 0


def test_huge_increment_two_ranks(tmp_path):
    """One wire per rank (the contact pair spans both): same result as one rank."""
    path = write_scene(tmp_path, scene(40 * R, 1.0e5, out=str(tmp_path / "o1")))
    assert run_inprocess("run", path) == 0
    r = run_cli(["run", path, "--out", str(tmp_path / "o2")], ranks=2)
    assert_converged_or_clean_stop(r.returncode, tmp_path / "o2", r.stderr)
    assert r.returncode == 0, r.stderr
    assert_not_crossed(tmp_path / "o2")
    one, two = read_monitors(tmp_path / "o1")[-1], read_monitors(tmp_path / "o2")[-1]
    for k in ("fa.z", "fb.z", "ra.z", "rb.z"):
        assert two[k] == pytest.approx(one[k], rel=1e-8), k
