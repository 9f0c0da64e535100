"""Shared helpers: write a scene, run a command in-process or under mpirun, read outputs."""
import csv
import json
import os
import subprocess
import sys

import pytest
import yaml

import fdpetsc  # noqa: F401  (environment for petsc4py and Open MPI)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)


def write_scene(directory, scene, name="scene.yaml"):
    path = os.path.join(str(directory), name)
    with open(path, "w") as f:
        yaml.safe_dump(scene, f, sort_keys=False)
    return path


def run_inprocess(command, scene_path, out_dir=None, petsc_args=()):
    """Run a CLI command in this process; returns the exit status."""
    from fdpetsc.cli import main

    argv = [command, scene_path] + (["--out", str(out_dir)] if out_dir else []) + list(petsc_args)
    return main(argv)


def run_cli(args, ranks=1, timeout=900, module="fdpetsc"):
    """Run ``fdpetsc ARGS`` (or ``python -m MODULE ARGS``) in a subprocess (under mpirun for
    ranks > 1)."""
    from fdpetsc.cli import mpirun_command

    env = fdpetsc._env.configure_environment(dict(os.environ))
    cmd = (mpirun_command(ranks, list(args), module) if ranks > 1
           else [sys.executable, "-m", module] + list(args))
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env, cwd=ROOT)


def read_monitors(out_dir):
    with open(os.path.join(str(out_dir), "monitors.csv")) as f:
        rows = list(csv.DictReader(f))
    return [{k: float(v) for k, v in r.items()} for r in rows]


def assert_same_monitors(out_a, out_b, keys=None, rel=1e-8, abs=1e-12):
    """Two runs (e.g. on 1 and 2 ranks) wrote the same monitors.csv rows to round-off:
    every column but wall_s, or only ``keys``."""
    a, b = read_monitors(out_a), read_monitors(out_b)
    assert len(a) == len(b)
    for ra, rb in zip(a, b):
        for k in keys or [k for k in ra if k != "wall_s"]:
            assert rb[k] == pytest.approx(ra[k], rel=rel, abs=abs), k


def read_run(out_dir):
    with open(os.path.join(str(out_dir), "run.json")) as f:
        return json.load(f)


def end_treatment_scene(braid, tube_length, inner_radius, motion, **top):
    """A braid in a tube with the paper's end treatment of the crimping and stepwise cases:
    front wire ends held in local x and z (radial motion only), coinciding wire ends coupled,
    contact between the wires and with the tube (axis z, starting at z = −1). ``top`` adds or
    replaces top-level sections."""
    scene = {
        "braid": braid,
        "node_sets": {"front": {"braid": "ends_start"}, "back": {"braid": "ends_end"}},
        "boundary": [{"set": "front", "fix": ["x", "z"], "frame": "local"}],
        "couplings": [{"type": "positional", "pairs": "coinciding_wire_ends", "penalty": 1.0e4,
                       "tolerance": 0.2}],
        "contact": {"beam_to_beam": {"penalty": 1000, "candidates": "opposite_families"},
                    "beam_to_surface": {"surface": "tube", "penalty": 100}},
        "surfaces": {"tube": {"type": "tube", "axis": {"start": [0, 0, -1], "direction": [0, 0, 1]},
                              "length": tube_length, "inner_radius": inner_radius,
                              "thickness": 0.1, "motion": motion}},
    }
    scene.update(top)
    return scene


@pytest.fixture
def scene_dir(tmp_path):
    return tmp_path
