"""Checkpoint and restart (docs/output.md "checkpoint.h5", docs/solver.md "Restart").

A run is SIGKILLed in a subprocess (every process of it, mpirun's ranks included) and
continued with ``fdpetsc run SCENE --restart``; every step of its results.h5, monitors.csv,
fields.pvd and run.json's counters must equal those of the same scene run without a stop, to
1e-10 relative (the same operations on the same numbers: in practice bit for bit). The
scenes exercise what a restart must carry over: a cut and grown increment Δλ and re-based
triads (a cantilever rolled up by a tip moment), contact pairs across two ranks, and a tube
with a coupling and local nodal frames. The kill never relies on anything but the real
files: the run is held with SIGSTOP while monitors.csv is read, so it is killed right after
the step looked for, or at a random moment of a later step.
"""
import json
import math
import os
import random
import shutil
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

import h5py
import meshio
import numpy as np
import pytest

import fdpetsc
from fdpetsc.cli import mpirun_command
from tests.conftest import ROOT, read_monitors, read_run, run_cli, run_inprocess, write_scene
from tests.contact.test_contact_term import R as CONTACT_R, crossing_beams
from tests.contact.test_line_term import alongside
from tests.surface.test_tube_term import ring_scene

EI = 1.0
RADIUS = 0.01
TIP_MOMENT = 2.5  # M L / EI: the tip turns by 2.5 rad, the bar rolls up to 0.4 of a circle


def cantilever(out="out"):
    """Six elements rolled up by a tip moment (and pushed out of plane by a small force). With
    max_iterations 5 the fifth increment is cut (Δλ 1/8 → 1/16) and later ones grow, so the
    λ sequence depends on the controller's state at the restart."""
    E = EI / (math.pi * RADIUS**4 / 4.0)
    return {
        "beams": [{"name": "bar", "curve": {"type": "line", "start": [0, 0, 0], "end": [1, 0, 0]},
                   "elements": 6, "section": {"radius": RADIUS}, "material": {"E": E, "nu": 0.0}}],
        "node_sets": {"root": {"beam": "bar", "at": "start"}, "tip": {"beam": "bar", "at": "end"}},
        "boundary": [{"set": "root", "fix": "all"}],
        "loads": [{"set": "tip", "force": [0.0, 0.0, 0.3]},
                  {"set": "tip", "moment": [0.0, 0.0, TIP_MOMENT]}],
        "solver": {"steps": 8, "max_iterations": 5, "max_step": 0.3},
        "output": {"dir": out, "monitors": [
            {"name": "tip", "set": "tip", "quantity": "position"},
            {"name": "rot", "set": "tip", "quantity": "rotation_vector"},
            {"name": "root", "set": "root", "quantity": "reaction_force"}]},
    }


def pressed_beams(out="out"):
    """Two crossing beams pressed together by a load (tests/contact): one contact pair, on two
    ranks between wires of different ranks."""
    return crossing_beams(2 * CONTACT_R + 0.001, n_a=5, n_b=6, hold="ends", load=0.5, steps=6,
                          out=out)


def ring_in_tube(out="out"):
    """A closed ring (coupled ends, local-frame conditions) in a shrinking tube (tests/surface)."""
    scene = ring_scene(out=out)
    scene["solver"] = {"steps": 8, "max_step": 0.125}
    return scene


# ------------------------------------------------------------------------- killing a run
def _process_tree(pid):
    """pid and all its descendants (mpirun puts each rank in a process group of its own)."""
    children = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                ppid = int(f.read().rsplit(")", 1)[1].split()[1])
        except (OSError, IndexError, ValueError):
            continue
        children.setdefault(ppid, []).append(int(entry))
    tree, todo = [], [pid]
    while todo:
        p = todo.pop()
        tree.append(p)
        todo += children.get(p, [])
    return tree


def _signal(pids, sig):
    for p in pids:
        try:
            os.kill(p, sig)
        except ProcessLookupError:
            pass


def _monitor_rows(out):
    try:
        with open(os.path.join(out, "monitors.csv")) as f:
            return sum(1 for _ in f) - 1
    except FileNotFoundError:
        return -1


def kill_run(scene_path, out, after_step, ranks=1, then_run=0.0):
    """Run ``fdpetsc run`` in a subprocess and SIGKILL it once monitors.csv has the row of
    ``after_step``, or ``then_run`` seconds of running after that. Returns the rows seen."""
    env = fdpetsc._env.configure_environment(dict(os.environ))
    args = ["run", scene_path, "--out", str(out)]
    cmd = mpirun_command(ranks, args) if ranks > 1 else [sys.executable, "-m", "fdpetsc"] + args
    with open(os.path.join(os.path.dirname(scene_path), "killed.log"), "w") as log:
        proc = subprocess.Popen(cmd, env=env, cwd=ROOT, stdout=log, stderr=log)
    try:
        while True:
            tree = _process_tree(proc.pid)
            _signal(tree, signal.SIGSTOP)
            if proc.poll() is not None:
                pytest.fail(f"the run ended (status {proc.returncode}) before step {after_step}")
            rows = _monitor_rows(out)
            if rows > after_step:
                break
            _signal(tree, signal.SIGCONT)
            time.sleep(0.002)
        if then_run:
            _signal(tree, signal.SIGCONT)
            time.sleep(then_run)
            tree = _process_tree(proc.pid)
            _signal(tree, signal.SIGSTOP)
        _signal(tree, signal.SIGKILL)
    finally:
        _signal(_process_tree(proc.pid), signal.SIGKILL)
        proc.wait()
    return rows


# ------------------------------------------------------------------------ comparing runs
def _checkpoint_step(out):
    with h5py.File(os.path.join(out, "checkpoint.h5"), "r") as h5:
        return json.loads(h5["_json"].asstr()[()])["step"]


def assert_same_run(a, b, rtol=1e-10):
    """Every step of b's output equals a's: monitors (but wall time), results.h5 (every field,
    λ, iterations), the VTU collection and run.json's counters."""
    ma, mb = read_monitors(a), read_monitors(b)
    assert len(ma) == len(mb)
    for ra, rb in zip(ma, mb):
        for key in ra:
            if key != "wall_s":
                assert rb[key] == pytest.approx(ra[key], rel=rtol, abs=1e-12), key
    with h5py.File(os.path.join(a, "results.h5"), "r") as ha, \
            h5py.File(os.path.join(b, "results.h5"), "r") as hb:
        assert sorted(ha["steps"]) == sorted(hb["steps"])
        for name in ha["steps"]:
            ga, gb = ha["steps"][name], hb["steps"][name]
            assert gb.attrs["load_factor"] == pytest.approx(ga.attrs["load_factor"], rel=1e-12)
            assert gb.attrs["newton_iterations"] == ga.attrs["newton_iterations"]
            assert sorted(ga) == sorted(gb)
            for key in ga:
                x, y = ga[key][()], gb[key][()]
                finite = np.abs(x[np.isfinite(x)])
                scale = float(finite.max()) if finite.size else 0.0
                np.testing.assert_allclose(y, x, rtol=rtol, atol=rtol * scale + 1e-300,
                                           err_msg=f"step {name} {key}")
    if os.path.exists(os.path.join(a, "fields.pvd")):
        with open(os.path.join(a, "fields.pvd")) as fa, open(os.path.join(b, "fields.pvd")) as fb:
            assert fa.read() == fb.read()
        assert sorted(f for f in os.listdir(a) if f.endswith(".vtu")) == \
            sorted(f for f in os.listdir(b) if f.endswith(".vtu"))
    ja, jb = read_run(a), read_run(b)
    for key in ("status", "steps", "cut_steps", "newton_iterations", "limited_iterations",
                "load_factor", "contact", "surface"):
        _assert_close(jb.get(key), ja.get(key), rtol, key)
    # The timers go on from the checkpoint's totals.
    assert jb["wall_s"]["output"] > 0 and jb["wall_s"]["total"] >= jb["wall_s"]["assembly"]
    assert not any(f.endswith((".tmp", ".shadow", ".old")) for f in os.listdir(b))


def _assert_close(y, x, rtol, where):
    """y == x for nested dicts / lists, numbers to rtol."""
    if isinstance(x, dict):
        assert sorted(y) == sorted(x), where
        for k in x:
            _assert_close(y[k], x[k], rtol, f"{where}.{k}")
    elif isinstance(x, list):
        assert len(y) == len(x), where
        for i, (a, b) in enumerate(zip(y, x)):
            _assert_close(a, b, rtol, f"{where}[{i}]")
    elif isinstance(x, float):
        assert y == pytest.approx(x, rel=rtol, abs=1e-300, nan_ok=True), where
    else:
        assert y == x, where


def _restart_inprocess(path, out):
    return run_inprocess("run", path, out, petsc_args=["--restart"])


# The cantilever is killed after its cut: the next Δλ (3/32, not the initial 1/8) and the cut
# count must carry over.
def wires_alongside():
    s = alongside(2 * CONTACT_R)
    s["solver"].update(steps=4, max_step=0.25)
    return s


def cantilever_with_momentum():
    """The momentum's shift is the last easy step's motion: the restart must continue it."""
    s = cantilever()
    s["solver"].update(max_iterations=8, easy_iterations=8)
    s["solver"]["stabilization"] = {"damping": 0.02, "pseudo_time": "load_factor",
                                    "momentum": 0.9, "relax": "final"}
    return s


@pytest.mark.parametrize("scene, after_step", [(cantilever, 6), (pressed_beams, 2),
                                               (ring_in_tube, 3), (wires_alongside, 2),
                                               (cantilever_with_momentum, 4)],
                         ids=["cantilever", "contact", "tube", "line_contact", "momentum"])
def test_killed_run_restarts_to_the_uninterrupted_result(tmp_path, scene, after_step, capsys):
    path = write_scene(tmp_path, scene())
    assert run_inprocess("run", path, tmp_path / "whole") == 0
    kill_run(path, tmp_path / "killed", after_step)
    step = _checkpoint_step(tmp_path / "killed")
    assert after_step - 1 <= step < read_run(tmp_path / "whole")["steps"]
    capsys.readouterr()
    assert _restart_inprocess(path, tmp_path / "killed") == 0
    log = capsys.readouterr().out
    lam = read_monitors(tmp_path / "whole")[step]["load_factor"]
    assert f"restarted from step {step} at λ = {lam:.6f}" in log
    assert_same_run(tmp_path / "whole", tmp_path / "killed")


def test_two_rank_checkpoint_restarts_on_two_and_on_one_rank(tmp_path):
    path = write_scene(tmp_path, pressed_beams())
    r = run_cli(["run", path, "--out", str(tmp_path / "whole")], ranks=2)
    assert r.returncode == 0, r.stderr
    kill_run(path, tmp_path / "killed", 2, ranks=2)
    assert read_run(tmp_path / "killed")["ranks"] == 2
    shutil.copytree(tmp_path / "killed", tmp_path / "on_one")
    r = run_cli(["run", path, "--out", str(tmp_path / "killed"), "--restart"], ranks=2)
    assert r.returncode == 0, r.stderr
    assert "restarted from step" in r.stdout and "written on 2 rank(s)" in r.stdout
    assert_same_run(tmp_path / "whole", tmp_path / "killed")
    # The gathered state does not depend on the ranks: a serial continuation agrees to the
    # round-off of a different parallel decomposition (tests/contact: 1e-8 between 1 and 2 ranks).
    assert _restart_inprocess(path, tmp_path / "on_one") == 0
    assert_same_run(tmp_path / "whole", tmp_path / "on_one", rtol=1e-8)
    assert read_run(tmp_path / "on_one")["ranks"] == 1


def _assert_every_file_readable(out):
    """Open every output file the way a user would; return (checkpoint step, monitors steps,
    results.h5 steps)."""
    with h5py.File(os.path.join(out, "results.h5"), "r") as h5:
        h5_steps = sorted(int(s) for s in h5["steps"])
        for s in h5["steps"].values():
            for d in s.values():
                d[()]
    assert read_run(out)["status"] == "running"
    mon_steps = [int(r["step"]) for r in read_monitors(out)]  # every value parses
    root = ET.parse(os.path.join(out, "fields.pvd")).getroot()
    for ds in root.iter("DataSet"):
        assert meshio.read(os.path.join(out, ds.get("file"))).points.shape[1] == 3
    step = _checkpoint_step(out)
    with h5py.File(os.path.join(out, "checkpoint.h5"), "r") as h5:
        h5.visititems(lambda name, obj: obj[()] if isinstance(obj, h5py.Dataset) else None)
    return step, mon_steps, h5_steps


def test_sigkill_mid_step_loses_at_most_that_step(tmp_path):
    path = write_scene(tmp_path, cantilever())
    assert run_inprocess("run", path, tmp_path / "whole") == 0
    kill_run(path, tmp_path / "killed", 2, then_run=random.uniform(0.0, 0.05))
    step, mon_steps, h5_steps = _assert_every_file_readable(tmp_path / "killed")
    # Output is written step by step, the checkpoint last: the files hold the checkpoint's
    # step and at most the step after it (in progress when the run was killed).
    for steps in (mon_steps, h5_steps):
        assert steps == list(range(len(steps))) and step + 1 <= len(steps) <= step + 2
    assert _restart_inprocess(path, tmp_path / "killed") == 0
    assert_same_run(tmp_path / "whole", tmp_path / "killed")


# ------------------------------------------------------------------- refusing to restart
def _snapshot(out):
    return {f: (os.path.getmtime(os.path.join(out, f)), os.path.getsize(os.path.join(out, f)))
            for f in os.listdir(out)}


def test_restart_may_change_the_solver_settings(tmp_path, capsys):
    """A run that failed (no cut allowed) continues from its checkpoint with other solver
    settings, keeping its converged steps, with increments within the new max_step, and ends
    where the uninterrupted run ends: the elastic equilibrium at λ = 1 does not depend on
    the λ sequence that reached it."""
    ref = tmp_path / "ref"
    assert run_inprocess("run", write_scene(tmp_path, cantilever(), "ref.yaml"), ref) == 0
    failing = cantilever()
    failing["solver"]["max_cuts"] = 0
    out = tmp_path / "o"
    assert run_inprocess("run", write_scene(tmp_path, failing, "failing.yaml"), out) == 1
    run = read_run(out)
    assert run["status"] == "failed" and run["last_converged_step"] >= 2
    kept = read_monitors(out)
    capsys.readouterr()
    fixed = cantilever()
    fixed["solver"].update(steps=20, max_step=0.05)  # below the checkpoint's next Δλ (≥ 1/8)
    assert _restart_inprocess(write_scene(tmp_path, fixed, "fixed.yaml"), out) == 0
    assert "solver settings differ" in capsys.readouterr().out
    rows, ref_rows = read_monitors(out), read_monitors(ref)
    assert rows[:len(kept)] == kept
    lam = [r["load_factor"] for r in rows[len(kept) - 1:]]
    assert max(np.diff(lam)) <= 0.05 + 1e-12
    assert read_run(out)["status"] == "converged" and rows[-1]["load_factor"] == 1.0
    for key in ("tip.x", "tip.y", "tip.z", "rot.z"):
        assert rows[-1][key] == pytest.approx(ref_rows[-1][key], rel=1e-7, abs=1e-9)


def test_restart_may_add_line_contact(tmp_path, capsys):
    """Point contact alone stops where the pressed wires overlap alongside each other (5°,
    tests/hard/test_near_parallel.py); the run continues from its checkpoint with line
    contact added, keeping its steps, records from which step line contact applies, and
    ends where a run with line contact from the start ends. Any other change of the contact
    section is still refused."""
    whole = tmp_path / "whole"
    line = wires_alongside()
    assert run_inprocess("run", write_scene(tmp_path, line, "line.yaml"), whole) == 0
    point = wires_alongside()
    del point["contact"]["beam_to_beam"]["line_contact"]
    point["solver"]["max_cuts"] = 0  # the stall stops the run at once
    out = tmp_path / "o"
    assert run_inprocess("run", write_scene(tmp_path, point, "point.yaml"), out) == 1
    kept = read_monitors(out)
    step = read_run(out)["last_converged_step"]
    assert 1 <= step < 4
    other = wires_alongside()
    other["contact"]["beam_to_beam"]["min_angle"] = 3.0
    capsys.readouterr()
    assert _restart_inprocess(write_scene(tmp_path, other, "other.yaml"), out) == 2
    assert "section(s) contact changed" in capsys.readouterr().err
    assert _restart_inprocess(write_scene(tmp_path, line, "line.yaml"), out) == 0
    assert "line contact settings differ" in capsys.readouterr().out
    rows = read_monitors(out)
    assert rows[:len(kept)] == kept and rows[-1]["load_factor"] == 1.0
    run = read_run(out)
    assert run["contact"]["line_contact_since_step"] == step
    assert read_run(whole)["contact"]["line_contact_since_step"] == 0
    ref = read_monitors(whole)[-1]
    for key in ("b_mid.z", "fa.z"):
        assert rows[-1][key] == pytest.approx(ref[key], rel=1e-5, abs=1e-9)
    # changed again, to other Gauss points: the line history starts anew
    finer = wires_alongside()
    finer["contact"]["beam_to_beam"]["line_contact"]["gauss_points"] = 8
    finer["solver"].update(steps=8, max_step=0.125)
    assert run_inprocess("run", write_scene(tmp_path, finer, "finer.yaml"), tmp_path / "f") == 0
    capsys.readouterr()
    kill_run(write_scene(tmp_path, line, "line2.yaml"), tmp_path / "g", 2)
    assert _restart_inprocess(write_scene(tmp_path, finer, "finer2.yaml"), tmp_path / "g") == 0
    assert "line contact settings differ" in capsys.readouterr().out
    assert read_monitors(tmp_path / "g")[-1]["load_factor"] == 1.0
    assert read_monitors(tmp_path / "g")[-1]["fa.z"] == pytest.approx(
        read_monitors(tmp_path / "f")[-1]["fa.z"], rel=1e-4)


def test_restart_refusals(tmp_path, capsys):
    scene = cantilever()
    path = write_scene(tmp_path, scene)
    out = tmp_path / "o"
    # No checkpoint: bad input, nothing written.
    assert _restart_inprocess(path, out) == 2
    assert "no checkpoint to restart from" in capsys.readouterr().err
    assert not out.exists()
    assert run_inprocess("run", path, out) == 0
    before = _snapshot(out)
    # A run that converged: said so, nothing touched.
    capsys.readouterr()
    assert _restart_inprocess(path, out) == 0
    assert "already converged (step 10" in capsys.readouterr().out
    # Another scene: the changed section is named, nothing touched.
    scene["loads"][1]["moment"] = [0.0, 0.0, 2.4]
    scene["output"]["every"] = 2
    assert _restart_inprocess(write_scene(tmp_path, scene, "other.yaml"), out) == 2
    err = capsys.readouterr().err
    assert "different scene" in err and "loads, output" in err
    assert _snapshot(out) == before
    # The scene may be run from another folder: output.dir is not compared.
    scene = cantilever(out=str(out))
    sub = tmp_path / "moved"
    sub.mkdir()
    assert run_inprocess("run", write_scene(sub, scene), petsc_args=["--restart"]) == 0
    # A fresh run in the directory removes the checkpoint with the rest of the old output.
    assert run_inprocess("geometry", path, out) == 0
    assert not (out / "checkpoint.h5").exists()
    assert _restart_inprocess(path, out) == 2


def test_a_scene_field_added_later_leaves_the_digests_of_older_scenes_alone():
    """`surfaces.*.motion(stepwise).rounding` came after checkpoints existed: at its default
    the section a digest is taken of has exactly the keys it had before, so their
    checkpoints still restart; set, it is compared like any other key."""
    from fdpetsc.checkpoint import _plain
    from fdpetsc.scene.schema import Segment, StepwiseMotion

    motion = dict(segments=(Segment(1.0, 1.0), Segment(3.0, 2.0)), transition=1.0, k_t=2.0,
                  lambda_shift=0.01, k_x=0.5)
    assert set(_plain(StepwiseMotion(**motion))) == {"segments", "transition", "k_t",
                                                      "lambda_shift", "k_x", "plateau", "type"}
    assert _plain(StepwiseMotion(**motion, rounding=0.25))["rounding"] == 0.25



def test_the_stabilization_keys_added_later_leave_older_solver_digests_alone():
    """`solver.stabilization.pseudo_time` and `momentum` at their defaults leave the
    stabilization section with the keys it had before them."""
    from fdpetsc.checkpoint import _plain
    from fdpetsc.scene.schema import Stabilization

    older = {"damping", "relaxation_steps", "relax", "relaxation_tolerance", "max_damping",
             "damping_factor"}
    assert set(_plain(Stabilization(damping=0.1, relaxation_steps=8))) == older
    changed = _plain(Stabilization(damping=0.1, relaxation_steps=8, pseudo_time="load_factor",
                                   momentum=0.9))
    assert changed["pseudo_time"] == "load_factor" and changed["momentum"] == 0.9


# -------------------------------------------------------------- contact state round trip
def test_contact_state_survives_the_checkpoint(tmp_path):
    """The state a continuation needs comes back exactly: contact histories (normal and
    closest-point start of each pair), candidate and pattern pairs, counters; U, the triads,
    λ, the Jacobian's pattern and the timers."""
    from fdpetsc import checkpoint
    from fdpetsc.driver import prepare
    from fdpetsc.solver import LoadStepper

    class Stop(Exception):
        pass

    path = write_scene(tmp_path, pressed_beams(out=str(tmp_path / "o")))
    sc, model, problem, _, out = prepare(path)
    os.makedirs(out, exist_ok=True)

    def save_and_stop(rec):
        checkpoint.save(out, checkpoint.scene_digest(sc), problem, stepper)
        if rec.step == 3:
            raise Stop

    stepper = LoadStepper(problem, sc.solver, on_step=save_and_stop, log=lambda *a: None)
    with pytest.raises(Stop):
        stepper.run()
    sc2, model2, fresh, _, _ = prepare(path)
    saved = checkpoint.read(os.path.join(out, "checkpoint.h5"))["problem"]
    fresh.restore(saved)
    old, new = problem.terms[-1], fresh.terms[-1]
    assert old.name == "beam-to-beam contact" and old.history.key.size >= 1
    for key, value in old.checkpoint().items():
        if key != "stats":
            np.testing.assert_array_equal(new.checkpoint()[key], value, err_msg=key)
    assert new.stats == old.stats and new.stats["active_pairs_per_step"] == [1, 1, 1]
    np.testing.assert_array_equal(model2.kinematics.Qn, model.kinematics.Qn)
    np.testing.assert_array_equal(fresh.assembler.U.getArray(), problem.assembler.U.getArray())
    assert fresh.lam == problem.lam == 0.5
    assert fresh.timers.seconds == problem.timers.seconds  # the totals go on from here
    assert fresh.timers.summary()["total"] >= saved["wall_total"] > 0
    assert fresh.assembler.J.getInfo()["nz_allocated"] == problem.assembler.J.getInfo()["nz_allocated"]


# ---------------------------------------------------------- results.h5 under SIGKILL
WRITER = r"""
import sys
import numpy as np
from fdpetsc.output import Output
out_dir, shadow_bytes = sys.argv[1], int(sys.argv[2])
n = 20000  # 4 MB per step
ref = {"positions": np.zeros((n, 3)), "node_wire": np.zeros(n, dtype=np.int64),
       "wire_family": np.array([0]), "wire_radius": np.array([0.1]),
       "segments": np.stack([np.arange(n - 1), np.arange(1, n)], axis=1)}
out = Output(out_dir, 0, ref, ["m"], every=3)
out.results.shadow_bytes = shadow_bytes
print("ready", flush=True)
step = 0
while True:
    fields = {k: np.full((n, 3), float(step)) for k in ("positions", "a", "b", "c", "d", "e")}
    out.write_step(step, 0.01 * step, 1, 0.0, fields, {"m": np.full(3, float(step))})
    step += 1
"""


@pytest.mark.parametrize("shadow_bytes", [0, 2**40], ids=["shadow", "whole_copy"])
def test_results_h5_survives_sigkill_at_any_moment(tmp_path, shadow_bytes):
    """Kill a writer of big steps at random moments: results.h5 always opens and holds whole
    steps 0 … m; monitors.csv has those rows (and at most the next); resuming at m − 1 drops
    the later rows, step groups and VTU files."""
    from fdpetsc.output import Output

    env = fdpetsc._env.configure_environment(dict(os.environ))
    rng = random.Random(shadow_bytes)
    for trial in range(3):
        out = tmp_path / f"t{trial}"
        proc = subprocess.Popen([sys.executable, "-c", WRITER, str(out), str(shadow_bytes)],
                                env=env, cwd=ROOT, stdout=subprocess.PIPE, text=True)
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(rng.uniform(0.3, 0.8))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        proc.stdout.close()
        with h5py.File(out / "results.h5", "r") as h5:
            steps = sorted(int(s) for s in h5["steps"])
            assert steps == list(range(len(steps))) and len(steps) >= 3
            for s in steps:
                g = h5["steps"][f"{s:06d}"]
                assert sorted(g) == ["a", "b", "c", "d", "e", "positions"]
                assert np.all(g["e"][()] == s) and g.attrs["load_factor"] == 0.01 * s
        rows = [int(r["step"]) for r in read_monitors(out)]
        assert rows == list(range(len(rows))) and len(steps) <= len(rows) <= len(steps) + 1
        for ds in ET.parse(out / "fields.pvd").getroot().iter("DataSet"):
            assert meshio.read(out / ds.get("file")).points.shape == (20000, 3)
        keep = steps[-2]
        n = 20000
        ref = {"positions": np.zeros((n, 3)), "node_wire": np.zeros(n, dtype=np.int64),
               "wire_family": np.array([0]), "wire_radius": np.array([0.1]),
               "segments": np.stack([np.arange(n - 1), np.arange(1, n)], axis=1)}
        Output(str(out), 0, ref, ["m"], every=3, resume_step=keep).close()
        with h5py.File(out / "results.h5", "r") as h5:
            assert sorted(int(s) for s in h5["steps"]) == list(range(keep + 1))
        assert [int(r["step"]) for r in read_monitors(out)] == list(range(keep + 1))
        vtus = sorted(f for f in os.listdir(out) if f.endswith(".vtu"))
        assert vtus == [f"fields_{s:06d}.vtu" for s in range(0, keep + 1, 3)]
        files = [ds.get("file") for ds in ET.parse(out / "fields.pvd").getroot().iter("DataSet")]
        assert files == vtus
        assert not any(f.endswith((".tmp", ".shadow", ".old")) for f in os.listdir(out))


def test_shadow_copy_lags_one_step_and_is_removed_at_the_end(tmp_path):
    from fdpetsc.output import Output

    ref = {"positions": np.zeros((3, 3)), "node_wire": np.zeros(3, dtype=np.int64),
           "wire_family": np.array([0]), "wire_radius": np.array([0.1]),
           "segments": np.array([[0, 1], [1, 2]])}
    out = Output(str(tmp_path), 0, ref, ["m"], write_vtu=False)
    out.results.shadow_bytes = 0
    for step in range(4):
        out.write_step(step, 0.1 * step, 1, 0.0, {"positions": np.full((3, 3), step)},
                       {"m": np.zeros(3)})
    with h5py.File(tmp_path / "results.h5", "r") as h5, \
            h5py.File(tmp_path / "results.h5.shadow", "r") as sh:
        assert sorted(h5["steps"]) == ["000000", "000001", "000002", "000003"]
        assert sorted(sh["steps"]) == ["000000", "000001", "000002"]
        assert np.all(h5["steps"]["000003"]["positions"][()] == 3)
        assert np.all(sh["reference"]["positions"][()] == 0)
    out.close()
    assert sorted(os.listdir(tmp_path)) == ["monitors.csv", "results.h5"]
    # Below the size threshold every step is a whole copy: no shadow is left.
    small = Output(str(tmp_path / "small"), 0, ref, ["m"], write_vtu=False)
    small.write_step(0, 0.0, 0, 0.0, {"positions": np.zeros((3, 3))}, {"m": np.zeros(3)})
    assert sorted(os.listdir(tmp_path / "small")) == ["monitors.csv", "results.h5"]
