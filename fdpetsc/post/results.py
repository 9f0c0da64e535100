"""An output directory as post-processing reads it: run.json, the reference arrays and the
converged steps of results.h5 (layout: docs/output.md). Post-processing never re-runs a
simulation, so everything here comes from those two files.
"""
import json
import os

import h5py
import numpy as np

#: The braid geometry is built about the z axis from the origin (fdpetsc/geometry/braid.py).
BRAID_AXIS = ((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))


class Results:
    """Reference arrays, run summary and step access of one output directory."""

    def __init__(self, out_dir):
        self.dir = out_dir
        run = os.path.join(out_dir, "run.json")
        self.run = {}
        if os.path.exists(run):
            with open(run) as f:
                self.run = json.load(f)
        with h5py.File(self.path("results.h5"), "r") as h5:
            self.reference = {k: v[()] for k, v in h5["reference"].items()}
            self.step_names = sorted(h5["steps"])
        ref = self.reference
        self.node_wire = ref["node_wire"]
        self.elements = ref["elements"]
        self.elem_wire = self.node_wire[self.elements[:, 0]]
        self.is_end = ref["is_end"].astype(bool)
        self.wire_family = ref["wire_family"]
        self.wire_names = [n.decode() if isinstance(n, bytes) else str(n)
                           for n in ref["wire_names"]]

    def path(self, name):
        return os.path.join(self.dir, name)

    # what the run contains ------------------------------------------------------------------
    @property
    def braid_wires(self):
        """Indices of the braid wires (family ±1), in wire order."""
        return np.flatnonzero(self.wire_family != 0)

    @property
    def has_braid(self):
        return self.braid_wires.size > 0

    def braid_end_nodes(self):
        """End nodes (position and tangent DOFs) of the braid wires."""
        return np.flatnonzero((self.wire_family[self.node_wire] != 0) & self.is_end)

    def contact_surface(self):
        """The ``run.json`` ``surfaces`` entry of the tube the wires touch, or None."""
        for name, s in self.run.get("surfaces", {}).items():
            if s.get("beam_to_surface"):
                return dict(s, name=name)
        return None

    def axis(self):
        """(start, unit direction) of the axial coordinate X: the contacted tube's axis (so
        its segments line up), else the braid's z axis."""
        tube = self.contact_surface()
        start, direction = ((tube["axis"]["start"], tube["axis"]["direction"]) if tube
                            else BRAID_AXIS)
        d = np.asarray(direction, dtype=float)
        return np.asarray(start, dtype=float), d / np.linalg.norm(d)

    def tube(self):
        """``TubeContact`` rebuilt from run.json (radius field r_i(X, λ)), or None."""
        s = self.contact_surface()
        if s is None:
            return None
        from fdpetsc.surface.tube import TubeContact

        return TubeContact(s["axis"]["start"], s["axis"]["direction"], s["length"],
                           s["inner_radius"], s["motion"], thickness=s["thickness"])

    # steps ---------------------------------------------------------------------------------
    def steps(self, fields, last_only=False):
        """Yield (attrs, {field: array}) for every converged step, in order (only the last
        one with ``last_only``); a field a step does not hold is absent from its dict."""
        with h5py.File(self.path("results.h5"), "r") as h5:
            for name in self.step_names[-1:] if last_only else self.step_names:
                g = h5["steps"][name]
                yield dict(g.attrs), {f: g[f][()] for f in fields if f in g}


def axial_coordinates(points, start, direction):
    """Axial coordinate X = (x − a)·e, azimuth θ ∈ (−π, π] and distance ρ from the axis.

    θ is measured from the unit vector e1 ⟂ e closest to the global x axis (the y axis for
    an axis along x), with e2 = e × e1, so for the braid's z axis θ is the usual angle."""
    rel = np.asarray(points, dtype=float) - start
    X = rel @ direction
    ref = np.array([1.0, 0.0, 0.0]) if abs(direction[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = ref - (ref @ direction) * direction
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(direction, e1)
    return X, np.arctan2(rel @ e2, rel @ e1), np.hypot(rel @ e1, rel @ e2)
