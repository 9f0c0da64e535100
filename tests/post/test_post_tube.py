"""Post-processing of structures in a tube: average radial pressure against diameter (a ring
against its closed form and the tube's own summary; a compressed braid beside Jedwab &
Clerc), crossings against the contact pairs of beam-to-beam contact, and the coverage of the
segments of a stepwise tube."""
import csv
import json
import math

import h5py
import numpy as np
import pytest

from fdpetsc.post.coverage import segment_plateaus
from fdpetsc.post.crossings import step_spacing
from fdpetsc.post.jedwab_clerc import JedwabClercStent
from fdpetsc.post.results import Results
from fdpetsc.surface.tube import TubeContact
from tests.conftest import read_run, run_inprocess, write_scene
from tests.surface import test_end_treatment, test_tube_term


def run_and_post(tmp_path, scene):
    path = write_scene(tmp_path, scene)
    assert run_inprocess("run", path) == 0
    from fdpetsc.cli import main

    out = tmp_path / "out"
    assert main(["post", str(out)]) == 0
    return out, json.loads((out / "post.json").read_text())


def read_csv(path):
    with open(path) as f:
        return [{k: (float(v) if k != "wire" else v) for k, v in r.items()}
                for r in csv.DictReader(f)]


def test_pressure_of_a_ring_in_a_shrinking_tube(tmp_path):
    """Ring ρ0 = 1 in a tube 1.1 → 0.95 (length 10): ρ = (EA − ε ρ0 (R − r_i)) / (EA/ρ0 + ε ρ0),
    total radial force ε (ρ + R − r_i) 2π ρ0, pressure that over 2π r_i l."""
    out, summary = run_and_post(tmp_path, test_tube_term.ring_scene())
    E, eps, r1, R = (test_tube_term.E_RING, test_tube_term.EPS_RING, test_tube_term.R1_RING,
                     test_tube_term.R)
    EA = E * math.pi * R**2
    rho = (EA - eps * (R - r1)) / (EA + eps)
    rows = read_csv(out / "pressure.csv")
    last = rows[-1]
    total = eps * (rho + R - r1) * 2 * math.pi
    assert last["load_factor"] == 1.0
    assert last["diameter"] == pytest.approx(2 * rho, rel=1e-4)
    assert last["tube_inner_diameter"] == pytest.approx(2 * r1, rel=1e-9)
    assert last["total_radial_force"] == pytest.approx(total, rel=5e-3)
    assert last["pressure"] == pytest.approx(total / (2 * math.pi * r1 * 10.0), rel=5e-3)
    assert last["pressure_mmHg"] == pytest.approx(last["pressure"] / 133.322387415e-6, rel=1e-9)
    assert "pressure_jedwab_clerc" not in last  # no braid, no model
    # Every step against the tube's own summary of the stored contact forces.
    run = read_run(out)["surfaces"]["tube"]
    tube = TubeContact(run["axis"]["start"], run["axis"]["direction"], run["length"],
                       run["inner_radius"], run["motion"])
    with h5py.File(out / "results.h5") as h5:
        for row in rows:
            g = h5["steps"][f"{int(row['step']):06d}"]
            ref = tube.radial_force_summary(g["contact_force"][()], g["positions"][()],
                                            row["load_factor"])
            assert row["pressure"] == pytest.approx(ref["pressure"], rel=1e-9)
    assert summary["pressure"]["pressure_final"] == pytest.approx(last["pressure"], rel=1e-9)
    assert "coverage_segments" not in summary.get("coverage", {})


def test_compressed_braid_pressure_and_crossings_at_the_contact_pairs(tmp_path):
    out, summary = run_and_post(tmp_path, test_end_treatment.scene(1.97))
    rows = read_csv(out / "pressure.csv")
    res = Results(str(out))
    b = read_run(out)["braid"]
    model = JedwabClercStent.from_length(6, b["turns"], 4.0, 6.0, 0.1, 200000, 80000)
    ends = res.braid_end_nodes()
    with h5py.File(out / "results.h5") as h5:
        for row in rows:
            g = h5["steps"][f"{int(row['step']):06d}"]
            assert row["pressure"] == pytest.approx(g.attrs["surface_pressure"], rel=1e-9)
            d = 2 * np.hypot(*g["positions"][ends, :2].T).mean()
            assert row["diameter"] == pytest.approx(d, rel=1e-9)
            assert row["pressure_jedwab_clerc"] == pytest.approx(model.radial_pressure(d), rel=1e-9)
        last = h5["steps"][sorted(h5["steps"])[-1]]
        fields = {k: last[k][()] for k in ("positions", "tangents")}
        pairs = last["contact_pairs"][()]
    assert rows[-1]["pressure"] > 0
    # The contact pairs of opposite wires sit at the braid's crossings: their closest-point
    # midpoints against the crossings found from the centerlines.
    c, _ = step_spacing(res, fields)
    mid = 0.5 * (pairs[:, 6:9] + pairs[:, 9:12])
    wire_of = res.elem_wire[pairs[:, :2].astype(int)]
    assert np.all(res.wire_family[wire_of[:, 0]] * res.wire_family[wire_of[:, 1]] < 0)
    # Distance in (z, r_fd × azimuth) of each pair's midpoint from every crossing (the tube's
    # X starts at z = −1).
    dz = mid[:, 2, None] - (c["X"][None] - 1.0)
    dth = np.angle(np.exp(1j * (np.arctan2(mid[:, 1], mid[:, 0])[:, None] - c["theta"][None])))
    dist = np.hypot(dz, 2.0 * dth)
    nearest = dist.argmin(axis=1)
    w0 = math.pi * 2.0 / (6 * math.sin(math.radians(60)))
    assert dist.min(axis=1).max() < 0.02 * w0
    # … and the crossing found is the one of the pair's two wires.
    pair_wires = np.sort(wire_of, axis=1)
    assert np.all(pair_wires[:, 0] == c["wire_a"][nearest])
    assert np.all(pair_wires[:, 1] == c["wire_b"][nearest])
    # Every crossing away from the coupled wire ends has its contact pair.
    interior = np.flatnonzero(np.abs(c["X"] - c["X"].min()) > 1e-6)
    assert np.all(np.isin(interior, nearest))
    assert summary["spacing"]["crossings_final"] == c["X"].size


# The paper's table: the centres of six equal segments of 34/6 mm (2.83, 8.50, … 31.17).
PAPER_SEGMENTS = [{"center": 34 / 6 * (i + 0.5), "radius": r}
                  for i, r in enumerate((1.0, 1.25, 1.5, 1.75, 2.0, 2.25))]


def test_segment_plateaus_of_the_paper_table():
    """docs/surface.md: with the paper's segments, ΔX_trans = 1.0625 and l_MC = 34 the
    interior plateaus are 4.604 mm and the end plateaus 5.135 mm long (mean ΔX_c = 4.78125)."""
    p = segment_plateaus({"segments": PAPER_SEGMENTS, "transition": 1.0625}, 34.0)
    widths = np.array([q["X_hi"] - q["X_lo"] for q in p])
    assert widths[[0, -1]] == pytest.approx(5.135, abs=1e-3)
    assert widths[1:-1] == pytest.approx(4.604, abs=1e-3)
    assert widths.sum() + 5 * 1.0625 == pytest.approx(34.0, rel=1e-12)
    assert widths.mean() == pytest.approx(4.78125, rel=1e-3)
    assert [q["radius"] for q in p] == [s["radius"] for s in PAPER_SEGMENTS]


def test_coverage_per_segment_of_a_stepwise_tube(tmp_path):
    """A flat-interwoven braid (no wire contact, crossings overlap) in a stepwise tube that
    does not reach it: run.json records the segments, the segment MCR is the reference
    braid's n_w r_w / (π r_fd cos β) formula, and r_i reaches the targets at λ = 1."""
    r_w, n_w, r_fd, beta = 0.05, 6, 2.0, math.radians(60)
    segments = [{"center": 2.0, "radius": 2.3}, {"center": 5.0, "radius": 2.2}]
    scene = {
        "braid": {"wires_per_family": n_w, "radius": r_fd, "length": 6.0, "pitch_angle": 60,
                  "wire_radius": r_w, "interweave": {"amplitude": 0.01, "allowed_overlap": 0.09},
                  "elements_per_wire": 24, "material": {"E": 200000, "G": 80000}},
        "node_sets": {"front": {"braid": "ends_start"}},
        "boundary": [{"set": "front", "fix": "all"}],
        "contact": {"beam_to_surface": {"surface": "tube", "penalty": 100}},
        "surfaces": {"tube": {"type": "tube",
                              "axis": {"start": [0, 0, -0.5], "direction": [0, 0, 1]},
                              "length": 7.0, "inner_radius": 2.4, "thickness": 0.1,
                              "motion": {"type": "stepwise", "segments": segments,
                                         "transition": 1.0}}},
        "solver": {"steps": 1},
        "output": {"dir": "out", "vtu": False},
    }
    out, summary = run_and_post(tmp_path, scene)
    tube = read_run(out)["surfaces"]["tube"]
    assert tube["beam_to_surface"] and tube["axis"]["start"] == [0, 0, -0.5]
    assert tube["motion"]["type"] == "stepwise" and tube["motion"]["segments"] == segments
    assert tube["motion"]["transition"] == 1.0 and tube["motion"]["k_t"] == 20.0
    rows = read_csv(out / "coverage_segments.csv")
    assert [(r["step"], r["segment"]) for r in rows] == [(0, 1), (0, 2), (1, 1), (1, 2)]
    a = n_w * r_w / (math.pi * r_fd * math.cos(beta))
    by_hand = 100 * (1 - (1 - a) ** 2)
    for r in rows:
        # Plateaus in the tube's X: [0, 3.5 − 0.5] and [3.5 + 0.5, 7].
        assert (r["X_lo"], r["X_hi"]) == ((0.0, 3.0) if r["segment"] == 1 else (4.0, 7.0))
        target = segments[int(r["segment"]) - 1]["radius"]
        assert r["inner_radius"] == pytest.approx(2.4 if r["step"] == 0 else target, rel=1e-9)
        assert r["MCR"] == pytest.approx(by_hand, rel=1e-3)
        assert r["braid_radius"] == pytest.approx(r_fd, rel=1e-3)
    seg = summary["coverage"]["segments"]
    assert [s["segment"] for s in seg] == [1, 2]
    assert seg[1]["MCR_final"] == pytest.approx(rows[-1]["MCR"], rel=1e-9)
    assert seg[0]["MCR_initial"] == pytest.approx(rows[0]["MCR"], rel=1e-9)
    assert (out / "coverage.png").stat().st_size > 10_000
    # The study/sweep quantity reads the same per-segment MCR at the last step.
    from fdpetsc.quantities import QUANTITIES
    from fdpetsc.scene import load_scene

    qoi = QUANTITIES["segment_mcr"]
    assert qoi.read(str(out), segments=[2, 1]) == pytest.approx([by_hand, by_hand], rel=1e-3)
    assert qoi.components(segments=[2, 1]) == ("segment_2", "segment_1")
    parsed = load_scene(str(tmp_path / "scene.yaml"))
    qoi.check(parsed, segments=[1, 2])
    for bad in ([3], [], [1.5], "1"):
        with pytest.raises(ValueError, match="segments must list segment numbers 1 … 2"):
            qoi.check(parsed, segments=bad)
