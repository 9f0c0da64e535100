"""The command line (DESIGN.md "Command-line contract"), run as ``python -m fdpetsc`` subprocesses.

Exit status 0 done, 2 bad input (the message names the key or value, nothing is written).
Expected numbers come from hand counts of the Hermite layout (24 wires x 80 elements:
3,864 nodes, 23,256 DOFs, the paper's figures) and from the scene itself.
"""
import copy
import os
import re

import h5py
import numpy as np
import pytest

from tests.conftest import read_monitors, read_run, run_cli, write_scene

BRAID = {"wires_per_family": 12, "radius": 8.355, "length": 87.5, "pitch_angle": 61.73,
         "wire_radius": 0.11, "interweave": {"amplitude": 0.2, "every": 1},
         "elements_per_wire": 80, "material": {"E": 206000, "G": 81500}}


def braid_scene(**over):
    scene = {"braid": copy.deepcopy(BRAID),
             "node_sets": {"front": {"braid": "ends_start"}, "back": {"braid": "ends_end"}},
             "boundary": [{"set": "front", "fix": "all"}],
             "output": {"dir": "out/braid",
                        "monitors": [{"name": "back", "set": "back", "quantity": "position"}]}}
    scene.update(over)
    return scene


def beam_scene():
    return {"beams": [{"name": "bar", "curve": {"type": "line", "start": [0, 0, 0], "end": [10, 0, 0]},
                       "elements": 4, "section": {"radius": 0.1}, "material": {"E": 1.0e5, "nu": 0.3}}],
            "node_sets": {"root": {"beam": "bar", "at": "start"}, "tip": {"beam": "bar", "at": "end"}},
            "boundary": [{"set": "root", "fix": "all"}],
            "loads": [{"set": "tip", "force": [0, 0, -1.0e-3]}],
            "output": {"dir": "out"}}


# --------------------------------------------------------------------------------- help
@pytest.mark.parametrize("args", [["--help"], ["run", "--help"], ["check", "--help"],
                                  ["geometry", "--help"], ["post", "--help"]])
def test_help_exits_zero(args):
    r = run_cli(args)
    assert r.returncode == 0, r.stderr
    assert "usage: fdpetsc" in r.stdout
    if len(args) == 2:
        assert args[0] in r.stdout.split("\n")[0]
        assert ("DIR" if args[0] == "post" else "scene") in r.stdout
    else:
        for c in ("run", "check", "geometry", "post"):
            assert c in r.stdout


def test_no_command_and_stray_argument_exit_2(tmp_path):
    assert run_cli([]).returncode == 2
    path = write_scene(tmp_path, braid_scene())
    r = run_cli(["check", path, "stray"])
    assert r.returncode == 2
    assert "stray" in r.stderr


# ---------------------------------------------------------------------------- bad input
def _set(d, path, value):
    for k in path[:-1]:
        d = d[k]
    if value is _DEL:
        del d[path[-1]]
    else:
        d[path[-1]] = value


_DEL = object()

BAD = [
    # (id, key path to change, value, expected text in stderr, regex)
    ("missing-key", ("braid", "length"), _DEL, r"braid\.length: required key is missing"),
    ("unknown-key", ("braid", "raduis"), 8.0, r"braid\.raduis: unknown key.*did you mean 'radius'"),
    ("wrong-type", ("braid", "elements_per_wire"), "eighty", r"braid\.elements_per_wire: must be an integer"),
    ("negative-radius", ("braid", "wire_radius"), -0.11, r"braid\.wire_radius: must be > 0"),
    ("undefined-set", ("boundary", 0, "set"), "fornt", r"boundary\[0\]\.set: no node set named 'fornt'"),
]


BAD_RUNS = [("run", b) for b in BAD] + [("geometry", BAD[1]), ("geometry", BAD[4]), ("check", BAD[0])]


@pytest.mark.parametrize("command,case", BAD_RUNS, ids=[f"{c}-{b[0]}" for c, b in BAD_RUNS])
def test_bad_scene_exits_2_and_writes_nothing(tmp_path, case, command):
    _, path, value, pattern = case
    scene = braid_scene()
    _set(scene, path, value)
    scene_path = write_scene(tmp_path, scene)
    out = tmp_path / "explicit_out"
    r = run_cli([command, scene_path] + (["--out", str(out)] if command != "check" else []))
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert re.search(pattern, r.stderr), r.stderr
    assert r.stderr.startswith("fdpetsc: error: ")
    assert "Traceback" not in r.stderr
    assert not out.exists()
    assert sorted(os.listdir(tmp_path)) == ["scene.yaml"]  # nor the scene's own output.dir


def test_beam_negative_section_radius_names_the_key(tmp_path):
    scene = beam_scene()
    scene["beams"][0]["section"]["radius"] = -1.0
    r = run_cli(["run", write_scene(tmp_path, scene)])
    assert r.returncode == 2
    assert "beams[0].section.radius: must be > 0 (got -1.0)" in r.stderr
    assert sorted(os.listdir(tmp_path)) == ["scene.yaml"]


def test_interpenetrating_braid_exits_2_names_the_crossing(tmp_path):
    scene = braid_scene()
    scene["braid"]["interweave"]["amplitude"] = 0.11  # √2 · 0.11 = 0.156 < 2 r_w = 0.22
    scene_path = write_scene(tmp_path, scene)
    out = tmp_path / "o"
    r = run_cli(["geometry", scene_path, "--out", str(out)])
    assert r.returncode == 2
    assert "interpenetrate" in r.stderr
    assert re.search(r"braid[+-]\d\d x braid[+-]\d\d", r.stderr), r.stderr
    assert "braid.interweave.amplitude" in r.stderr  # the key to change
    # The worst clearance is negative, at most √2 A_p − 2 r_w (the crossing-point separation).
    c = float(re.search(r"clearance (-[0-9.]+) mm", r.stderr).group(1))
    assert c <= np.sqrt(2) * 0.11 - 0.22 + 1e-3
    assert not out.exists() and sorted(os.listdir(tmp_path)) == ["scene.yaml"]


@pytest.mark.parametrize("kind", ["missing", "directory", "bad-yaml"])
def test_unreadable_scene_exits_2(tmp_path, kind):
    if kind == "missing":
        path = str(tmp_path / "nope.yaml")
    elif kind == "directory":
        path = str(tmp_path / "adir")
        os.mkdir(path)
    else:
        path = str(tmp_path / "broken.yaml")
        with open(path, "w") as f:
            f.write("braid: [\n")
    before = sorted(os.listdir(tmp_path))
    r = run_cli(["run", path, "--out", str(tmp_path / "o")])
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    if kind == "bad-yaml":
        assert "line" in r.stderr and "YAML" in r.stderr
    else:
        assert "cannot read scene file" in r.stderr and os.path.basename(path) in r.stderr
    assert sorted(os.listdir(tmp_path)) == before


def test_bad_input_under_mpirun_exits_2_once(tmp_path):
    scene = braid_scene()
    scene["braid"]["wire_radius"] = -0.11
    out = tmp_path / "o"
    r = run_cli(["run", write_scene(tmp_path, scene), "--out", str(out)], ranks=2)
    assert r.returncode == 2
    assert r.stderr.count("braid.wire_radius: must be > 0") == 1  # rank 0 only
    assert not out.exists()


# ------------------------------------------------------------------------------- check
def test_check_prints_the_model_summary(tmp_path):
    path = write_scene(tmp_path, braid_scene())
    r = run_cli(["check", path])
    assert r.returncode == 0, r.stderr
    lines = {ln.split()[0]: ln for ln in r.stdout.splitlines() if ln.strip()}
    assert re.search(r"^wires\s+24\b", lines["wires"])
    assert re.search(r"^elements\s+1920$", lines["elements"])
    assert re.search(r"^nodes\s+3864$", lines["nodes"])
    assert re.search(r"^dofs\s+23256$", lines["dofs"])
    assert "beam elasticity" in lines["terms"]
    assert re.search(r"rank 0\s+wires 0–23 \(24\), 1920 elements, dofs 0–23255", r.stdout)
    assert "crossings" in lines
    # Crossing-point separation √2 A_p = 0.283 mm: clearance ≤ 0.283 − 0.22, and > 0 here.
    c = float(re.search(r"clearance\s+min ([-0-9.e]+) mm", r.stdout).group(1))
    assert 0.0 < c <= np.sqrt(2) * 0.2 - 0.22 + 1e-3
    assert re.search(r"braid[+-]\d\d x braid[+-]\d\d", lines["clearance"])
    assert sorted(os.listdir(tmp_path)) == ["scene.yaml"]  # check writes nothing


def test_set_replaces_scene_keys_before_the_scene_is_validated(tmp_path):
    """24 wires × 120 elements: 121 end nodes × 9 DOFs + 120 middle nodes × 3 per wire."""
    path = write_scene(tmp_path, braid_scene())
    r = run_cli(["check", path, "--set", "braid.elements_per_wire=120",
                 "--set", "boundary[0].fix=[x, y, z]"])
    assert r.returncode == 0, r.stderr
    assert re.search(r"^elements\s+2880$", r.stdout, re.M)
    assert re.search(r"^dofs\s+34776$", r.stdout, re.M)
    assert ('overrides  braid.elements_per_wire = 120, boundary[0].fix = ["x", "y", "z"]'
            in r.stdout)


@pytest.mark.parametrize("pair,fragment", [
    ("solver.max_step", "--set solver.max_step: must be KEY=VALUE"),
    ("braid..radius=1", "is not a scene key path"),
    ("boundary[3].set=front", "boundary has 1 entries, no [3]"),
    ("braid.elements_per_wire=-3",
     "braid.elements_per_wire: must be >= 1 (got -3) (set by --set)"),
    ("solver.stabilization={damping: 0.1, momentum: 2}", "solver.stabilization.momentum: must be < 1"),
    ("solver.max_step=[0.1", "invalid YAML"),
])
def test_set_errors_exit_2_and_name_the_key(tmp_path, pair, fragment):
    path = write_scene(tmp_path, braid_scene())
    r = run_cli(["run", path, "--set", pair])
    assert r.returncode == 2
    assert fragment in r.stderr
    assert sorted(os.listdir(tmp_path)) == ["scene.yaml"]


@pytest.mark.parametrize("pairs", [["solver.steps=4", "solver.steps=5"],
                                   ["solver.stabilization.momentum=0.5",
                                    "solver.stabilization={damping: 0.1}"]])
def test_set_of_overlapping_keys_exits_2_before_mpirun(tmp_path, pairs):
    """One would silently replace the other; the check comes before ``--np`` relaunches, so
    the error is printed once."""
    path = write_scene(tmp_path, braid_scene())
    r = run_cli(["run", path, "--np", "2", "--set", pairs[0], "--set", pairs[1]])
    assert r.returncode == 2
    first_key = pairs[0].split("=")[0]
    assert r.stderr.count(f"--set {pairs[1]}: overlaps --set {first_key}=…") == 1
    assert sorted(os.listdir(tmp_path)) == ["scene.yaml"]


def test_check_under_mpirun_prints_the_partition(tmp_path):
    path = write_scene(tmp_path, braid_scene())
    r = run_cli(["check", path], ranks=2)
    assert r.returncode == 0, r.stderr
    assert r.stdout.count("dofs       23256") == 1
    assert re.search(r"rank 0\s+wires 0–11 \(12\), 960 elements, dofs 0–11627", r.stdout)
    assert re.search(r"rank 1\s+wires 12–23 \(12\), 960 elements, dofs 11628–23255", r.stdout)


# ---------------------------------------------------------------------------- geometry
@pytest.fixture(scope="module")
def geometry_runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("geometry")
    path = write_scene(d, braid_scene())
    r1 = run_cli(["geometry", path, "--out", str(d / "serial")])
    r2 = run_cli(["geometry", path, "--out", str(d / "two")], ranks=2)
    return d, r1, r2


def test_geometry_writes_the_reference_configuration(geometry_runs):
    import meshio

    d, r, _ = geometry_runs
    assert r.returncode == 0, r.stderr
    out = d / "serial"
    assert {"results.h5", "fields.pvd", "fields_000000.vtu", "monitors.csv", "run.json"} <= set(os.listdir(out))
    with h5py.File(out / "results.h5", "r") as h5:
        assert list(h5["steps"]) == ["000000"]
        ref, s0 = h5["reference"], h5["steps/000000"]
        assert ref["positions"].shape == (3864, 3) and ref["quaternions"].shape == (3864, 4)
        assert ref["elements"].shape == (1920, 3)
        assert np.array_equal(s0["positions"][()], ref["positions"][()])
        assert np.allclose(s0["displacement"][()], 0.0)
        assert s0.attrs["load_factor"] == 0.0
    mesh = meshio.read(out / "fields_000000.vtu")
    assert mesh.points.shape == (3864, 3)
    assert [c.type for c in mesh.cells] == ["line"]
    assert mesh.cells[0].data.shape == (2 * 1920, 2)
    assert set(np.unique(mesh.point_data["family"])) == {-1, 1}
    assert np.allclose(mesh.point_data["radius"], 0.11)
    assert np.array_equal(np.unique(mesh.point_data["wire"]), np.arange(24))
    with open(out / "fields.pvd") as f:
        assert 'file="fields_000000.vtu"' in f.read()
    rows = read_monitors(out)
    assert len(rows) == 1 and rows[0]["step"] == 0
    assert rows[0]["back.z"] == pytest.approx(87.5, abs=1e-9)  # the braid length l_fd
    assert rows[0]["back.x"] == pytest.approx(0.0, abs=1e-9)  # 24 ends symmetric about the axis
    run = read_run(out)
    assert (run["dofs"], run["nodes"], run["elements"], run["ranks"]) == (23256, 3864, 1920, 1)


def test_geometry_on_two_ranks_is_the_same(geometry_runs):
    d, r1, r2 = geometry_runs
    assert r1.returncode == 0 and r2.returncode == 0, r2.stderr
    assert read_run(d / "two")["ranks"] == 2
    with h5py.File(d / "serial" / "results.h5", "r") as a, h5py.File(d / "two" / "results.h5", "r") as b:
        for key in ("positions", "quaternions", "tangents"):
            assert np.allclose(a["steps/000000"][key][()], b["steps/000000"][key][()], rtol=0, atol=1e-12)
            assert np.allclose(a["reference"][key][()], b["reference"][key][()], rtol=0, atol=1e-12)
        assert list(b["reference/wire_rank"][()]) == [0] * 12 + [1] * 12
    m1, m2 = read_monitors(d / "serial")[0], read_monitors(d / "two")[0]
    assert [m2[f"back.{a}"] for a in "xyz"] == pytest.approx([m1[f"back.{a}"] for a in "xyz"], abs=1e-12)


# -------------------------------------------------------------------------------- post
def test_post_lists_the_output_directory(geometry_runs):
    d, _, _ = geometry_runs
    r = run_cli(["post", str(d / "serial")])
    assert r.returncode == 0, r.stderr
    assert re.search(r"status\s+geometry", r.stdout)
    assert "dofs 23256" in r.stdout and "ranks 1" in r.stdout
    assert re.search(r"monitors\s+1 rows: step, load_factor, newton_iterations, wall_s, back.x, back.y, back.z",
                     r.stdout)
    assert re.search(r"results\s+1 steps; fields: .*positions.*quaternions", r.stdout)
    assert re.search(r"vtu\s+1 files", r.stdout)


def test_post_of_a_missing_directory_exits_2(tmp_path):
    r = run_cli(["post", str(tmp_path / "nothing")])
    assert r.returncode == 2
    assert "no such output directory" in r.stderr
