"""A multi-beam scene solved on 1 and on 2 MPI ranks gives the same answer.

Wires are the unit of distribution: on 2 ranks each rank assembles and owns different wires,
so agreement of every tip to 1e-10 checks the DOF ranges, the parallel assembly and MUMPS'
distributed factorization against the serial run. Two serial runs must agree bit for bit.
"""
import math

import numpy as np

from tests.conftest import read_monitors, read_run, run_cli, run_inprocess, write_scene

E, NU, RADIUS = 2.0e5, 0.3, 0.1


def _beam(name, curve, elements):
    return {"name": name, "curve": curve, "elements": elements,
            "section": {"radius": RADIUS}, "material": {"E": E, "nu": NU}}


BEAMS = [
    _beam("line_a", {"type": "line", "start": [0, 0, 0], "end": [5, 0, 0]}, 10),
    _beam("line_b", {"type": "line", "start": [0, 2, 0], "end": [0, 2, 4]}, 8),
    _beam("arc", {"type": "arc", "center": [0, -3, 0], "start": [3, -3, 0], "normal": [0, 0, 1],
                  "angle": 120.0}, 12),
    _beam("helix", {"type": "helix", "radius": 1.5, "pitch_angle": 40.0, "length": 4.0, "phase": 30.0}, 16),
    _beam("spline", {"type": "points", "points": [[6, 0, 0], [7, 1, 0.5], [8, 0.5, 1.5], [9, 1.5, 2]]}, 10),
]
LOADS = [
    {"set": "line_a_end", "force": [0.0, -0.3, 0.2]},
    {"set": "line_a_end", "moment": [0.1, 0.0, 0.05]},
    {"set": "line_b_end", "force": [0.4, 0.1, 0.0]},
    {"set": "arc_end", "force": [0.0, 0.0, 0.3]},
    {"set": "arc_end", "moment": [0.0, 0.2, 0.0]},
    {"set": "helix_end", "force": [0.2, -0.2, -0.5]},
    {"set": "helix_end", "moment": [0.0, 0.0, 0.3]},
    {"set": "spline_end", "force": [0.0, 0.0, -0.4]},
    {"set": "spline_end", "moment": [-0.05, 0.1, 0.0]},
]


def multi_beam_scene(out):
    names = [b["name"] for b in BEAMS]
    sets = {}
    for n in names:
        sets[f"{n}_start"] = {"beam": n, "at": "start"}
        sets[f"{n}_end"] = {"beam": n, "at": "end"}
    monitors = [{"name": f"{n}_tip", "set": f"{n}_end", "quantity": "position"} for n in names]
    monitors += [{"name": f"{n}_root", "set": f"{n}_start", "quantity": "reaction_force"} for n in names]
    return {"beams": BEAMS, "node_sets": sets,
            "boundary": [{"set": f"{n}_start", "fix": "all"} for n in names],
            "loads": LOADS,
            "solver": {"steps": 3, "rtol": 1e-12, "atol": 1e-12},
            "output": {"dir": str(out), "vtu": False, "hdf5": False, "monitors": monitors}}


def _tips(rows):
    cols = [k for k in rows[0] if k.endswith((".x", ".y", ".z")) and "_tip." in k]
    return np.array([[r[c] for c in cols] for r in rows]), cols


def _run_two_ranks(path, out):
    proc = run_cli(["run", path, "--out", str(out)], ranks=2)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc


def test_two_ranks_match_serial_and_serial_is_deterministic(tmp_path):
    path = write_scene(tmp_path, multi_beam_scene(tmp_path / "unused"))
    d1, d1b, d2 = tmp_path / "serial", tmp_path / "serial_again", tmp_path / "ranks2"
    assert run_inprocess("run", path, d1) == 0
    assert run_inprocess("run", path, d1b) == 0
    proc = _run_two_ranks(path, d2)

    run1, run2 = read_run(d1), read_run(d2)
    assert run1["status"] == run2["status"] == "converged"
    assert run1["ranks"] == 1 and run2["ranks"] == 2
    assert run1["mallocs"] == 0 and run2["mallocs"] == 0
    assert run1["dofs"] == run2["dofs"] == sum(9 * (b["elements"] + 1) + 3 * b["elements"] for b in BEAMS)
    assert "rank 1" in proc.stdout  # the summary lists the second rank's wires

    rows1, rows1b, rows2 = read_monitors(d1), read_monitors(d1b), read_monitors(d2)
    tips1, cols = _tips(rows1)
    tips1b, _ = _tips(rows1b)
    tips2, cols2 = _tips(rows2)
    assert cols == cols2 and len(cols) == 3 * len(BEAMS)
    # Determinism: the same process, the same scene, the same numbers.
    assert np.array_equal(tips1b, tips1)
    # Same load path (the step controller decided the same increments) ...
    lam1 = [r["load_factor"] for r in rows1]
    assert lam1 == [r["load_factor"] for r in rows2]
    assert lam1[-1] == 1.0
    # ... and the same tips at every step, to 1e-10 of the structure's size.
    scale = np.abs(tips1).max()
    np.testing.assert_allclose(tips2, tips1, rtol=0, atol=1e-10 * scale)
    # Every beam actually deformed (no tip sits at its reference position).
    ref = tips1[0].reshape(-1, 3)
    moved = np.linalg.norm(tips1[-1].reshape(-1, 3) - ref, axis=1)
    assert np.all(moved > 1e-3), moved
    # Root reactions balance each beam's tip force (dead loads): global equilibrium per beam.
    last1 = rows1[-1]
    for b in BEAMS:
        n = b["name"]
        F = sum((np.array(ld["force"]) for ld in LOADS if ld["set"] == f"{n}_end" and "force" in ld),
                np.zeros(3))
        r = np.array([last1[f"{n}_root.{c}"] for c in "xyz"])
        np.testing.assert_allclose(r, -F, atol=1e-8)
        r2 = np.array([rows2[-1][f"{n}_root.{c}"] for c in "xyz"])
        np.testing.assert_allclose(r2, r, atol=1e-9)


def test_stabilized_and_relaxed_on_two_ranks_matches_the_plain_serial_run(tmp_path):
    """The viscous stabilization (docs/solver.md) on 2 ranks: each rank damps the DOFs it
    owns. A drag that would change the states (c = 100 N/mm² against tip loads of 0.3–0.5 N)
    is relaxed away after every step, so the tips at every λ both runs reach are the plain serial
    run's, and the 2-rank run is the serial stabilized one."""
    plain = write_scene(tmp_path, multi_beam_scene(tmp_path / "unused"), "plain.yaml")
    scene = multi_beam_scene(tmp_path / "unused")
    scene["solver"]["stabilization"] = {"damping": 100.0}
    stab = write_scene(tmp_path, scene, "stabilized.yaml")
    d0, d1, d2 = tmp_path / "plain", tmp_path / "serial", tmp_path / "ranks2"
    assert run_inprocess("run", plain, d0) == 0
    assert run_inprocess("run", stab, d1) == 0
    _run_two_ranks(stab, d2)
    rows0, rows1 = read_monitors(d0), read_monitors(d1)
    tips0, _ = _tips(rows0)
    tips1, _ = _tips(rows1)
    tips2, _ = _tips(read_monitors(d2))
    scale = np.abs(tips0).max()
    assert read_run(d1)["stabilization"]["relaxation_steps"] >= 3  # at least one per step
    # The controllers may choose other increments (the stabilized solves are easier); at
    # every λ both runs reached, and at λ = 1, the states agree.
    lam0 = [r["load_factor"] for r in rows0]
    common = [(i, lam0.index(r["load_factor"])) for i, r in enumerate(rows1)
              if r["load_factor"] in lam0]
    assert common[-1] == (len(rows1) - 1, len(rows0) - 1) and len(common) >= 2
    for i, j in common:
        np.testing.assert_allclose(tips1[i], tips0[j], rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(tips2, tips1, rtol=0, atol=1e-10 * scale)
