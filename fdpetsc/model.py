"""Model: the scene's wires discretized, numbered, partitioned; node sets resolved.

Every rank builds the whole Model (geometry is cheap next to one Newton iteration) and then
works only on the wires it owns; the Model is the same on every rank, so node sets, DOF
numbers and pair owners agree without communication.
"""
from dataclasses import dataclass

import numpy as np

from fdpetsc.beam import element
from fdpetsc.geometry import braid as braid_geometry
from fdpetsc.geometry import curves
from fdpetsc.geometry.discretize import discretize
from fdpetsc.kinematics import Kinematics
from fdpetsc.layout import END_NODE_DOFS, MIDDLE_NODE_DOFS, build_layout
from fdpetsc.scene._check import INT_MAX


class ModelError(Exception):
    """Scene content that validates key by key but cannot form a model (exit status 2)."""


@dataclass
class Model:
    wires: list
    layout: object
    kinematics: object
    wire_radius: np.ndarray  # (n_wires,)
    wire_family: np.ndarray  # (n_wires,) +1/−1 braid families, 0 generic beams
    wire_names: list
    CF: np.ndarray  # (n_elements, 3)
    CM: np.ndarray  # (n_elements, 3)
    node_sets: dict  # name → sorted global node ids
    braid: object = None  # BraidParameters when the scene has a braid

    @property
    def n_wires(self):
        return len(self.wires)

    def wire_nodes(self, w):
        return np.arange(self.layout.node_offset[w], self.layout.node_offset[w + 1])

    def owned_elements(self, rank):
        own = np.nonzero(self.layout.wire_rank == rank)[0]
        return np.concatenate([np.arange(self.layout.elem_offset[w], self.layout.elem_offset[w + 1])
                               for w in own]) if own.size else np.zeros(0, dtype=np.int64)

    def owned_nodes(self, rank):
        own = np.nonzero(self.layout.wire_rank == rank)[0]
        if own.size == 0:
            return np.zeros(0, dtype=np.int64)
        return np.arange(self.layout.node_offset[own[0]], self.layout.node_offset[own[-1] + 1])

    def segments(self):
        """(2 n_elements, 2) line segments joining consecutive wire nodes (for VTU)."""
        el = self.layout.elements
        return np.concatenate([np.stack([el[:, 0], el[:, 2]], 1), np.stack([el[:, 2], el[:, 1]], 1)])

    def reference_arrays(self):
        lay = self.layout
        return {
            "positions": self.kinematics.X,
            "quaternions": self.kinematics.Q0,
            "tangents": self.kinematics.tangents,
            "node_wire": lay.node_wire,
            "is_end": lay.is_end.astype(np.int8),
            "elements": lay.elements,
            "element_length": self.kinematics.l_e,
            "segments": self.segments(),
            "wire_family": self.wire_family,
            "wire_radius": self.wire_radius,
            "wire_names": np.array(self.wire_names, dtype="S"),
            "wire_rank": lay.wire_rank,
        }


def _material_EG(material):
    E = material.E
    G = material.G if getattr(material, "G", None) is not None else E / (2.0 * (1.0 + material.nu))
    return E, G


def section_stiffness(section, material):
    """C_F, C_M of a scene section (all section values are explicit after parsing)."""
    E, G = _material_EG(material)
    return element.section_stiffness(area=section.area, inertia_2=section.inertia_2,
                                     inertia_3=section.inertia_3, torsion=section.torsion,
                                     shear_area_2=section.shear_area_2,
                                     shear_area_3=section.shear_area_3, E=E, G=G)


def scene_curve(c):
    """Geometry curve of a parsed ``beams[].curve`` (angles in degrees)."""
    if c.type == "line":
        return curves.Line(c.start, c.end)
    if c.type == "arc":
        return curves.Arc(c.center, c.start, c.normal, c.angle_deg)
    if c.type == "helix":
        return curves.Helix(c.radius, c.pitch_angle_deg, c.length, c.phase_deg)
    return curves.Points(c.points)


def braid_parameters(b):
    return braid_geometry.BraidParameters(
        n_w=b.wires_per_family, r_fd=b.radius, l_fd=b.length, beta_deg=b.pitch_angle_deg,
        r_w=b.wire_radius, A_p=b.interweave.amplitude, n_if=b.interweave.every,
        elements_per_wire=b.elements_per_wire)


def _check_size(scene):
    """The DOF count must fit PETSc's 32-bit indices; checked before anything is allocated."""
    def dofs(n_elements):  # a wire of N elements: N + 1 end nodes and N middle nodes
        return (n_elements + 1) * END_NODE_DOFS + n_elements * MIDDLE_NODE_DOFS
    parts = [(f"beams[{i}].elements", "", dofs(b.elements)) for i, b in enumerate(scene.beams)]
    if scene.braid is not None:
        parts.append(("braid", " (2 braid.wires_per_family wires of braid.elements_per_wire)",
                      2 * scene.braid.wires_per_family * dofs(scene.braid.elements_per_wire)))
    total = sum(n for _, _, n in parts)
    if total > INT_MAX:
        key, what, n = max(parts, key=lambda part: part[2])
        raise ModelError(f"{key}: the model would have {total:.4g} DOFs, {n:.4g} of them from "
                         f"here{what}: more than PETSc's 32-bit indices hold ({INT_MAX})")


def _geometry(where, make):
    """make() with floating-point traps: an overflow or invalid operation while building a
    wire, or a non-finite result, means numbers beyond what double precision represents."""
    try:
        with np.errstate(over="raise", invalid="raise", divide="raise"):
            wires = make()
    except FloatingPointError as exc:
        raise ModelError(f"{where}: the geometry cannot be computed in double precision "
                         f"({exc}): check the magnitudes of its lengths and coordinates") from None
    for w in wires:
        if not all(np.isfinite(a).all() for a in (w.X, w.tangents, w.Q, w.l_e)) or \
                not (w.l_e > 0).all():
            raise ModelError(f"{where}: the geometry of wire {w.name} is degenerate in double "
                             "precision (non-finite or zero-length elements): check the "
                             "magnitudes of its lengths and coordinates")
    return wires


def build_model(scene, n_ranks=1):
    _check_size(scene)
    wires, radius, CF, CM, names = [], [], [], [], []
    for i, b in enumerate(scene.beams):
        w, = _geometry(f"beams[{i}].curve",
                       lambda: [discretize(scene_curve(b.curve), b.elements, b.name)])
        cf, cm = section_stiffness(b.section, b.material)
        r = b.section.contact_radius
        wires.append(w)
        radius.append(r)
        CF.append(np.tile(cf, (w.n_elements, 1)))
        CM.append(np.tile(cm, (w.n_elements, 1)))
    params = None
    if scene.braid is not None:
        params = braid_parameters(scene.braid)
        cf, cm = section_stiffness(scene.braid.section, scene.braid.material)
        for w in _geometry("braid", lambda: braid_geometry.braid_wires(params)):
            wires.append(w)
            radius.append(scene.braid.wire_radius)
            CF.append(np.tile(cf, (w.n_elements, 1)))
            CM.append(np.tile(cm, (w.n_elements, 1)))
    layout = build_layout([w.n_elements for w in wires], n_ranks)
    kin = Kinematics(layout, np.concatenate([w.X for w in wires]),
                     np.concatenate([w.tangents for w in wires]),
                     np.concatenate([w.Q for w in wires]),
                     np.concatenate([w.l_e for w in wires]))
    model = Model(wires, layout, kin, np.array(radius, dtype=float),
                  np.array([w.family for w in wires], dtype=np.int64), [w.name for w in wires],
                  np.concatenate(CF), np.concatenate(CM), {}, params)
    model.node_sets = {name: resolve_node_set(model, name, spec)
                       for name, spec in scene.node_sets.items()}
    return model


def resolve_node_set(model, name, spec):
    """Global node ids (sorted) of a node-set spec; empty sets are a ModelError."""
    lay = model.layout
    X = model.kinematics.X
    if getattr(spec, "beam", None) is not None:
        w = model.wire_names.index(spec.beam)
        wires = [w]
    else:
        sel = spec.braid
        braid_wires = [i for i, f in enumerate(model.wire_family) if f != 0]
        wires = {"family_plus": [i for i in braid_wires if model.wire_family[i] > 0],
                 "family_minus": [i for i in braid_wires if model.wire_family[i] < 0]}.get(sel, braid_wires)
    nodes = []
    at = getattr(spec, "at", None)
    for w in wires:
        wn = model.wire_nodes(w)
        if getattr(spec, "braid", None) == "ends_start" or at == "start":
            nodes.append(wn[:1])
        elif getattr(spec, "braid", None) == "ends_end" or at == "end":
            nodes.append(wn[-1:])
        else:
            nodes.append(wn)
    nodes = np.concatenate(nodes) if nodes else np.zeros(0, dtype=np.int64)
    near = getattr(spec, "near", None)
    if near is not None:
        ends = nodes[lay.is_end[nodes]]
        nodes = ends[[int(np.argmin(np.linalg.norm(X[ends] - np.asarray(near), axis=1)))]]
    window = getattr(spec, "axial_window", None)
    if window is not None:
        if getattr(spec, "beam", None) is not None:  # arc length from the beam's start
            coord = model.wires[wires[0]].s[nodes - lay.node_offset[wires[0]]]
            span = f"beams[{wires[0]}] ('{spec.beam}') spans arc length"
        else:  # the braid axis is z
            coord = X[nodes, 2]
            span = "the braid (braid.length) spans z ="
        inside = nodes[(coord >= window[0]) & (coord <= window[1])]
        if inside.size == 0:
            raise ModelError(f"node_sets.{name}: selects no node: no node lies in the "
                             f"axial_window [{window[0]:g}, {window[1]:g}]; {span} "
                             f"{coord.min():.6g} to {coord.max():.6g} mm")
        nodes = inside
    return np.unique(nodes)
