"""fdpetsc sweep: grid expansion, key overrides, validation before any run, failure records,
the gathered table against closed forms, and the Slurm array script run with bash."""
import csv
import json
import os
import re
import subprocess

import pytest
import yaml

from fdpetsc import variants as V
from fdpetsc.scene import SceneError
from fdpetsc.sweep import grid, parse_sweep
from tests.beam.test_mechanics import cantilever
from tests.conftest import ROOT, read_run, write_scene

HOPELESS = 10.0  # k = P L²/EI = 10: no Newton in 3 iterations, and no cut to 1/4 allowed


def cantilever_sweep(tmp_path, loads, **extra):
    """A 4-element cantilever (L = 1, EI = 1) over tip loads P; solver settings under which
    P = 10 fails while P ≤ 1e-2 converges in one step."""
    write_scene(tmp_path, cantilever(4, load=loads[0], steps=1, max_iterations=3,
                                     min_step=0.5), "base.yaml")
    sweep = {"base": "base.yaml", "set": {"output.vtu": False},
             "parameters": {"loads[0].force": [[0.0, -p, 0.0] for p in loads]},
             "quantities": [{"name": "deflection", "qoi": "final_monitor", "column": "tip.y"}],
             **extra}
    return write_scene(tmp_path, sweep, "sweep.yaml")


def read_table(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def sweep_main(args):
    from fdpetsc.cli import main

    return main(["sweep"] + [str(a) for a in args])


# -------------------------------------------------------------------- grid, overrides


def test_grid_is_the_full_product_last_key_fastest_and_zip_groups_move_together():
    params = {"a": [1, 2], "b": ["x", "y", "z"], "c": [10, 20]}
    assert grid(params) == [{"a": a, "b": b, "c": c} for a in (1, 2) for b in "xyz"
                            for c in (10, 20)]
    zipped = grid(params, [("a", "c")])
    assert zipped == [{"a": 1, "b": "x", "c": 10}, {"a": 1, "b": "y", "c": 10},
                      {"a": 1, "b": "z", "c": 10}, {"a": 2, "b": "x", "c": 20},
                      {"a": 2, "b": "y", "c": 20}, {"a": 2, "b": "z", "c": 20}]
    # the group is one axis where its first key in parameters (a) stands; key order kept
    later = grid(params, [("c", "a")])
    assert [list(p) for p in later] == [["a", "b", "c"]] * 6
    assert [(p["a"], p["c"]) for p in later] == [(1, 10), (1, 10), (1, 10), (2, 20), (2, 20),
                                                 (2, 20)]


def test_zip_group_of_unequal_lists_is_refused(tmp_path):
    path = cantilever_sweep(tmp_path, [1e-3, 2e-3], zip=[["loads[0].force", "beams[0].elements"]])
    data = yaml.safe_load(open(path))
    data["parameters"]["beams[0].elements"] = [2, 4, 8]
    write_scene(tmp_path, data, "sweep.yaml")
    with pytest.raises(SceneError, match=r"zip\[0\]: the keys of a zip group need lists of "
                                         r"equal length \(got loads\[0\]\.force: 2, "
                                         r"beams\[0\]\.elements: 3\)"):
        parse_sweep(path)


def test_override_sets_nested_keys_without_touching_the_base():
    base = cantilever(4, load=1.0)
    scene = V.override(base, {"beams[0].elements": 8, "solver.rtol": 1e-9,
                              "contact.beam_to_beam.penalty": 5.0,
                              "loads[0].force": [0, 0, -2.0]})
    assert scene["beams"][0]["elements"] == 8 and base["beams"][0]["elements"] == 4
    assert scene["solver"] == {"steps": 5, "rtol": 1e-9}  # the section's other keys kept
    assert scene["contact"] == {"beam_to_beam": {"penalty": 5.0}}  # missing sections made
    assert scene["loads"][0] == {"set": "tip", "force": [0, 0, -2.0]}
    assert V.key_parts("beams[0].section.radius") == ("beams", 0, "section", "radius")


@pytest.mark.parametrize("key,message", [
    ("beams[1].elements", r"beams\[1\]\.elements: beams has 1 entries, no \[1\]"),
    ("beams.bar.elements", r"beams\.bar\.elements: beams is not a mapping, so it has no key 'bar'"),
    ("solver.steps.x", r"solver\.steps is not a mapping"),
    ("beams[0]..x", r"is not a scene key path"),
])
def test_override_errors_name_the_key(key, message):
    with pytest.raises(ValueError, match=message):
        V.override(cantilever(4, load=1.0), {key: 1})


@pytest.mark.parametrize("param,values,pattern", [
    ("beams[0].elements", [4, 0], r"point 0001 \(beams\[0\]\.elements = 0\): "
                                  r"beams\[0\]\.elements: must be >= 1 \(got 0\)"),
    ("beams[0].elemnts", [4, 8], r"point 0000 \(beams\[0\]\.elemnts = 4\): beams\[0\]\.elemnts: "
                                 r"unknown key \(did you mean 'elements'\?\)"),
    ("beams[2].elements", [4], r"point 0000 .*beams\[2\]\.elements: beams has 1 entries"),
    ("node_sets.tip.at", ["end", "middle"], r"point 0001 .*node_sets\.tip\.at: must be one of"),
])
def test_a_bad_point_exits_2_names_point_and_key_and_runs_nothing(tmp_path, capsys, param,
                                                                  values, pattern):
    path = cantilever_sweep(tmp_path, [1e-3])
    data = yaml.safe_load(open(path))
    data["parameters"] = {param: values}
    write_scene(tmp_path, data, "sweep.yaml")
    assert sweep_main([path, "--out", tmp_path / "sw"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("fdpetsc: error: ")
    assert re.search(pattern, err), err
    assert not (tmp_path / "sw").exists()


@pytest.mark.parametrize("change,pattern", [
    ({"quantities": [{"qoi": "final_monitor", "column": "tipp.x"}]},
     r"point 0000 .*quantity final_monitor: column 'tipp.x' is not written"),
    ({"quantities": [{"qoi": "braid_axial_force"}]}, r"braid_axial_force: needs a braid"),
    ({"quantities": [{"qoi": "final_monitr"}]}, r"did you mean 'final_monitor'"),
    ({"parameters": {"output.dir": ["a", "b"]}}, r"parameters\[output\.dir\]: is set by fdpetsc"),
    ({"set": {"loads[0].force": [0, 0, 1]}}, r"parameters\[loads\[0\]\.force\]: is also fixed"),
    ({"paramters": {}}, r"paramters: unknown key \(did you mean 'parameters'\?\)"),
])
def test_bad_sweep_file_exits_2_and_writes_nothing(tmp_path, capsys, change, pattern):
    path = cantilever_sweep(tmp_path, [1e-3])
    data = yaml.safe_load(open(path))
    data.update(change)
    write_scene(tmp_path, data, "sweep.yaml")
    assert sweep_main([path, "--out", tmp_path / "sw"]) == 2
    err = capsys.readouterr().err
    assert re.search(pattern, err), err
    assert not (tmp_path / "sw").exists()


# ------------------------------------------------------------------------------- runs


def test_sweep_records_the_failed_point_and_gathers_the_others(tmp_path):
    loads = [1e-3, HOPELESS, 2e-3]
    path = cantilever_sweep(tmp_path, loads)
    out = tmp_path / "sw"
    assert sweep_main([path, "--out", out, "--jobs", "2"]) == 1  # one point failed
    rows = read_table(out / "sweep.csv")
    assert [r["point"] for r in rows] == ["0000", "0001", "0002"]
    assert [json.loads(r["loads[0].force"])[1] for r in rows] == [-p for p in loads]
    assert [r["status"] for r in rows] == ["converged", "failed", "converged"]
    failed = read_run(out / "points" / "0001" / "out")
    assert failed["status"] == "failed"
    assert rows[1]["reason"] == failed["message"] and "did not converge" in rows[1]["reason"]
    assert int(rows[1]["cut_steps"]) == failed["cut_steps"] > 0
    assert rows[1]["deflection"] == "nan"
    for r, p in zip(rows, loads):
        if p == HOPELESS:
            continue
        run = read_run(out / "points" / r["point"] / "out")
        assert int(r["steps"]) == run["steps"] == 1
        assert int(r["newton_iterations"]) == run["newton_iterations"]
        assert float(r["wall_s"]) == pytest.approx(run["wall_s"]["total"], rel=1e-8)
        # Euler–Bernoulli tip deflection P L³ / (3 EI), L = EI = 1 (k ≤ 2e-3: linear to 1e-6)
        assert -float(r["deflection"]) == pytest.approx(p / 3.0, rel=1e-5)
    for point in ("0000", "0001", "0002"):
        d = out / "points" / point
        assert (d / "exit_status").read_text().strip() == ("1" if point == "0001" else "0")
        assert ("fdpetsc: error:" in (d / "run.err").read_text()) == (point == "0001")
        assert "fdpetsc: error:" not in (d / "run.log").read_text()
        assert yaml.safe_load(open(d / "scene.yaml"))["output"]["dir"] == "out"
    with open(out / "plots" / "deflection.png", "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"


def _point(tmp_path, exit_status=None, run=None, stderr=None):
    d = tmp_path / "p"
    (d / "out").mkdir(parents=True)
    if exit_status is not None:
        (d / "exit_status").write_text(f"{exit_status}\n")
    if run is not None:
        (d / "out" / "run.json").write_text(json.dumps(run))
    if stderr is not None:
        (d / "run.err").write_text(stderr)
    return d


def test_outcomes_of_crashed_unfinished_and_unrun_points(tmp_path):
    running = {"status": "running", "steps": 3, "cut_steps": 0, "newton_iterations": 9,
               "load_factor": 0.3, "wall_s": {"total": 2.5}}
    tb = "Traceback (most recent call last):\n  File x\nMemoryError: out of memory\n-----\n\n"
    o = V.read_outcome(_point(tmp_path, 139, running, tb))
    assert (o.status, o.reason) == ("crashed", "exit status 139: MemoryError: out of memory")
    assert (o.steps, o.wall_s) == (3, 2.5)
    (tmp_path / "p" / "exit_status").write_text("-9\n")
    assert V.read_outcome(tmp_path / "p").reason.startswith("killed by signal 9")
    (tmp_path / "p" / "exit_status").unlink()
    o = V.read_outcome(tmp_path / "p")
    assert o.status == "unfinished" and "λ = 0.3" in o.reason
    (tmp_path / "p" / "out" / "run.json").unlink()
    assert V.read_outcome(tmp_path / "p").status == "not_run"
    # exit status 1 from an exception, not a failed solve: a crash
    (tmp_path / "p" / "exit_status").write_text("1\n")
    (tmp_path / "p" / "out" / "run.json").write_text(json.dumps(running))
    assert V.read_outcome(tmp_path / "p").status == "crashed"


# ---------------------------------------------------------------------------- Slurm


def _bash(args, **env_extra):
    env = {k: v for k, v in os.environ.items() if not k.startswith(("SLURM_", "FDPETSC_"))}
    env.update(env_extra)
    return subprocess.run(["bash"] + [str(a) for a in args], capture_output=True, text=True,
                          timeout=600, env=env)


def test_slurm_array_script_runs_the_points_with_bash(tmp_path):
    path = cantilever_sweep(tmp_path, [1e-3, 4e-3])
    out = tmp_path / "sw"
    assert sweep_main([path, "--out", out, "--slurm", "--np", "2"]) == 0
    script = (out / "sweep.sbatch").read_text()
    assert "#SBATCH --array=0-1\n" in script and "#SBATCH --ntasks=2\n" in script
    assert not (out / "points" / "0000" / "exit_status").exists()  # written, not run
    # array task 1 alone (as Slurm would start it), on the 2 ranks the sweep asked for
    r = _bash([out / "sweep.sbatch"], SLURM_ARRAY_TASK_ID="1")
    assert r.returncode == 0, r.stderr
    assert "on 2 rank(s)" in r.stdout
    assert read_run(out / "points" / "0001" / "out")["ranks"] == 2
    assert sweep_main(["--gather", out]) == 1  # point 0 has not run
    assert [r["status"] for r in read_table(out / "sweep.csv")] == ["not_run", "converged"]
    # no array task id: every point, serially, then the gather
    r = _bash([os.path.join(ROOT, "slurm", "sweep_array.sbatch"), out])
    assert r.returncode == 0, r.stderr
    rows = read_table(out / "sweep.csv")
    assert [r["status"] for r in rows] == ["converged", "converged"]
    for r, p in zip(rows, (1e-3, 4e-3)):
        assert -float(r["deflection"]) == pytest.approx(p / 3.0, rel=1e-5)  # P L³ / 3EI
    assert read_run(out / "points" / "0000" / "out")["ranks"] == 1


def test_slurm_array_script_refuses_what_is_not_a_sweep(tmp_path):
    script = os.path.join(ROOT, "slurm", "sweep_array.sbatch")
    r = _bash([script])
    assert r.returncode != 0 and "usage" in r.stderr
    r = _bash([script, tmp_path])
    assert r.returncode == 2 and "not a sweep directory" in r.stderr
    path = cantilever_sweep(tmp_path, [1e-3])
    assert sweep_main([path, "--out", tmp_path / "sw", "--slurm"]) == 0
    r = _bash([script, tmp_path / "sw"], SLURM_ARRAY_TASK_ID="1")
    assert r.returncode == 2 and "has 1 points" in r.stderr


def test_gather_of_a_directory_that_is_no_sweep_exits_2(tmp_path, capsys):
    assert sweep_main(["--gather", tmp_path]) == 2
    assert "not a sweep directory" in capsys.readouterr().err


# ---------------------------------------------------------------------------- examples


def test_example_braid_sweep_expands_and_validates(tmp_path):
    out = tmp_path / "sw"
    example = os.path.join(ROOT, "cases", "sweeps", "braid_stretch.yaml")
    assert sweep_main([example, "--out", out, "--slurm"]) == 0
    manifest = json.loads((out / "sweep.json").read_text())
    spec = yaml.safe_load(open(example))
    assert [p["values"] for p in manifest["points"]] == grid(spec["parameters"])
    for p in manifest["points"]:
        scene = yaml.safe_load(open(out / "points" / p["id"] / "scene.yaml"))
        assert scene["braid"]["pitch_angle"] == p["values"]["braid.pitch_angle"]
        assert scene["braid"]["wires_per_family"] == p["values"]["braid.wires_per_family"]
        assert scene["output"]["vtu"] is False
