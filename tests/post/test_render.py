"""Pictures of a run (fdpetsc/post/render.py): read the PNGs back and find the geometry in the
pixels, mapped to mm through each view's axis scaling, against the scene's dimensions and
closed forms."""
import math
import os
import time

import h5py
import numpy as np
import pytest
from matplotlib.colors import to_rgb
from matplotlib.image import imread

from fdpetsc.post import render
from tests.conftest import run_inprocess, write_scene

# A small braid: the wire centerlines lie at r_fd ± A_p from the z axis, from z = 0 to l_fd.
R_FD, L_FD, R_W, A_P = 2.0, 6.0, 0.08, 0.15
BRAID = {"braid": {"wires_per_family": 4, "radius": R_FD, "length": L_FD, "pitch_angle": 45,
                   "wire_radius": R_W, "interweave": {"amplitude": A_P, "every": 1},
                   "elements_per_wire": 16, "material": {"E": 200000, "G": 80000}},
         "output": {"dir": "out", "vtu": False}}

# A cantilever along z at x = X0, tip force F along x, inside a tube shrinking 2 → 1.5 that
# it never touches: w(z) = F z² (3L − z) / (6 E I).
X0, L_BAR, R_BAR, E_BAR, F_TIP, R_TUBE = 0.5, 5.0, 0.1, 1.0e4, 0.004, 1.5
BAR = {"beams": [{"name": "bar",
                  "curve": {"type": "line", "start": [X0, 0, 0], "end": [X0, 0, L_BAR]},
                  "elements": 8, "section": {"radius": R_BAR},
                  "material": {"E": E_BAR, "nu": 0.3}}],
       "node_sets": {"root": {"beam": "bar", "at": "start"}, "tip": {"beam": "bar", "at": "end"}},
       "boundary": [{"set": "root", "fix": "all"}],
       "loads": [{"set": "tip", "force": [F_TIP, 0, 0]}],
       "contact": {"beam_to_surface": {"surface": "tube", "penalty": 100.0}},
       "surfaces": {"tube": {"type": "tube", "axis": {"start": [0, 0, -1], "direction": [0, 0, 1]},
                             "length": 7.0, "inner_radius": 2.0, "thickness": 0.1,
                             "motion": {"type": "uniform", "final_inner_radius": R_TUBE}}},
       "solver": {"steps": 2},
       "output": {"dir": "out", "vtu": False}}


def deflection(z):
    inertia = math.pi * R_BAR**4 / 4
    return F_TIP * z**2 * (3 * L_BAR - z) / (6 * E_BAR * inertia)


class Picture:
    """A written PNG and the axis scaling of its views (image rows grow downwards)."""

    def __init__(self, out_dir, step):
        self.image = imread(os.path.join(out_dir, render.file_name(step)))[..., :3]
        self.fig, self.axes = render.figure(out_dir, step)

    def scale(self, view):
        """Pixels per mm of the view in x and in y."""
        p = self.axes[view].transData.transform([[0, 0], [1, 0], [0, 1]])
        return p[1, 0] - p[0, 0], p[2, 1] - p[0, 1]

    def pixel(self, view, xy):
        """(column, row) of the point xy (mm) of the view."""
        px = self.axes[view].transData.transform(np.atleast_2d(xy))
        return px[:, 0], self.image.shape[0] - px[:, 1]

    def mm(self, view, cols, rows):
        """The view's coordinates (mm) of pixel centres."""
        inv = self.axes[view].transData.inverted()
        return inv.transform(np.column_stack([cols + 0.5, self.image.shape[0] - rows - 0.5]))

    def where(self, view, color, tol=0.04):
        """(cols, rows) of the pixels of this colour inside the view's axes box."""
        mask = np.all(np.abs(self.image - np.array(to_rgb(color))) < tol, axis=2)
        box = self.axes[view].get_window_extent()
        rows, cols = np.nonzero(mask)
        up = self.image.shape[0] - rows
        inside = (cols > box.x0 + 1) & (cols < box.x1 - 2) & (up > box.y0 + 1) & (up < box.y1 - 2)
        return cols[inside], rows[inside]


@pytest.fixture(scope="module")
def braid_out(tmp_path_factory):
    d = tmp_path_factory.mktemp("braid")
    assert run_inprocess("geometry", write_scene(d, BRAID)) == 0
    return str(d / "out")


@pytest.fixture(scope="module")
def bar_out(tmp_path_factory):
    d = tmp_path_factory.mktemp("bar")
    assert run_inprocess("run", write_scene(d, BAR)) == 0
    return str(d / "out")


def test_braid_end_view_is_a_ring_of_both_families(braid_out):
    assert render.write(braid_out) == ["render_000000.png"]
    pic = Picture(braid_out, 0)
    w = round(render.FIGSIZE[0] * render.DPI)
    h = round(render.FIGSIZE[1] * render.DPI)
    assert pic.image.shape == (h, w, 3)
    for view in ("side", "end"):
        sx, sy = pic.scale(view)
        assert sx == pytest.approx(sy, rel=1e-12)  # equal aspect
    s = pic.scale("end")[0]
    for family in (1, -1):
        cols, rows = pic.where("end", render.FAMILY_COLORS[family])
        assert cols.size > 500, f"family {family} missing in the end view"
        xy = pic.mm("end", cols, rows)
        rho = np.hypot(xy[:, 0], xy[:, 1])
        # Inside the band of the wire surfaces, to a pixel and a half.
        assert rho.min() > R_FD - A_P - R_W - 1.5 / s
        assert rho.max() < R_FD + A_P + R_W + 1.5 / s
        # Each family (4 wires of 0.48 turns) goes all the way round.
        sectors = np.unique(np.floor(np.degrees(np.arctan2(xy[:, 1], xy[:, 0])) / 10))
        assert sectors.size == 36
    cols, rows = np.concatenate([pic.where("end", render.FAMILY_COLORS[f]) for f in (1, -1)],
                                axis=1)
    rho = np.hypot(*pic.mm("end", cols, rows).T)
    # The band's edges: the outermost and innermost wire surfaces, in pixels.
    assert rho.max() * s == pytest.approx((R_FD + A_P + R_W) * s, abs=2.0)
    assert rho.min() * s == pytest.approx((R_FD - A_P - R_W) * s, abs=2.0)
    assert not pic.where("end", render.FAMILY_COLORS[0])[0].size  # no generic beam


def test_braid_side_view_spans_the_braid(braid_out):
    render.write(braid_out)
    pic = Picture(braid_out, 0)
    s = pic.scale("side")[0]
    cols, rows = np.concatenate([pic.where("side", render.FAMILY_COLORS[f]) for f in (1, -1)],
                                axis=1)
    xz = pic.mm("side", cols, rows)
    # Axial: from z = 0 to l_fd, plus the round caps of radius r_w.
    assert xz[:, 1].min() * s == pytest.approx(-R_W * s, abs=2.0)
    assert xz[:, 1].max() * s == pytest.approx((L_FD + R_W) * s, abs=2.0)
    # Across: inside the outer surface, wider than the inner one (the wires go all round).
    assert np.abs(xz[:, 0]).max() < R_FD + A_P + R_W + 1.5 / s
    assert xz[:, 0].min() < -(R_FD - A_P) and xz[:, 0].max() > R_FD - A_P


def test_bent_beam_drawn_at_its_deflection_with_its_width(bar_out):
    assert render.write(bar_out) == ["render_000000.png", "render_000002.png"]
    green = render.FAMILY_COLORS[0]
    for step, load in ((0, 0.0), (2, 1.0)):
        pic = Picture(bar_out, step)
        s = pic.scale("side")[0]
        cols, rows = pic.where("side", green)
        assert cols.size > 1000
        for z in (0.5, 2.5, L_BAR - 0.5):
            row = int(pic.pixel("side", [0.0, z])[1][0])
            c = cols[rows == row]
            # Centred on the (linear-theory) deflected centerline, as wide as the wire.
            # Nonlinear terms are O(w²/L) ≈ 1e-3 mm here, a tenth of a pixel.
            centre = pic.mm("side", np.array([0.5 * (c.min() + c.max())]), np.array([row]))[0, 0]
            assert centre * s == pytest.approx((X0 + load * deflection(z)) * s, abs=1.0)
            assert c.max() - c.min() + 1 == pytest.approx(2 * R_BAR * s, abs=2.0)
        assert not pic.where("side", render.FAMILY_COLORS[1])[0].size
    # Seen end-on the straight bar is a disk of the wire's radius about (x0, 0).
    pic = Picture(bar_out, 0)
    s = pic.scale("end")[0]
    cols, rows = pic.where("end", green)
    assert cols.size == pytest.approx(math.pi * (R_BAR * s) ** 2, rel=0.1)
    centre = pic.mm("end", cols, rows).mean(axis=0)
    assert centre * s == pytest.approx([X0 * s, 0.0], abs=1.0)


def test_tube_outline_at_its_radius(bar_out):
    render.write(bar_out)
    pic = Picture(bar_out, 2)  # λ = 1: the uniform motion has reached R_TUBE everywhere
    cols, rows = pic.where("end", render.TUBE_COLOR, tol=0.1)
    s = pic.scale("end")[0]
    xy = pic.mm("end", cols, rows)
    rho = np.hypot(xy[:, 0], xy[:, 1])
    assert cols.size > 1000
    assert np.all(np.abs(rho - R_TUBE) * s < 1.5)
    assert np.unique(np.floor(np.degrees(np.arctan2(xy[:, 1], xy[:, 0])) / 10)).size == 36
    cols, rows = pic.where("side", render.TUBE_COLOR, tol=0.1)
    x = pic.mm("side", cols, rows)[:, 0]
    s = pic.scale("side")[0]
    assert np.all(np.abs(np.abs(x) - R_TUBE) * s < 1.5)
    assert np.count_nonzero(x < 0) > 400 and np.count_nonzero(x > 0) > 400
    # The end view of the bent beam: the band from x0 − r to x0 + w(L) + r along y = 0.
    cols, rows = pic.where("end", render.FAMILY_COLORS[0])
    xy = pic.mm("end", cols, rows)
    s = pic.scale("end")[0]
    assert xy[:, 0].min() * s == pytest.approx((X0 - R_BAR) * s, abs=2.0)
    assert xy[:, 0].max() * s == pytest.approx((X0 + deflection(L_BAR) + R_BAR) * s, abs=2.0)
    assert np.abs(xy[:, 1]).max() * s == pytest.approx(R_BAR * s, abs=2.0)


def test_bad_input_writes_nothing(tmp_path, bar_out):
    with pytest.raises(ValueError, match="no results.h5"):
        render.write(str(tmp_path))
    for name in os.listdir(bar_out):
        if name.startswith("render_"):
            os.remove(os.path.join(bar_out, name))
    with pytest.raises(ValueError, match="step 7 is not in results.h5"):
        render.write(bar_out, steps=[0, 7])
    with pytest.raises(ValueError, match="'last' is not a step number"):
        render.write(bar_out, steps=["last"])
    assert not [n for n in os.listdir(bar_out) if n.startswith("render_")]
    assert render.write(bar_out, steps=[1]) == ["render_000001.png"]


def write_results(out_dir, wires, family, radius):
    """A results.h5 with what render reads: wires (nw, nodes, 3) as step 0."""
    nw, nodes = wires.shape[:2]
    with h5py.File(os.path.join(out_dir, "results.h5"), "w") as h5:
        ref = h5.create_group("reference")
        ref["node_wire"] = np.repeat(np.arange(nw), nodes)
        ref["wire_family"] = np.asarray(family)
        ref["wire_radius"] = np.full(nw, radius)
        g = h5.create_group("steps").create_group("000000")
        g["positions"] = wires.reshape(-1, 3)
        g.attrs["load_factor"] = 0.0


def test_nearer_wires_hide_farther_ones(tmp_path):
    """Side view (seen from −y): A (+1, y = −1) and B (−1, y = +1) cross at x = 0, z = 1.
    End view (seen from +z): C (−1, z = 3) and D (+1, z = 0) cross at x = y = 4. The nearer
    wire of each pair is the earlier one in wire order, so drawing in wire order fails."""
    ends = np.array([[[-1, -1, 0], [1, -1, 2]], [[1, 1, 0], [-1, 1, 2]],
                     [[3, 3, 3], [5, 5, 3]], [[3, 5, 0], [5, 3, 0]]], dtype=float)
    wires = np.linspace(ends[:, 0], ends[:, 1], 3, axis=1)  # 3 nodes (one element) per wire
    write_results(str(tmp_path), wires, [1, -1, -1, 1], 0.1)
    render.write(str(tmp_path))
    pic = Picture(str(tmp_path), 0)
    for view, point, family in (("side", [0, 1], 1), ("end", [4, 4], -1)):
        col, row = (int(v[0]) for v in pic.pixel(view, point))
        assert np.allclose(pic.image[row, col], to_rgb(render.FAMILY_COLORS[family]), atol=0.02)


def test_a_ped_sized_braid_renders_in_seconds(tmp_path):
    """48 wires × 599 nodes (the PED model's size), helices of 2.5 mm radius, 25 mm long."""
    n_w, nodes = 48, 599
    t = np.linspace(0.0, 1.0, nodes)
    family = np.repeat([1, -1], n_w // 2)
    phase = 2 * np.pi * np.arange(n_w) / (n_w // 2)
    theta = phase[:, None] + family[:, None] * 2 * np.pi * 3.0 * t[None, :]
    wires = np.stack([2.5 * np.cos(theta), 2.5 * np.sin(theta),
                      np.broadcast_to(25.0 * t, theta.shape)], axis=-1)
    write_results(str(tmp_path), wires, family, 0.0155)
    start = time.perf_counter()
    assert render.write(str(tmp_path)) == ["render_000000.png"]
    assert time.perf_counter() - start < 5.0
    pic = Picture(str(tmp_path), 0)
    for family in (1, -1):
        assert pic.where("side", render.FAMILY_COLORS[family])[0].size > 2000
