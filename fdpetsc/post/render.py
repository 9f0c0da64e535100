"""Pictures of the configurations of a run: ``render_NNNNNN.png`` from ``results.h5``.

Each picture shows one converged step in two orthographic views of the global z axis (the
braid axis, docs/scene.md): a side view (x horizontal, z vertical, seen from −y) and an end
view (x horizontal, y vertical, seen from +z, i.e. along the axis). Both use equal scales
in mm. Wires are drawn as their centerlines x(s) through the nodes in wire order
(end, middle, end, …: the middle nodes are the Hermite centerline at ξ = 0), coloured by
braid family s = +1 / −1 (generic beams a third colour), each line as wide as the wire's
diameter 2 r_w at the picture's scale (at least ``MIN_LINE_WIDTH_PT``). Segments are drawn
far to near, so the wires in front hide those behind.

A tube (beam-to-surface contact) is drawn from the only radius the output stores, the step
attribute ``surface_inner_radius_mean`` r̄_i (the mean of r_i(X, λ) over the tube,
fdpetsc/surface/term.py): a circle of radius r̄_i about the z axis in the end view and the
two lines x = ±r̄_i in the side view. The tube's axis is not stored; it is taken to be the
z axis. Layout and limits: docs/pictures.md.
"""
import json
import os

import h5py
import numpy as np

#: Picture size: FIGSIZE inches at DPI, i.e. 1200 × 800 pixels.
FIGSIZE = (12.0, 8.0)
DPI = 100
#: Axes boxes [left, bottom, width, height] in figure fractions.
SIDE_BOX = (0.07, 0.14, 0.40, 0.76)
END_BOX = (0.56, 0.14, 0.40, 0.76)
#: Colours of the braid families +1, −1, of generic beams and of the tube outline.
FAMILY_COLORS = {1: "#1f77b4", -1: "#d62728", 0: "#2ca02c"}
TUBE_COLOR = "#808080"
#: Thinnest drawn wire (points): thin wires stay visible in a picture of a long device.
MIN_LINE_WIDTH_PT = 1.2
#: Margin around the drawn geometry, as a fraction of the configuration's largest extent.
MARGIN = 0.06


def file_name(step):
    return f"render_{step:06d}.png"


def _steps_to_draw(available, steps):
    """The requested step numbers, checked against the stored ones (ValueError otherwise)."""
    if steps is None:
        return sorted({available[0], available[-1]})
    chosen = []
    for s in steps:
        if isinstance(s, bool) or not isinstance(s, (int, np.integer)):
            raise ValueError(f"steps: {s!r} is not a step number (int)")
        if int(s) not in available:
            raise ValueError(f"steps: step {s} is not in results.h5 (stored: {available[0]} "
                             f"… {available[-1]}, {len(available)} steps)")
        chosen.append(int(s))
    return sorted(set(chosen))


def _run_has_tube(out_dir):
    path = os.path.join(out_dir, "run.json")
    if not os.path.exists(path):
        return False
    with open(path) as f:
        return "surface" in json.load(f)


class WireSegments:
    """The wires of a run as line segments between consecutive nodes of the same wire."""

    def __init__(self, reference):
        from matplotlib.colors import to_rgb

        wire = reference["node_wire"][()]
        same_wire = wire[:-1] == wire[1:]
        self.seg_a = np.flatnonzero(same_wire)
        self.seg_b = self.seg_a + 1
        seg_wire = wire[self.seg_a]
        family = reference["wire_family"][()]
        palette = {k: to_rgb(c) for k, c in FAMILY_COLORS.items()}
        wire_rgb = np.array([palette[int(np.sign(f))] for f in family]).reshape(-1, 3)
        self.seg_rgb = wire_rgb[seg_wire]
        self.seg_radius = reference["wire_radius"][()][seg_wire]
        self.families = sorted({int(np.sign(f)) for f in family}, reverse=True)

    def segments(self, x, horizontal, vertical, depth):
        """(ns, 2, 2) projected segments and their depth (larger = nearer the viewer)."""
        a, b = x[self.seg_a], x[self.seg_b]
        seg = np.stack([np.column_stack([a @ horizontal, a @ vertical]),
                        np.column_stack([b @ horizontal, b @ vertical])], axis=1)
        return seg, 0.5 * (a + b) @ depth


# Views: (name, horizontal, vertical, towards the viewer). Side: seen from −y; end: from +z.
VIEWS = (("side", np.array([1.0, 0, 0]), np.array([0, 0, 1.0]), np.array([0, -1.0, 0])),
         ("end", np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), np.array([0, 0, 1.0])))


def figure(out_dir, step):
    """The matplotlib Figure of one step and its axes {"side": ax, "end": ax}.

    Built with the Agg canvas directly (no pyplot, no global backend, no display).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    with h5py.File(os.path.join(out_dir, "results.h5"), "r") as h5:
        wires = WireSegments(h5["reference"])
        g = h5["steps"][f"{step:06d}"]
        x = g["positions"][()]
        lam = float(g.attrs["load_factor"])
        tube_r = g.attrs.get("surface_inner_radius_mean")
    tube_r = float(tube_r) if tube_r is not None and np.isfinite(tube_r) else None
    # The same margin in both views: a fraction of the configuration's size plus the
    # thickest wire, so that a view in which the wires collapse to points keeps a scale.
    pad = MARGIN * float(np.max(np.ptp(x, axis=0))) + float(np.max(wires.seg_radius))
    fig = Figure(figsize=FIGSIZE, dpi=DPI)
    FigureCanvasAgg(fig)
    axes = {}
    for (name, h, v, d), box in zip(VIEWS, (SIDE_BOX, END_BOX)):
        ax = fig.add_axes(box)
        seg, depth = wires.segments(x, h, v, d)
        _set_limits(ax, seg, pad, tube_r, name)
        _draw_wires(ax, seg, depth, wires)
        if tube_r is not None:
            _draw_tube(ax, tube_r, name)
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("z [mm]" if name == "side" else "y [mm]")
        ax.set_title("side view (axis z vertical)" if name == "side" else "end view (along z)")
        axes[name] = ax
    title = f"step {step}    λ = {lam:.6g}"
    if tube_r is not None:
        title += f"    tube r̄ᵢ = {tube_r:.4g} mm"
    elif _run_has_tube(out_dir):
        title += "    (tube radius not stored for this step)"
    fig.suptitle(title, fontsize=14)
    _legend(fig, wires, tube_r is not None)
    return fig, axes


def _set_limits(ax, seg, pad, tube_r, view):
    """Limits around the wires, the axis and the tube, padded by ``pad`` mm, with equal
    scales in x and y: the range of the tighter direction is widened until both fill the
    fixed axes box at the same mm/pixel, so the scale is known before drawing (the line
    widths need it)."""
    pts = seg.reshape(-1, 2)
    lo = np.minimum(pts.min(axis=0), [0.0, 0.0 if view == "end" else np.inf])
    hi = np.maximum(pts.max(axis=0), [0.0, 0.0 if view == "end" else -np.inf])
    if tube_r is not None:
        lo[0], hi[0] = min(lo[0], -tube_r), max(hi[0], tube_r)
        if view == "end":
            lo[1], hi[1] = min(lo[1], -tube_r), max(hi[1], tube_r)
    lo, hi = lo - pad, hi + pad
    box = ax.get_position()
    box_px = np.array([box.width * FIGSIZE[0], box.height * FIGSIZE[1]]) * DPI
    px_per_mm = np.min(box_px / (hi - lo))
    half = 0.5 * box_px / px_per_mm
    mid = 0.5 * (lo + hi)
    ax.set_xlim(mid[0] - half[0], mid[0] + half[0])
    ax.set_ylim(mid[1] - half[1], mid[1] + half[1])


def points_per_mm(ax):
    """Scale of the axes in typographic points per mm (equal in x and y)."""
    p = ax.transData.transform([[0.0, 0.0], [1.0, 0.0]])
    return (p[1, 0] - p[0, 0]) * 72.0 / ax.figure.dpi


def _draw_wires(ax, seg, depth, wires):
    from matplotlib.collections import LineCollection

    order = np.argsort(depth, kind="stable")  # far first: near wires are drawn on top
    # Agg draws no caps on a zero-length line: a wire seen end-on (a straight wire along
    # the view direction) would vanish. A length of 1e-3 pixel (not snapped to the pixel
    # grid, which would make it zero again) draws it as a round dot.
    pt_per_mm = points_per_mm(ax)
    tiny = 1e-3 * 72.0 / DPI / pt_per_mm
    degenerate = np.all(np.abs(seg[:, 1] - seg[:, 0]) < tiny, axis=1)
    seg = seg.copy()
    seg[degenerate, 1, 0] += tiny
    widths = np.maximum(2.0 * wires.seg_radius * pt_per_mm, MIN_LINE_WIDTH_PT)
    ax.add_collection(LineCollection(seg[order], colors=wires.seg_rgb[order],
                                     linewidths=widths[order], capstyle="round", zorder=2,
                                     snap=False))


def _draw_tube(ax, r, view):
    if view == "side":
        for sign in (-1.0, 1.0):
            ax.axvline(sign * r, color=TUBE_COLOR, linewidth=1.2, zorder=1)
    else:
        phi = np.linspace(0.0, 2.0 * np.pi, 721)
        ax.plot(r * np.cos(phi), r * np.sin(phi), color=TUBE_COLOR, linewidth=1.2, zorder=1)


def _legend(fig, wires, with_tube):
    from matplotlib.lines import Line2D

    label = {1: "braid family +1", -1: "braid family −1", 0: "beam"}
    handles = [Line2D([], [], color=FAMILY_COLORS[f], linewidth=3, label=label[f])
               for f in wires.families]
    if with_tube:
        handles.append(Line2D([], [], color=TUBE_COLOR, linewidth=1.2, label="tube r̄ᵢ"))
    # Below the axes, so that the axes hold only geometry.
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), frameon=False)


def write(out_dir, steps=None):
    """render_NNNNNN.png of the given steps (default: the first and the last stored step) in
    out_dir; returns the file names written. Reads only out_dir; ValueError on bad input."""
    path = os.path.join(out_dir, "results.h5")
    if not os.path.exists(path):
        raise ValueError(f"{out_dir}: no results.h5 (output.hdf5 off, or not an output directory)")
    with h5py.File(path, "r") as h5:
        available = sorted(int(name) for name in h5["steps"])
    if not available:
        raise ValueError(f"{path}: no converged step stored")
    names = []
    for step in _steps_to_draw(available, steps):
        fig, _ = figure(out_dir, step)
        fig.savefig(os.path.join(out_dir, file_name(step)), dpi=DPI)
        names.append(file_name(step))
    return names
