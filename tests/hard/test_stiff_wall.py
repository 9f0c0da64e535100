"""A wire pressed into the tube wall with a very high penalty ε_C.

A straight wire (r_w = R = 0.05 mm, L = 2 mm, 8 elements, E = 2e5 MPa) lies along the axis
of a rigid tube (r_0 = 1 mm), a clearance c = 1e-3 mm inside its wall. Nodal forces consistent
with a uniform line load (q l_e at inner end nodes, q l_e/2 at the two ends, total F = 10 N)
push it outward; its end tangents are held, y, z and the twist of every node too, and weak
springs k_s (positional couplings to a held anchor wire) keep the stiffness matrix regular
before contact. The wire then translates rigidly by u, the penetration u − c is uniform and
(Gauss integration of a constant is exact)

    F = k_s (N + 1) u + ε_C L (u − c)   ⇒   g = −(F − k_s (N + 1) c) / (k_s (N + 1) + ε_C L).
"""
import numpy as np
import pytest

from tests.conftest import read_monitors, read_run, run_cli, run_inprocess, write_scene
from tests.hard._outcome import assert_converged_or_clean_stop, read_steps, reference

R, R0, L, N, F, C, K_S = 0.05, 1.0, 2.0, 8, 10.0, 1.0e-3, 0.01


def scene(eps, out="out"):
    le = L / N
    x0 = R0 - R - C
    line = lambda name, x: {"name": name, "curve": {"type": "line", "start": [x, 0, 1],
                                                    "end": [x, 0, 1 + L]},
                            "elements": N, "section": {"radius": R},
                            "material": {"E": 2.0e5, "nu": 0.3}}
    return {
        "beams": [line("wire", x0), line("anchor", 0.5)],
        "node_sets": {"anchor": {"beam": "anchor", "at": "all"}, "wire": {"beam": "wire", "at": "all"},
                      "start": {"beam": "wire", "at": "start"}, "end": {"beam": "wire", "at": "end"},
                      "inner": {"beam": "wire", "at": {"axial_window": [0.5 * le, L - 0.5 * le]}}},
        "boundary": [{"set": "anchor", "fix": "all"}, {"set": "wire", "fix": ["y", "z", "rz"]},
                     {"set": "start", "fix": ["tx", "ty", "tz"]}, {"set": "end", "fix": ["tx", "ty", "tz"]}],
        "loads": [{"set": "inner", "force": [F * le / L, 0, 0]},
                  {"set": "start", "force": [F * le / (2 * L), 0, 0]},
                  {"set": "end", "force": [F * le / (2 * L), 0, 0]}],
        "couplings": [{"type": "positional", "between": ["anchor", "wire"], "penalty": K_S}],
        "contact": {"beam_to_surface": {"surface": "tube", "penalty": eps}},
        "surfaces": {"tube": {"type": "tube", "axis": {"start": [0, 0, 0], "direction": [0, 0, 1]},
                              "length": 4.0, "inner_radius": R0, "thickness": 0.1}},
        "solver": {"steps": 2, "max_cuts": 3},
        "output": {"dir": out, "vtu": False,
                   "monitors": [{"name": "f", "set": "wire", "quantity": "contact_force"}]},
    }


def closed_form_gap(lam, eps):
    k = K_S * (N + 1)
    return -(lam * F - k * C) / (k + eps * L)


def assert_closed_form(out_dir, eps):
    wire = reference(out_dir, "node_wire") == 0
    ends = wire & (reference(out_dir, "is_end") == 1)
    for s in read_steps(out_dir)[1:]:
        lam = s["attrs"]["load_factor"]
        g = closed_form_gap(lam, eps)
        assert s["attrs"]["surface_min_gap"] == pytest.approx(g, rel=1e-4)
        # From the nodes: every end node sits g inside the wall (uniform translation).
        assert R0 - s["positions"][ends, 0] - R == pytest.approx(np.full(ends.sum(), g), rel=1e-4)
    last = read_monitors(out_dir)[-1]
    assert -last["f.x"] == pytest.approx(eps * L * -closed_form_gap(1.0, eps), rel=1e-4)


@pytest.mark.parametrize("eps", [1.0e6, 1.0e8])
def test_stiff_wall_matches_the_closed_form(tmp_path, eps):
    code = run_inprocess("run", write_scene(tmp_path, scene(eps)))
    assert_converged_or_clean_stop(code, tmp_path / "out")
    assert code == 0
    assert_closed_form(tmp_path / "out", eps)


def test_extreme_penalty_converges(tmp_path):
    code = run_inprocess("run", write_scene(tmp_path, scene(1.0e10)))
    assert_converged_or_clean_stop(code, tmp_path / "out")
    assert code == 0
    assert_closed_form(tmp_path / "out", 1.0e10)


def test_stiff_wall_two_ranks(tmp_path):
    """Wire and anchor on different ranks (the coupling spans them), through the CLI."""
    path = write_scene(tmp_path, scene(1.0e6, out=str(tmp_path / "o2")))
    r = run_cli(["run", path], ranks=2)
    assert_converged_or_clean_stop(r.returncode, tmp_path / "o2", r.stderr)
    assert r.returncode == 0 and read_run(tmp_path / "o2")["ranks"] == 2
    assert_closed_form(tmp_path / "o2", 1.0e6)


def test_progress_line_reports_the_step_itself(tmp_path, capsys):
    assert run_inprocess("run", write_scene(tmp_path, scene(1.0e6))) == 0
    logged = {int(line.split()[1]): float(line.split("surface_min_gap")[1].split()[0])
              for line in capsys.readouterr().out.splitlines()
              if line.startswith("step") and "surface_min_gap" in line}
    steps = read_steps(tmp_path / "out")[1:]
    assert len(logged) == len(steps)
    for s in steps:
        assert logged[s["attrs"]["step"]] == pytest.approx(s["attrs"]["surface_min_gap"], rel=1e-3)
