"""Beam-to-tube contact inside the solver, against closed forms."""
import math

import pytest

from tests.conftest import assert_same_monitors, read_monitors, read_run, run_cli, run_inprocess, write_scene

R = 0.05
EPS_C = 1000.0


def tube(r0, r1, length=10.0):
    return {"type": "tube", "axis": {"start": [0, 0, 0], "direction": [0, 0, 1]},
            "length": length, "inner_radius": r0, "thickness": 0.1,
            "motion": {"type": "uniform", "final_inner_radius": r1}}


def straight_beam_scene(L, tube_length=10.0):
    """A held beam of length L at radius 1 along the axis (z from 1), 6 elements, in a tube
    shrinking 1.2 → 1.0 in 4 steps; monitor f: the contact force on it."""
    return {
        "beams": [{"name": "bar", "curve": {"type": "line", "start": [1, 0, 1], "end": [1, 0, 1 + L]},
                   "elements": 6, "section": {"radius": R}, "material": {"E": 1.0e4, "nu": 0.3}}],
        "node_sets": {"all": {"beam": "bar", "at": "all"}},
        "boundary": [{"set": "all", "fix": "all"}],
        "contact": {"beam_to_surface": {"surface": "tube", "penalty": EPS_C}},
        "surfaces": {"tube": tube(1.2, 1.0, length=tube_length)},
        "solver": {"steps": 4, "max_step": 0.25},
        "output": {"dir": "out", "vtu": False,
                   "monitors": [{"name": "f", "set": "all", "quantity": "contact_force"}]},
    }


def test_straight_beam_in_a_shrinking_tube(tmp_path):
    """Beam at radius 1 along the axis, held; tube 1.2 → 1.0: δ(λ) = max(0, 0.2 λ − 0.15)."""
    L = 8.0
    path = write_scene(tmp_path, straight_beam_scene(L))
    assert run_inprocess("run", path) == 0
    rows = read_monitors(tmp_path / "out")
    for row in rows[1:]:
        delta = max(0.0, 0.2 * row["load_factor"] - 0.15)
        assert -row["f.x"] == pytest.approx(EPS_C * delta * L, rel=1e-12, abs=1e-12)
        assert abs(row["f.y"]) + abs(row["f.z"]) < 1e-9
    info = read_run(tmp_path / "out")
    assert info["surface"]["surface_total_radial_force"] == pytest.approx(EPS_C * 0.05 * L, rel=1e-12)
    # Average radial pressure: total radial force over the inner surface 2π r_i l (r_i = 1).
    assert info["surface"]["surface_pressure"] == pytest.approx(EPS_C * 0.05 * L / (2 * math.pi * 10.0),
                                                               rel=1e-6)



def test_contact_at_the_open_end_of_the_tube_is_reported(tmp_path, capsys):
    """The held beam of the test above in a tube 5.5 long: the element [5, 6.33] of the beam
    z ∈ [1, 9] straddles the tube's end X = 5.5 and is pressed once δ > 0 (λ > 0.75), so
    exactly that step reports one element at the open end and warns."""
    scene = straight_beam_scene(8.0, tube_length=5.5)
    assert run_inprocess("run", write_scene(tmp_path, scene)) == 0
    log = capsys.readouterr().out
    warnings = [line for line in log.splitlines() if "warning:" in line]
    assert len(warnings) == 1 and warnings[0].startswith("step    4")
    assert "1 wire elements in contact with the tube reach past its end" in warnings[0]
    assert "[0, 5.5] mm" in warnings[0]
    assert read_run(tmp_path / "out")["surface"]["surface_elements_at_open_end"] == 1


E_RING, EPS_RING, R1_RING = 1.0e4, 100.0, 0.95


def ring_scene(out="out"):
    E, eps, r1 = E_RING, EPS_RING, R1_RING
    return {
        "beams": [{"name": "ring", "curve": {"type": "arc", "center": [0, 0, 5], "start": [1, 0, 5],
                                             "normal": [0, 0, 1], "angle": 360},
                   "elements": 32, "section": {"radius": R}, "material": {"E": E, "nu": 0.3}}],
        "node_sets": {"all": {"beam": "ring", "at": "all"}, "r0": {"beam": "ring", "at": "start"},
                      "r1": {"beam": "ring", "at": "end"},
                      "q": {"beam": "ring", "at": {"near": [0, 1, 5]}}},
        # In-plane rigid motions are held by the tangential (local x) DOF of two nodes 90° apart.
        "boundary": [{"set": "all", "fix": ["z"]},
                     {"set": "r0", "fix": ["x"], "frame": "local"},
                     {"set": "q", "fix": ["x"], "frame": "local"}],
        "couplings": [{"type": "positional", "between": ["r0", "r1"], "penalty": 1.0e6}],
        "contact": {"beam_to_surface": {"surface": "tube", "penalty": eps}},
        "surfaces": {"tube": tube(1.1, r1)},
        "solver": {"steps": 4},
        "output": {"dir": out, "vtu": False,
                   "monitors": [{"name": "q", "set": "q", "quantity": "position"}]},
    }


def test_ring_in_a_shrinking_tube(tmp_path):
    """A closed ring (ends coupled) of radius ρ0 = 1 contracts uniformly. With the hoop force
    N = EA (ρ/ρ0 − 1) and the contact force per reference length q = ε_C (ρ + R − r_i),
    equilibrium N = −q ρ0 gives ρ = (EA − ε_C ρ0 (R − r_i)) / (EA/ρ0 + ε_C ρ0)."""
    E, eps, r1 = E_RING, EPS_RING, R1_RING
    EA = E * math.pi * R**2
    path = write_scene(tmp_path, ring_scene())
    assert run_inprocess("run", path) == 0
    rho = (EA - eps * 1.0 * (R - r1)) / (EA / 1.0 + eps * 1.0)
    last = read_monitors(tmp_path / "out")[-1]
    assert last["q.y"] == pytest.approx(rho, rel=1e-4)
    assert abs(last["q.x"]) < 1e-9
    info = read_run(tmp_path / "out")
    total = eps * (rho + R - r1) * 2 * math.pi * 1.0  # q_ref times the reference length
    assert info["surface"]["surface_total_radial_force"] == pytest.approx(total, rel=5e-3)
    # The smallest Gauss-point gap is an extreme over the ring; the joint (positions coupled,
    # rotations not) perturbs it locally.
    assert info["surface"]["surface_min_gap"] == pytest.approx(r1 - rho - R, rel=1e-2)


def test_motion_error_is_bad_input(tmp_path, capsys):
    scene = {
        "beams": [{"name": "bar", "curve": {"type": "line", "start": [1, 0, 1], "end": [1, 0, 2]},
                   "elements": 2, "section": {"radius": R}, "material": {"E": 1.0e4, "nu": 0.3}}],
        "contact": {"beam_to_surface": {"surface": "tube", "penalty": EPS_C}},
        "surfaces": {"tube": {**tube(2.25, 1.0, length=34.0), "motion": {
            "type": "stepwise", "segments": [{"center": 2.83, "radius": 1.0}, {"center": 8.5, "radius": 1.25}],
            "transition": 1.0625, "plateau": 1.0}}},
        "output": {"dir": "out"},
    }
    assert run_inprocess("check", write_scene(tmp_path, scene)) == 2
    assert "surfaces.tube.motion" in capsys.readouterr().err


def test_ring_and_held_bar_one_vs_two_ranks(tmp_path):
    scene = ring_scene(out=str(tmp_path / "o1"))
    scene["beams"].append({"name": "bar", "curve": {"type": "line", "start": [0.95, 0, 1],
                                                    "end": [0.95, 0, 3]},
                           "elements": 4, "section": {"radius": R},
                           "material": {"E": 1.0e4, "nu": 0.3}})
    scene["node_sets"]["bar"] = {"beam": "bar", "at": "all"}
    scene["boundary"].append({"set": "bar", "fix": "all"})
    scene["output"]["monitors"].append({"name": "fbar", "set": "bar", "quantity": "contact_force"})
    path = write_scene(tmp_path, scene)
    assert run_inprocess("run", path) == 0
    r = run_cli(["run", path, "--out", str(tmp_path / "o2")], ranks=2)
    assert r.returncode == 0, r.stderr
    assert_same_monitors(tmp_path / "o1", tmp_path / "o2",
                         keys=("q.x", "q.y", "q.z", "fbar.x", "fbar.y", "fbar.z"))
    assert -read_monitors(tmp_path / "o1")[-1]["fbar.x"] == pytest.approx(EPS_RING * 0.05 * 2.0, rel=1e-9)  # held bar: ε δ L
