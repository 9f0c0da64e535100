"""15 µm wires with 300 elements per wire.

A cantilever of a 15 µm wire (r_w = 7.5 µm, E = 2e5 MPa, L = 2 mm, 300 elements, 3609 DOFs)
under a dead tip load with PL²/EI = 2, against the elastica (tests/references/elastica.py,
Mattiasson 1981: δ/L = 0.49346). The tip load is P = 2.5e-4 N while EA = 35 N: the residual
cannot drop below the round-off of N = EA Γ, and the convergence test's round-off floor
(docs/solver.md) has to accept that plateau instead of cutting the increment forever.
"""
import math

import pytest

from tests.conftest import read_monitors, run_cli, run_inprocess, write_scene
from tests.hard._outcome import assert_converged_or_clean_stop
from tests.references.elastica import MATTIASSON_1981, cantilever_tip_load

R_W, L, E, N, K = 0.0075, 2.0, 2.0e5, 300, 2.0
EI = E * math.pi * R_W**4 / 4.0
P = K * EI / L**2


def scene(origin=0.0, atol=None, mirrored=False, out="out"):
    wire = lambda name, sign: {"name": name, "curve": {"type": "line", "start": [origin, 0, 0],
                                                       "end": [origin + sign * L, 0, 0]},
                               "elements": N, "section": {"radius": R_W},
                               "material": {"E": E, "nu": 0.3}}
    wires = [("w", 1.0)] + ([("m", -1.0)] if mirrored else [])
    s = {"beams": [wire(name, sign) for name, sign in wires],
         "node_sets": {}, "boundary": [], "loads": [],
         "solver": {"steps": 2, "max_cuts": 2},
         "output": {"dir": out, "vtu": False, "monitors": []}}
    for name, _ in wires:
        s["node_sets"][f"{name}_root"] = {"beam": name, "at": "start"}
        s["node_sets"][f"{name}_tip"] = {"beam": name, "at": "end"}
        s["boundary"].append({"set": f"{name}_root", "fix": "all"})
        s["loads"].append({"set": f"{name}_tip", "force": [0.0, -P, 0.0]})
        s["output"]["monitors"].append({"name": name, "set": f"{name}_tip", "quantity": "displacement"})
    if atol is not None:
        s["solver"]["atol"] = atol
    return s


def assert_elastica(out_dir, names=("w",)):
    ref = cantilever_tip_load(K)
    assert ref.deflection == pytest.approx(MATTIASSON_1981[K][0], abs=1e-5)
    last = read_monitors(out_dir)[-1]
    assert last["load_factor"] == 1.0
    for name in names:
        assert -last[f"{name}.y"] / L == pytest.approx(ref.deflection, rel=1e-4)
        assert abs(last[f"{name}.x"]) / L == pytest.approx(ref.shortening, rel=1e-3)


def run(tmp_path, **kw):
    code = run_inprocess("run", write_scene(tmp_path, scene(**kw)))
    assert_converged_or_clean_stop(code, tmp_path / "out")
    return code


def test_thin_wire_cantilever_matches_the_elastica(tmp_path):
    assert run(tmp_path) == 0
    assert_elastica(tmp_path / "out")


def test_thin_wire_converges_on_the_round_off_floor_alone(tmp_path):
    assert run(tmp_path, atol=0.0) == 0
    assert_elastica(tmp_path / "out")


def test_thin_wire_away_from_the_origin(tmp_path):
    assert run(tmp_path, origin=10.0) == 0
    assert_elastica(tmp_path / "out")


def test_thin_wires_two_ranks(tmp_path):
    """Two mirrored thin cantilevers, one per rank, through the CLI."""
    out = tmp_path / "o2"
    r = run_cli(["run", write_scene(tmp_path, scene(mirrored=True, out=str(out)))], ranks=2)
    assert_converged_or_clean_stop(r.returncode, out, r.stderr)
    assert r.returncode == 0, r.stderr
    assert_elastica(out, names=("w", "m"))
