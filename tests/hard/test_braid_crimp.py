"""A small braid compressed to 25 % of its diameter in a rigid tube.

2 × 4 wires (r_fd = 1 mm, β = 60°, one turn, r_w = 0.05 mm, A_p = 2 r_w: with A_p = r_w the
coarse reference wires interpenetrate and the geometry check rejects them), 8 elements per
wire, the paper's end treatment (docs/surface.md: front ends radial only, coinciding wire ends
coupled), wire-to-wire and wire-to-tube contact. The tube's inner radius goes from 1.2 mm to
25 % of the braid's outer radius r_fd + A_p + r_w, uniformly or by a crimp front.

Whatever λ the run reaches, at every converged step: everything finite, results.h5
``contact_min_gap`` ≥ −0.1 r_w, and no wire has passed through another. The last is checked
independently of the contact code: every reference crossing of two wires is followed from
step to step on densely sampled Hermite centerlines, and the side of one wire relative to the
other (the sign of the separation along the previous step's direction) must not change, nor
may the centerlines come closer than 2 r_w − 0.1 r_w. The run reaches λ = 1 or stops cleanly
(exit 1, run.json message) — the coarse braid buckles inward once the tube touches it
(docs/surface.md, "Observed: inward buckling").
"""
import math
import re

import numpy as np
import pytest

from fdpetsc.beam._hermite import shape
from tests.conftest import end_treatment_scene, run_cli, run_inprocess, write_scene
from tests.hard._outcome import assert_converged_or_clean_stop, read_steps, reference

R_W, R_FD, A_P, BETA = 0.05, 1.0, 0.1, 60.0
LENGTH = round(2 * math.pi * R_FD / math.tan(math.radians(BETA)), 4)  # one turn
FINAL_RADIUS = 0.25 * (R_FD + A_P + R_W)
SAMPLES = 32  # per element: the sampled crossing distance is then within 0.01 r_w


def scene(motion):
    moves = {"uniform": {"type": "uniform", "final_inner_radius": FINAL_RADIUS},
             "crimp_front": {"type": "crimp_front", "final_inner_radius": FINAL_RADIUS,
                             "front_width": 0.5}}
    braid = {"wires_per_family": 4, "radius": R_FD, "length": LENGTH, "pitch_angle": BETA,
             "wire_radius": R_W, "interweave": {"amplitude": A_P, "every": 1},
             "elements_per_wire": 8, "material": {"E": 200000, "G": 80000}}
    # A stall ends after a few cuts instead of twenty.
    return end_treatment_scene(braid, 12, 1.2, moves[motion],
                               solver={"steps": 10, "min_step": 5e-3},
                               output={"dir": "out", "vtu": False})


def centerlines(step, elements, l_e, element_wire, n_wires):
    """(n_wires, SAMPLES n_e + 1, 3) samples of every wire's current Hermite centerline."""
    xi = np.linspace(-1.0, 1.0, SAMPLES + 1)[:-1]
    weights = np.array([shape(x, 2.0)[0] for x in xi])  # tangent weights per unit l_e/2
    x, t = step["positions"], step["tangents"]
    h = 0.5 * l_e[:, None, None]
    pts = (weights[None, :, 0, None] * x[elements[:, 0]][:, None]
           + weights[None, :, 1, None] * h * t[elements[:, 0]][:, None]
           + weights[None, :, 2, None] * x[elements[:, 1]][:, None]
           + weights[None, :, 3, None] * h * t[elements[:, 1]][:, None])
    out = []
    for w in range(n_wires):
        mine = np.flatnonzero(element_wire == w)
        out.append(np.vstack([pts[mine].reshape(-1, 3), x[elements[mine[-1], 1]]]))
    return np.array(out)


def crossing_history(out_dir):
    """Per step and reference crossing: (signed separation along the last direction, distance)."""
    elements = reference(out_dir, "elements")
    l_e = reference(out_dir, "element_length")
    family = reference(out_dir, "wire_family")
    element_wire = reference(out_dir, "node_wire")[elements[:, 0]]
    steps = read_steps(out_dir)
    lines = [centerlines(s, elements, l_e, element_wire, family.size) for s in steps]
    plus, minus = np.flatnonzero(family == 1), np.flatnonzero(family == -1)
    # Reference crossings: local minima of the sample distance below 3 r_w.
    crossings = []
    for i in plus:
        for j in minus:
            d = np.linalg.norm(lines[0][i][:, None] - lines[0][j][None], axis=2)
            for a, b in zip(*np.nonzero(d < 3 * R_W)):
                lo_a, lo_b = max(a - SAMPLES, 0), max(b - SAMPLES, 0)
                if d[a, b] == d[lo_a:a + SAMPLES + 1, lo_b:b + SAMPLES + 1].min():
                    crossings.append([i, j, a, b, lines[0][i][a] - lines[0][j][b]])
    # 28 crossings inside the braid, 8 where the coupled wire ends meet.
    assert len(crossings) == 36
    history = []
    for pts in lines:
        row = []
        for c in crossings:
            i, j, a, b, direction = c
            lo_a, lo_b = max(a - 2 * SAMPLES, 0), max(b - 2 * SAMPLES, 0)
            d = np.linalg.norm(pts[i][lo_a:a + 2 * SAMPLES + 1, None]
                               - pts[j][None, lo_b:b + 2 * SAMPLES + 1], axis=2)
            da, db = np.unravel_index(np.argmin(d), d.shape)
            c[2], c[3] = lo_a + da, lo_b + db
            sep = pts[i][c[2]] - pts[j][c[3]]
            row.append((sep @ direction / np.linalg.norm(direction), np.linalg.norm(sep)))
            c[4] = sep
        history.append(row)
    return np.array(history)  # (steps, crossings, 2)


@pytest.mark.parametrize("motion", ["uniform", "crimp_front"])
def test_braid_crimped_to_a_quarter_of_its_diameter(tmp_path, motion):
    code = run_inprocess("run", write_scene(tmp_path, scene(motion)))
    run = assert_converged_or_clean_stop(code, tmp_path / "out")
    steps = read_steps(tmp_path / "out")
    gaps = [s["attrs"]["contact_min_gap"] for s in steps[1:]]
    assert all(not g < -0.1 * R_W for g in gaps), gaps  # NaN: no pair with a closest point
    history = crossing_history(tmp_path / "out")
    assert (history[:, :, 0] > 0).all()  # nobody changed sides
    assert history[:, :, 1].min() >= 2 * R_W - 0.1 * R_W, history[:, :, 1].min()
    # The sampled crossings see what the geometry check (fdpetsc/geometry/clearance.py) saw.
    clearance = float(re.search(r"clearance (-?[0-9.]+) mm", run["checks"]["clearance"]).group(1))
    assert history[0, :, 1].min() == pytest.approx(2 * R_W + clearance, abs=0.01 * R_W)
    assert run["mallocs"] == 0


def test_braid_crimp_front_two_ranks(tmp_path):
    """Four wires per rank through the CLI: the same steps as on one rank, no crossings."""
    path = write_scene(tmp_path, scene("crimp_front"))
    assert run_inprocess("run", path, tmp_path / "o1") in (0, 1)
    r = run_cli(["run", path, "--out", str(tmp_path / "o2")], ranks=2)
    run = assert_converged_or_clean_stop(r.returncode, tmp_path / "o2", r.stderr)
    assert run["ranks"] == 2
    one, two = read_steps(tmp_path / "o1"), read_steps(tmp_path / "o2")
    assert [s["attrs"]["load_factor"] for s in two] == [s["attrs"]["load_factor"] for s in one]
    assert np.abs(two[-1]["positions"] - one[-1]["positions"]).max() < 1e-8
    history = crossing_history(tmp_path / "o2")
    assert (history[:, :, 0] > 0).all()
    assert history[:, :, 1].min() >= 2 * R_W - 0.1 * R_W
