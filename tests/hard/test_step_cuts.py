"""Step cuts provoked and recovered, and a hopeless case failing cleanly.

The crossing beams of tests/hard/test_huge_increment_crossing.py (b pressed 40 R onto a,
ε_p = 1e5): in one increment with at most 4 Newton iterations the controller must cut and
still reach the state the uncut solve reaches (frictionless, elastic: the equilibrium does not
depend on the path). With b starting 0.6 mm above a and at most 2 iterations per increment,
the increment in which contact starts can never converge above ``min_step``: exit 1, and every
converged step (results.h5, monitors.csv, the VTU files) stays readable.
"""
import os
import re

import meshio
import numpy as np
import pytest

from tests.conftest import read_monitors, read_run, run_cli, run_inprocess, write_scene
from tests.contact.test_contact_term import R, crossing_beams
from tests.hard._outcome import assert_clean_stop, assert_converged_or_clean_stop, read_steps
from tests.hard.test_huge_increment_crossing import assert_not_crossed, scene


def test_cut_steps_recover_the_uncut_solution(tmp_path):
    (tmp_path / "cut").mkdir()
    (tmp_path / "full").mkdir()
    cut = scene(40 * R, 1.0e5)
    cut["solver"].update(max_iterations=4)
    code = run_inprocess("run", write_scene(tmp_path / "cut", cut))
    run = assert_converged_or_clean_stop(code, tmp_path / "cut" / "out")
    assert code == 0 and run["cut_steps"] >= 1
    assert_not_crossed(tmp_path / "cut" / "out")
    rows = read_monitors(tmp_path / "cut" / "out")
    # Rejected attempts count in run.json, not in the accepted steps' column.
    assert run["newton_iterations"] > sum(r["newton_iterations"] for r in rows)
    assert max(r["newton_iterations"] for r in rows) <= 4
    assert run_inprocess("run", write_scene(tmp_path / "full", scene(40 * R, 1.0e5))) == 0
    full = read_monitors(tmp_path / "full" / "out")[-1]
    for k in ("fa.z", "fb.z", "ra.z", "rb.z"):
        assert rows[-1][k] == pytest.approx(full[k], rel=1e-6), k


def run_with_zeroed_jacobians(tmp_path, monkeypatch, method, calls_zeroed):
    """The crossing beams of ``scene(40 R, 1e5)`` with the Jacobian zeroed (singular: MUMPS
    delays every pivot until its workspace runs out) at the given calls of ``method``;
    (exit status, log, run.json, last monitor row)."""
    import io
    from contextlib import redirect_stdout

    from fdpetsc import assembly

    calls = []
    original = getattr(assembly.Assembler, method)

    def zeroing(self, X, J, lam, *args):
        original(self, X, J, lam, *args)
        calls.append(1)
        if len(calls) in calls_zeroed:
            J.zeroEntries()

    monkeypatch.setattr(assembly.Assembler, method, zeroing)
    (tmp_path / "failing").mkdir()
    log = io.StringIO()
    with redirect_stdout(log):
        code = run_inprocess("run", write_scene(tmp_path / "failing", scene(40 * R, 1.0e5)))
    monkeypatch.undo()
    out = tmp_path / "failing" / "out"
    return code, log.getvalue(), read_run(out), read_monitors(out)[-1]


def uncut_end_state(tmp_path):
    (tmp_path / "full").mkdir()
    assert run_inprocess("run", write_scene(tmp_path / "full", scene(40 * R, 1.0e5))) == 0
    return read_monitors(tmp_path / "full" / "out")[-1]


def test_a_failed_factorization_is_a_cut_not_the_end_of_the_run(tmp_path, monkeypatch):
    """One Newton iterate gets a singular tangent (as at a wild iterate of the coarse
    tensile braid on CI): MUMPS fails (INFOG(1) = −8 or −9: every pivot delayed until the
    workspace runs out), the attempt is cut, and the next attempt must factor again. Without
    resetting the PC every later factorization reports the old failure and all cuts fail
    at their predictor. A failure at an iterate raises no workspace."""
    code, log, run, last = run_with_zeroed_jacobians(tmp_path, monkeypatch, "jacobian", {2})
    assert code == 0, log
    assert re.search(r"not converged \(DIVERGED_LINEAR_SOLVE: factorization failed, MUMPS "
                     r"INFOG\(1\) = -[89], \d+ iterations\)", log), log
    assert "ICNTL(14)" not in log
    assert run["cut_steps"] == 1
    full = uncut_end_state(tmp_path)
    for k in ("fa.z", "fb.z", "ra.z", "rb.z"):
        assert last[k] == pytest.approx(full[k], rel=1e-6), k


def test_a_predictor_out_of_workspace_is_factored_again(tmp_path, monkeypatch):
    """The first step's tangent predictor (its Jacobian zeroed: MUMPS runs out of workspace)
    fails: it is factored again at once, the step needs no cut, and that factorization and
    every later one have twice the workspace margin ICNTL(14)."""
    from fdpetsc import solver

    margins = []
    original = solver.LoadStepper._linear_solve_failure

    def recording(self, raise_workspace=False):
        why, raised = original(self, raise_workspace)
        if not why:
            margins.append(self.snes.getKSP().getPC().getFactorMatrix().getMumpsIcntl(14))
        return why, raised

    monkeypatch.setattr(solver.LoadStepper, "_linear_solve_failure", recording)
    code, log, run, last = run_with_zeroed_jacobians(tmp_path, monkeypatch, "raw_jacobian", {1})
    assert code == 0, log
    m = re.search(r"tangent predictor at λ = 1.000000: factorization failed, MUMPS INFOG\(1\) = "
                  r"-[89] \(workspace: ICNTL\(14\) (\d+) → (\d+) %\); factoring again", log)
    assert m and int(m.group(2)) == 2 * int(m.group(1)), log
    assert margins and set(margins) == {int(m.group(2))}  # what MUMPS used from then on
    assert run["cut_steps"] == 0
    full = uncut_end_state(tmp_path)
    for k in ("fa.z", "fb.z", "ra.z", "rb.z"):
        assert last[k] == pytest.approx(full[k], rel=1e-6), k


def hopeless_scene(out):
    s = crossing_beams(2 * R + 0.6, n_a=6, n_b=6, hold="ends", displace_b=-2.0, eps=1.0e5,
                       steps=8, out=out)
    s["solver"].update(max_iterations=2, min_step=0.1, grow_factor=1.0)
    s["output"]["vtu"] = True
    return s


def test_hopeless_case_fails_cleanly_on_two_ranks(tmp_path):
    out = tmp_path / "o2"
    r = run_cli(["run", write_scene(tmp_path, hopeless_scene(str(out)))], ranks=2)
    run = assert_clean_stop(r.returncode, out, r.stderr)
    assert "error: load step from λ = 0.25 did not converge" in r.stderr
    assert run["ranks"] == 2 and run["last_converged_step"] == 2  # the contact-free steps
    steps = read_steps(out)
    for s in steps:  # every kept step also as VTU, with the same points
        vtu = meshio.read(out / f"fields_{s['attrs']['step']:06d}.vtu")
        assert np.array_equal(vtu.points, s["positions"])
        assert np.isfinite(vtu.point_data["displacement"]).all()
    with open(out / "fields.pvd") as f:
        assert f.read().count("<DataSet") == len(steps)
    assert not os.path.exists(out / f"fields_{len(steps):06d}.vtu")
