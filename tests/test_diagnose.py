"""``fdpetsc diagnose``: the per-iterate report of one increment, against the closed-form gap
and force of a prescribed overlap, and from a checkpoint against the run's own next step."""
import re

import pytest

from tests.conftest import read_monitors, run_inprocess, write_scene
from tests.contact.test_contact_term import EPS, R, crossing_beams, pressed_scene


def diagnose(capsys, path, *args):
    from fdpetsc.cli import main

    code = main(["diagnose", path, *args])
    return code, capsys.readouterr().out


def pair_lines(out):
    return [line for line in out.splitlines() if line.startswith("    pair (")]


def test_first_increment_lists_the_crossing_with_its_closed_form_gap(tmp_path, capsys):
    """Both beams held, centerlines 2R − δ apart: no residual (every DOF prescribed), so the
    crossing is watched by name (beam a at its middle, s = 1): active with ḡ = −δ and
    f_c = ε_p δ; nothing is written."""
    delta = 0.01
    path = write_scene(tmp_path, crossing_beams(2 * R - delta, out=str(tmp_path / "out")))
    code, out = diagnose(capsys, path, "--near", "a@1.0")
    assert code == 0
    assert "has no checkpoint: the first increment from λ = 0" in out
    assert re.search(r"increment λ = 0\.000000 → 1\.000000: converged", out)
    lines = pair_lines(out)
    assert lines and all("active" in line for line in lines)
    gap = float(re.search(r"ḡ ([-+0-9.]+) µm", lines[-1]).group(1))
    force = float(re.search(r"f_c ([-+0-9.e]+) N", lines[-1]).group(1))
    assert gap == pytest.approx(-1e3 * delta, abs=1e-4)
    assert force == pytest.approx(EPS * delta, rel=1e-4)
    assert not (tmp_path / "out").exists()


def test_from_a_checkpoint_it_solves_the_runs_next_step(tmp_path, capsys):
    """The pressed beams (four steps) killed once their second step is written (the
    checkpoint then holds step 1 or 2), then diagnosed: the next increment ends at the
    contact force the whole run has at that step."""
    from tests.test_restart import kill_run

    whole = tmp_path / "whole"
    assert run_inprocess("run", write_scene(tmp_path, pressed_scene(str(whole)), "whole.yaml")) == 0
    path = write_scene(tmp_path, pressed_scene(str(tmp_path / "part")), "part.yaml")
    kill_run(path, tmp_path / "part", 2)
    code, out = diagnose(capsys, path, "--near", "a@0.0")
    assert code == 0
    step = int(re.search(r"from the checkpoint of step (\d+)", out).group(1))
    assert re.search(r"converged \(", out) and step >= 1
    lines = [line for line in pair_lines(out) if "active" in line]
    force = float(re.search(r"f_c ([-+0-9.e]+) N", lines[-1]).group(1))
    assert force == pytest.approx(-float(read_monitors(whole)[step + 1]["fa.z"]), rel=1e-5)


def test_bad_near_spec_and_dlam_are_named(tmp_path, capsys):
    from fdpetsc.cli import main

    path = write_scene(tmp_path, crossing_beams(2 * R, out=str(tmp_path / "out")))
    for args, message in ((["--near", "zz@1"], "--near 'zz@1': no wire 'zz'"),
                          (["--near", "a"], "--near 'a': expected WIRE@S"),
                          (["--dlam", "0"], "--dlam 0: must be > 0")):
        assert main(["diagnose", path, *args]) == 2
        assert message in capsys.readouterr().err
    assert run_inprocess("run", path) == 0  # a finished run has no next increment
    capsys.readouterr()
    assert main(["diagnose", path]) == 2
    assert "there is no next increment to diagnose" in capsys.readouterr().err


def test_two_ranks_report_what_one_does(tmp_path, capsys):
    """The pressed beams' first increment: the same iterations and the same last contact
    row on two ranks (rows gathered from both)."""
    from tests.conftest import run_cli

    path = write_scene(tmp_path, pressed_scene(str(tmp_path / "out")))
    code, one = diagnose(capsys, path)
    two = run_cli(["diagnose", path], ranks=2)
    assert code == 0 and two.returncode == 0, two.stderr
    iterates = [re.findall(r"^iterate +(\d+)", out, re.M) for out in (one, two.stdout)]
    assert iterates[0] == iterates[1] and len(iterates[0]) > 2
    last = [pair_lines(out)[-1] for out in (one, two.stdout)]
    f = [float(re.search(r"f_c ([-+0-9.e]+) N", line).group(1)) for line in last]
    assert "active" in last[0] and f[1] == pytest.approx(f[0], rel=1e-6)


def test_line_contact_points_are_listed_with_their_closed_form_load(tmp_path, capsys):
    """Parallel wires held with a uniform overlap δ (tests/contact/test_line_term.py): no
    point contact, and every Gauss point of the elements around a's middle is listed with
    ḡ = −δ and the line load q = c ε_p δ / l_a (l_a = 0.4)."""
    from tests.contact.test_line_term import LINE

    delta = 0.01
    scene = crossing_beams(2 * R - delta, angle_deg=0.0, out=str(tmp_path / "out"))
    scene["contact"]["beam_to_beam"]["line_contact"] = LINE
    code, out = diagnose(capsys, write_scene(tmp_path, scene), "--near", "a@1.0")
    assert code == 0 and not [line for line in pair_lines(out) if "active" in line]
    lines = [line for line in out.splitlines() if line.startswith("    line (")]
    assert len(lines) >= 2 * LINE["gauss_points"]
    for line in lines:
        assert float(re.search(r"ḡ ([-+0-9.]+) µm", line).group(1)) == pytest.approx(
            -1e3 * delta, abs=1e-4)
        assert float(re.search(r"q ([-+0-9.e]+) N/mm", line).group(1)) == pytest.approx(
            EPS * delta / 0.4, rel=1e-6)
