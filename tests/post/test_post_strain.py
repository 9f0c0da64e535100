"""Strain screening ε_max ≈ |Γ1| + R √(K2² + K3²) recomputed by post from results.h5,
against beams whose strains are known in closed form; ``fdpetsc post`` of a run without a
braid, contact or tube."""
import csv
import json
import math

import pytest

from tests.beam.test_mechanics import R, cantilever
from tests.beam.test_prescribed_rotation import rotated_tip_scene
from tests.conftest import run_inprocess, write_scene

EA = 4.0 / R**2  # E = 1 / (π R⁴ / 4), A = π R²


def post(tmp_path, scene, capsys=None):
    path = write_scene(tmp_path, scene)
    assert run_inprocess("run", path) == 0
    from fdpetsc.cli import main

    if capsys is not None:
        capsys.readouterr()
    assert main(["post", str(tmp_path / "out")]) == 0
    with open(tmp_path / "out" / "strain.csv") as f:
        rows = list(csv.DictReader(f))
    return rows, json.loads((tmp_path / "out" / "post.json").read_text())


def test_beam_bent_into_an_arc(tmp_path):
    """Tip triad turned by θ, tip position free: an arc of curvature θ/L (L = 1), no axial
    force, so ε = R θ λ at every Gauss point of every element."""
    theta = 0.5 * math.pi
    rows, summary = post(tmp_path, rotated_tip_scene(theta, 2))
    for row in rows:
        lam = float(row["load_factor"])
        assert float(row["eps_bending"]) == pytest.approx(R * theta * lam, rel=1e-6, abs=1e-15)
        assert float(row["axial_max"]) < 1e-8 * R * theta
    s = summary["strain"]
    assert s["eps_max"] == pytest.approx(R * theta, rel=1e-6)
    assert s["step"] == len(rows) - 1 and s["load_factor"] == 1.0 and s["wire"] == "bar"


def test_bar_under_an_axial_force(tmp_path):
    """Dead axial tip force F on a straight bar: Γ1 = F / (EA) exactly, no bending."""
    F = 40.0
    scene = cantilever(4, steps=2)
    scene["loads"] = [{"set": "tip", "force": [F, 0.0, 0.0]}]
    rows, summary = post(tmp_path, scene)
    for row in rows:
        assert float(row["eps_axial"]) == pytest.approx(F * float(row["load_factor"]) / EA,
                                                        rel=1e-9, abs=1e-15)
        assert float(row["bending_max"]) < 1e-9 * F / EA
    assert summary["strain"]["eps_max"] == pytest.approx(F / EA, rel=1e-9)


def test_location_of_the_maximum_in_a_tip_loaded_cantilever(tmp_path, capsys):
    """Small tip load P: the bending moment P (L − s) peaks at the root, so ε_max sits in the
    first element at its first moment point ξ = −√(3/5), s = (l_e/2)(1 + ξ), with
    ε = R P (L − s) / EI (EI = 1). Also: post without braid, contact or tube."""
    P, n = 1.0e-3, 8
    rows, summary = post(tmp_path, cantilever(n, load=P, steps=1), capsys)
    s = summary["strain"]
    xi = -math.sqrt(0.6)
    s_g = 0.5 / n * (1 + xi)
    assert (s["element_in_wire"], s["element"], s["wire"]) == (0, 0, "bar")
    assert s["xi"] == pytest.approx(xi, rel=1e-12)
    assert s["eps_bending"] == pytest.approx(R * P * (1 - s_g), rel=1e-5)
    said = capsys.readouterr().out
    for name in ("braid", "pressure", "pitch", "spacing", "coverage"):
        assert f"skipped    {name}:" in said
        assert name in summary["skipped"] and name not in summary
    assert "wrote      " + str(tmp_path / "out" / "strain.png") in said
