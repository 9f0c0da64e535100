"""Pitch angle, crossings, inter-wire distance and metal coverage of the reference braid
against the paper's parametric geometry (closed forms and quadrature), and ``fdpetsc post``
on a run without tube or contact."""
import csv
import json
import math

import numpy as np
import pytest
from scipy.integrate import quad

from fdpetsc.post.coverage import metal_coverage, porosity
from fdpetsc.post.crossings import step_spacing
from fdpetsc.post.pitch import pitch_angles
from fdpetsc.post.results import Results
from tests.conftest import run_inprocess, write_scene

N_W, R_FD, L_FD, BETA_DEG = 6, 2.0, 6.0, 60.0
BETA = math.radians(BETA_DEG)
L_H = L_FD / math.cos(BETA)
D_SIGMA = math.pi * R_FD / (N_W * math.sin(BETA))  # helical arc length between crossings


def braid_scene(amplitude, wire_radius, elements, overlap=0.0):
    return {"braid": {"wires_per_family": N_W, "radius": R_FD, "length": L_FD,
                      "pitch_angle": BETA_DEG, "wire_radius": wire_radius,
                      "interweave": {"amplitude": amplitude, "every": 1,
                                     "allowed_overlap": overlap},
                      "elements_per_wire": elements, "material": {"E": 200000, "G": 80000}},
            "output": {"dir": "out", "vtu": False}}


def reference(tmp_path, amplitude=0.1, wire_radius=0.05, elements=96, overlap=0.0):
    tmp_path.mkdir(exist_ok=True)
    path = write_scene(tmp_path, braid_scene(amplitude, wire_radius, elements, overlap))
    assert run_inprocess("geometry", path) == 0
    res = Results(str(tmp_path / "out"))
    _, fields = next(res.steps(("positions", "tangents")))
    return res, fields


def wire_derivative(sigma, s, amplitude):
    """dx/dσ of the paper's wire (s, k) in cylindrical components (r, θ, z)."""
    L_c = 2 * math.pi * R_FD / (N_W * math.sin(BETA))
    phase = 2 * math.pi * sigma / L_c + math.pi / 4
    r_h = R_FD + s * amplitude * math.sin(phase)
    return np.array([s * amplitude * 2 * math.pi / L_c * math.cos(phase),
                     -s * r_h * math.sin(BETA) / R_FD, math.cos(BETA)])


def test_pitch_angle_of_the_reference_braid(tmp_path):
    A_p = 0.1
    res, f = reference(tmp_path, A_p, elements=24)
    nodes = res.braid_end_nodes()
    beta = pitch_angles(f["tangents"][nodes], np.array([0.0, 0.0, 1.0]))
    # Node by node: the angle of the paper's wire tangent (z = σ cos β_fd on every wire).
    sigma = f["positions"][nodes, 2] / math.cos(BETA)
    fam = res.wire_family[res.node_wire[nodes]]
    d = np.array([wire_derivative(q, s, A_p) for q, s in zip(sigma, fam)])
    expected = np.degrees(np.arccos(d[:, 2] / np.linalg.norm(d, axis=1)))
    assert np.abs(beta - expected).max() < 1e-9
    # A nearly flat interweave: the scene's pitch angle, up to the radius modulation
    # tan β = (r_h / r_fd) tan β_fd, i.e. |Δβ| ≤ sin β cos β A_p / r_fd, which cancels on average.
    A_p = 0.002
    res, f = reference(tmp_path / "flat", amplitude=A_p, wire_radius=0.001, elements=24)
    beta = pitch_angles(f["tangents"][res.braid_end_nodes()], np.array([0.0, 0.0, 1.0]))
    bound = np.degrees(np.sin(BETA) * np.cos(BETA) * A_p / R_FD)
    assert np.abs(beta - BETA_DEG).max() < 1.01 * bound
    assert beta.mean() == pytest.approx(BETA_DEG, abs=1e-3)


def crossing_errors(res, f):
    """Axial and circumferential distance (mm) of the crossings found from the closed form:
    wire (+1, k) meets (−1, m) at σ_j = j Δσ with m ≡ j − k (mod n_w), azimuth θ_+(σ_j)."""
    c, _ = step_spacing(res, f)
    assert np.all(res.wire_family[c["wire_a"]] == 1)
    assert np.all(res.wire_family[c["wire_b"]] == -1)
    k, m = c["wire_a"], c["wire_b"] - N_W
    j = np.round(c["X"] / (D_SIGMA * math.cos(BETA))).astype(int)
    assert np.all((j - k - m) % N_W == 0)
    # Every wire has the crossings j = 0 … floor(l_h / Δσ), each pair of (j, k) once.
    per_wire = int(math.floor(L_H / D_SIGMA)) + 1
    assert np.all(np.bincount(np.r_[c["wire_a"], c["wire_b"]]) == per_wire)
    assert len(set(zip(j, k))) == j.size
    theta = 2 * math.pi * k / N_W - j * D_SIGMA * math.sin(BETA) / R_FD
    return (np.abs(c["X"] - j * D_SIGMA * math.cos(BETA)).max(),
            R_FD * np.abs(np.angle(np.exp(1j * (c["theta"] - theta)))).max())


def test_crossings_of_the_reference_braid_match_the_helix_geometry(tmp_path):
    coarse = crossing_errors(*reference(tmp_path / "24", elements=24))
    fine = crossing_errors(*reference(tmp_path / "48", elements=48))
    assert coarse[0] < 1e-4 and coarse[1] < 5e-4
    # What is left is the Hermite discretization of the wires (4th order), not the search.
    assert fine[0] < coarse[0] / 8 and fine[1] < coarse[1] / 8


def test_inter_wire_distance_against_the_arc_length_of_the_helix(tmp_path):
    A_p = 0.1
    res, f = reference(tmp_path, A_p, elements=96)
    _, w = step_spacing(res, f)
    for wire in (0, 3, N_W, 2 * N_W - 1):
        s = res.wire_family[wire]
        mine = w["w"][w["wire"] == wire]
        exact = [quad(lambda q: np.linalg.norm(wire_derivative(q, s, A_p)), j * D_SIGMA,
                      (j + 1) * D_SIGMA, epsabs=1e-13, epsrel=1e-13)[0]
                 for j in range(mine.size)]
        assert mine.size == int(math.floor(L_H / D_SIGMA))
        # Left: the Hermite discretization of the undulating wire (96 elements: 6e-6).
        assert np.abs(mine / exact - 1).max() < 3e-5
    # A nearly flat interweave: w → Δσ = π r_fd / (n_w sin β_fd); the radius modulation
    # changes each interval to first order by at most sin²β A_p / r_fd, alternately ±.
    A_p = 0.005
    res, f = reference(tmp_path / "flat", amplitude=A_p, wire_radius=0.003, elements=24)
    _, w = step_spacing(res, f)
    assert np.abs(w["w"] / D_SIGMA - 1).max() < math.sin(BETA) ** 2 * A_p / R_FD
    assert w["w"].mean() == pytest.approx(D_SIGMA, rel=1e-4)


def test_post_of_a_braid_without_tube_or_contact(tmp_path, capsys):
    """MCR of the reference braid against the paper's formula by hand:
    2 r_w / (w sin 2β) = n_w r_w / (π r_fd cos β) with w = π r_fd / (n_w sin β)."""
    r_w, A_p = 0.05, 0.01  # a flat interweave (overlapping crossings allowed for it)
    res, f = reference(tmp_path, A_p, r_w, elements=24, overlap=0.09)
    from fdpetsc.cli import main

    out = tmp_path / "out"
    assert main(["post", str(out)]) == 0
    said = capsys.readouterr().out
    assert "skipped    pressure: no beam-to-surface contact" in said
    post = json.loads((out / "post.json").read_text())
    a = N_W * r_w / (math.pi * R_FD * math.cos(BETA))
    by_hand = 100 * (1 - (1 - a) ** 2)
    assert post["coverage"]["MCR_initial"] == pytest.approx(by_hand, rel=2e-4)
    assert post["pitch"]["beta_mean_initial_deg"] == pytest.approx(BETA_DEG, abs=0.01)
    assert post["spacing"]["w_reference"] == pytest.approx(D_SIGMA, rel=1e-12)
    assert set(post["skipped"]) == {"pressure", "coverage_segments"}
    for name in ("pitch", "spacing", "coverage"):
        assert (out / f"{name}.png").stat().st_size > 10_000
    with open(out / "coverage.csv") as fh:
        rows = list(csv.DictReader(fh))
    mcr = np.array([float(r["MCR"]) for r in rows])
    assert len(rows) >= 3 and np.all(np.abs(mcr - by_hand) < 0.01 * by_hand)
    # The bins apply the formula to their own means.
    r0 = rows[len(rows) // 2]
    assert float(r0["MCR"]) == pytest.approx(
        float(metal_coverage(porosity(r_w, float(r0["w_mean"]), float(r0["beta_mean"])))),
        rel=1e-9)


def test_porosity_formula_and_full_coverage():
    # φ = (1 − 2 r_w / (w sin 2β))², the paper's PED: r_w = 15 µm, w = 0.2959 mm, β = 68.8°
    # gives the MCR ≈ 27 % it reports for α = 137.6°.
    assert float(metal_coverage(porosity(0.015, 0.2959, 68.8))) == pytest.approx(
        100 * (1 - (1 - 0.03 / (0.2959 * math.sin(math.radians(137.6)))) ** 2), rel=1e-12)
    assert 27.0 < float(metal_coverage(porosity(0.015, 0.2959, 68.8))) < 28.5
    # Wires wider than the cell: fully covered, not a growing square.
    assert float(porosity(0.2, 0.3, 45.0)) == 0.0
    assert np.isnan(porosity(0.01, np.nan, 45.0))


def test_crossings_of_two_sampled_helices_and_a_folded_wire():
    """Two helices of opposite sense on the unit cylinder, θ = ±X tan β: they meet where
    2 X tan β ≡ 0 (mod 2π), at X_k = k π / tan β; a wire whose X turns back is refused."""
    from fdpetsc.post.crossings import FoldedWire, find_crossings

    tb = math.tan(math.radians(70.0))
    X = np.linspace(0.0, 5.0, 777)
    helices = [np.c_[np.cos(s * X * tb), np.sin(s * X * tb), X] for s in (1, -1)]
    arc = X / math.cos(math.radians(70.0))
    points = np.concatenate(helices)
    axis = (np.zeros(3), np.array([0.0, 0.0, 1.0]))
    c = find_crossings(points, np.r_[arc, arc], np.array([0, 777, 1554]), [1, -1], *axis)
    expected = np.arange(0, 5.0 * tb / math.pi + 1e-12) * math.pi / tb
    assert c["X"] == pytest.approx(expected, abs=1e-12)
    assert c["s_a"] == pytest.approx(expected / math.cos(math.radians(70.0)), abs=1e-12)
    folded = points.copy()
    folded[100:110, 2] = folded[100, 2]
    with pytest.raises(FoldedWire):
        find_crossings(folded, np.r_[arc, arc], np.array([0, 777, 1554]), [1, -1], *axis)
