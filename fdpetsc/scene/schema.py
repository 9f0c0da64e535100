"""The scene file: YAML → typed, validated, frozen dataclasses.

``load_scene(path_or_dict, base_dir=None) -> Scene``. The first problem found raises
:class:`SceneError` with the key path (``beams[0].section.radius``) and a message; see
docs/scene.md for every key. All defaults are in :data:`DEFAULTS` (and nowhere else).
Angles are stored in degrees in ``*_deg`` fields, with ``*_rad`` properties.
"""
import math
import os
import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Mapping, Optional, Tuple, Union

import yaml

from fdpetsc.scene._check import (SceneError, boolean, choice, index, integer, join, keys,
                                  mapping, name, number, string, vector)

__all__ = [
    "DEFAULTS", "SceneError", "load_scene", "FrozenMap", "Scene",
    "LineCurve", "ArcCurve", "HelixCurve", "PointsCurve", "Section", "Material", "Beam",
    "Interweave", "Braid", "NodeSet", "Axis", "Boundary", "Load", "Penalty", "BeamToBeam",
    "BeamToSurface", "Contact", "NoMotion", "UniformMotion", "CrimpFrontMotion", "Segment",
    "StepwiseMotion", "Tube", "PositionalCoupling", "Solver", "Monitor", "Output",
    "DOF_NAMES", "MONITOR_QUANTITIES",
]

# ---------------------------------------------------------------------------------------
# Defaults: the one place. Keys are generic key paths ("beams[].…", "surfaces.*.…").
# A value that is a string starting with "=" is a derived default, computed in this module
# from the formula it names (documented in docs/scene.md).
# ---------------------------------------------------------------------------------------
DEFAULTS = {
    "beams[].curve.phase": 0.0,                         # helix, degrees
    "beams[].section.shear_correction": 1.0,            # circular: shear_area = k A
    "beams[].section.contact_radius": "= radius, or sqrt(area/pi) for a general section",
    "braid.interweave": "= {amplitude: wire_radius, every: 1, allowed_overlap: 0}",
    "braid.interweave.amplitude": "= braid.wire_radius",
    "braid.interweave.every": 1,
    "braid.interweave.allowed_overlap": 0.0,            # mm
    "braid.shear_correction": 1.0,
    "boundary[].frame": "global",
    "boundary[].axis": "= {start: [0, 0, 0], direction: [0, 0, 1]} (the braid axis)",
    "contact.beam_to_beam.law": "linear",
    "contact.beam_to_beam.history_normal": True,
    "contact.beam_to_beam.candidates": "all",
    "contact.beam_to_beam.search": "per_step",
    "contact.beam_to_beam.search_margin": "= search_margin_factor * largest contact radius",
    "contact.beam_to_beam.search_margin_factor": 0.5,
    "contact.beam_to_beam.exclude_neighbours": 1,
    "contact.beam_to_beam.min_angle": 2.0,
    "contact.beam_to_beam.regularization_factor": 0.1,  # g0 = factor × largest contact radius
    "contact.beam_to_beam.line_contact": None,  # point contact only (the paper's)
    "contact.beam_to_beam.line_contact.shift_angles": (10.0, 20.0),  # degrees
    "contact.beam_to_beam.line_contact.gauss_points": 10,
    "contact.beam_to_beam.line_contact.penalty_factor": 1.0,
    "contact.beam_to_surface.gauss_points": 6,
    "contact.beam_to_surface.law": "linear",
    "contact.beam_to_surface.regularization_factor": 0.1,  # g0 = factor × largest contact radius
    "surfaces.*.motion": "= {type: none}",
    "surfaces.*.motion(stepwise).k_t": 20.0,
    "surfaces.*.motion(stepwise).lambda_shift": 0.01,
    "surfaces.*.motion(stepwise).k_x": "= 20 / surfaces.*.length",
    "surfaces.*.motion(stepwise).plateau": None,
    "surfaces.*.motion(stepwise).rounding": 0.0,
    "couplings[].tolerance": "= tolerance_factor * largest contact radius",
    "couplings[].tolerance_factor": 2.5,
    "solver.steps": 10,
    "solver.min_step": 1.0e-6,
    "solver.max_step": "= min(1, 4 / solver.steps)",
    "solver.max_increment": None,
    "solver.max_gap_change": None,
    "solver.max_range_entry": None,
    "solver.cut_factor": 0.5,
    "solver.max_cuts": 10,
    "solver.grow_factor": 1.5,
    "solver.easy_iterations": 4,
    "solver.max_iterations": 25,
    "solver.rtol": 1.0e-8,
    "solver.atol": 1.0e-10,
    "solver.stol": 1.0e-12,
    "solver.line_search": "basic",
    "solver.stabilization": None,
    "solver.stabilization.relaxation_steps": 8,
    "solver.stabilization.relax": "every_step",
    "solver.stabilization.damping_factor": 3.0,
    "solver.stabilization.pseudo_time": "step",
    "solver.stabilization.momentum": 0.0,
    "solver.petsc_options": {"ksp_type": "preonly", "pc_factor_mat_solver_type": "mumps"},
    "output.dir": "= out/<scene file stem> (stem 'scene' for a dict)",
    "output.every": 1,
    "output.vtu": True,
    "output.hdf5": True,
    "output.monitors": (),
    "title": None,
}


def _d(key):
    return DEFAULTS[key]


# Gauss–Legendre points per element of the beam-to-surface integral: n points integrate
# degree 2n − 1 exactly; beyond 64 they only cost time (and numpy's n × n eigenproblem).
MAX_GAUSS_POINTS = 64
# Over/under period of the interweaving, in crossings: a wire has about 2 n_w × turns
# crossings, far fewer than this; the clearance check's amplitude hint costs O(every) memory.
MAX_INTERWEAVE_EVERY = 10**6


DOF_NAMES = ("x", "y", "z", "rx", "ry", "rz", "tx", "ty", "tz")
MONITOR_QUANTITIES = ("position", "displacement", "rotation_vector", "reaction_force",
                      "reaction_moment", "contact_force")
BRAID_SELECTORS = ("ends_start", "ends_end", "all", "family_plus", "family_minus")
Vec3 = Tuple[float, float, float]


class FrozenMap(Mapping):
    """A read-only, picklable, insertion-ordered mapping (name → object)."""

    __slots__ = ("_d",)

    def __init__(self, items=()):
        object.__setattr__(self, "_d", dict(items))

    def __getitem__(self, k):
        return self._d[k]

    def __iter__(self):
        return iter(self._d)

    def __len__(self):
        return len(self._d)

    def __repr__(self):
        return f"FrozenMap({self._d!r})"

    def __eq__(self, other):
        return isinstance(other, Mapping) and dict(self.items()) == dict(other.items())

    def __hash__(self):
        return hash(tuple(self._d.items()))

    def __setattr__(self, k, v):
        raise AttributeError("FrozenMap is read-only")

    def __reduce__(self):
        return (FrozenMap, (tuple(self._d.items()),))


_frozen = dataclass(frozen=True)

# --------------------------------- dataclasses -----------------------------------------


@_frozen
class LineCurve:
    start: Vec3
    end: Vec3
    type: str = "line"


@_frozen
class ArcCurve:
    center: Vec3
    start: Vec3
    normal: Vec3          # as given (not normalized)
    angle_deg: float
    type: str = "arc"

    @property
    def angle_rad(self):
        return math.radians(self.angle_deg)


@_frozen
class HelixCurve:
    radius: float
    pitch_angle_deg: float
    length: float
    phase_deg: float = 0.0
    type: str = "helix"

    @property
    def pitch_angle_rad(self):
        return math.radians(self.pitch_angle_deg)

    @property
    def phase_rad(self):
        return math.radians(self.phase_deg)


@_frozen
class PointsCurve:
    points: Tuple[Vec3, ...]
    type: str = "points"


Curve = Union[LineCurve, ArcCurve, HelixCurve, PointsCurve]


@_frozen
class Section:
    """Always complete: a circular section ({radius}) has its properties filled in."""
    area: float
    inertia_2: float
    inertia_3: float
    torsion: float
    shear_area_2: float
    shear_area_3: float
    contact_radius: float
    radius: Optional[float] = None             # set for circular sections only
    shear_correction: Optional[float] = None   # circular sections only


@_frozen
class Material:
    """E, G and nu are all set; exactly one of G / nu was given, the other is derived."""
    E: float
    G: float
    nu: float


@_frozen
class Beam:
    name: str
    curve: Curve
    elements: int
    section: Section
    material: Material


@_frozen
class Interweave:
    amplitude: float
    every: int
    allowed_overlap: float


def _circular(r, k):
    a = math.pi * r * r
    i = math.pi * r ** 4 / 4.0
    return Section(area=a, inertia_2=i, inertia_3=i, torsion=2.0 * i, shear_area_2=k * a,
                   shear_area_3=k * a, contact_radius=r, radius=r, shear_correction=k)


@_frozen
class Braid:
    wires_per_family: int
    radius: float
    length: float
    pitch_angle_deg: float
    wire_radius: float
    interweave: Interweave
    elements_per_wire: int
    material: Material
    shear_correction: float = 1.0

    # the paper's symbols
    @property
    def n_w(self):
        return self.wires_per_family

    @property
    def n_wires(self):
        return 2 * self.wires_per_family

    @property
    def r_fd(self):
        return self.radius

    @property
    def l_fd(self):
        return self.length

    @property
    def pitch_angle_rad(self):
        return math.radians(self.pitch_angle_deg)

    beta_fd = pitch_angle_rad

    @property
    def r_w(self):
        return self.wire_radius

    @property
    def A_p(self):
        return self.interweave.amplitude

    @property
    def n_if(self):
        return self.interweave.every

    @property
    def turns(self):
        """l_fd tan β / (2π r_fd): turns of one wire about the axis."""
        return self.length * math.tan(self.pitch_angle_rad) / (2.0 * math.pi * self.radius)

    @property
    def section(self):
        return _circular(self.wire_radius, self.shear_correction)


@_frozen
class NodeSet:
    """Beam set: ``beam`` and ``at`` (start | end | all | near | axial_window, with ``near``
    or ``axial_window`` holding the value). Braid set: ``braid`` (the selector) and an
    optional ``axial_window``; ``beam`` and ``at`` are None."""
    name: str
    beam: Optional[str] = None
    at: Optional[str] = None
    near: Optional[Vec3] = None
    axial_window: Optional[Tuple[float, float]] = None
    braid: Optional[str] = None

    @property
    def kind(self):
        return "braid" if self.braid is not None else "beam"


@_frozen
class Axis:
    start: Vec3
    direction: Vec3       # unit vector (normalized by the parser)


@_frozen
class Boundary:
    set: str
    fix: Tuple[str, ...] = ()                               # DOF_NAMES subset, canonical order
    displace: Optional[Tuple[Optional[float], ...]] = None  # None entries: not prescribed
    rotate: Optional[Tuple[Optional[float], ...]] = None
    frame: str = "global"
    axis: Optional[Axis] = None                             # local frame only (resolved)


@_frozen
class Load:
    set: str
    force: Optional[Vec3] = None
    moment: Optional[Vec3] = None


@_frozen
class Penalty:
    """Penalty parameter linear in the load factor λ: start at λ=0, end at λ=1."""
    start: float
    end: float

    def at(self, lam):
        return self.start + (self.end - self.start) * lam

    @property
    def constant(self):
        return self.start == self.end


@_frozen
class LineContact:
    shift_angles: Tuple[float, float]  # degrees: line contact below the first, point above the second
    gauss_points: int  # per element of the first beam of a pair
    penalty_factor: float  # line penalty = factor × ε_p per element length


@_frozen
class BeamToBeam:
    penalty: Penalty
    law: str
    history_normal: bool
    candidates: str
    search: str
    search_margin: float
    exclude_neighbours: int
    min_angle: float  # degrees
    regularization: float  # g0 of the linear_quadratic law, mm
    # None: point contact only
    line_contact: Optional[LineContact] = field(default=None, metadata={"compared_when_set": True})


@_frozen
class BeamToSurface:
    surface: str
    penalty: Penalty
    gauss_points: int
    law: str  # penalty law, fdpetsc.penalty_laws.LAWS
    regularization: float  # g0 of the linear_quadratic law, mm


@_frozen
class Contact:
    beam_to_beam: Optional[BeamToBeam] = None
    beam_to_surface: Optional[BeamToSurface] = None


@_frozen
class NoMotion:
    type: str = "none"


@_frozen
class UniformMotion:
    final_inner_radius: float
    type: str = "uniform"


@_frozen
class CrimpFrontMotion:
    """A compression front of width ``front_width`` travelling along the axis; the radius
    field itself is ``fdpetsc.surface.motions`` (docs/surface.md)."""
    final_inner_radius: float
    front_width: float
    front_start: Optional[float] = None  # front centre at λ = 0 (default −4 w, before X = 0)
    front_end: Optional[float] = None    # front centre at λ = 1 (default L + 4 w)
    type: str = "crimp_front"

@_frozen
class Segment:
    center: float      # axial coordinate ξ along the tube axis from axis.start, mm
    radius: float      # target inner radius, mm


@_frozen
class StepwiseMotion:
    """The paper's stepwise compression; the radius field itself is
    ``fdpetsc.surface.motions`` (docs/surface.md)."""
    segments: Tuple[Segment, ...]
    transition: float
    k_t: float
    lambda_shift: float
    k_x: float
    plateau: Optional[float] = None
    type: str = "stepwise"
    # Added after checkpoints existed: a restart compares it only when it is set.
    rounding: float = field(default=0.0, metadata={"compared_when_set": True})

Motion = Union[NoMotion, UniformMotion, CrimpFrontMotion, StepwiseMotion]


@_frozen
class Tube:
    name: str
    axis: Axis
    length: float
    inner_radius: float
    thickness: float
    motion: Motion
    type: str = "tube"

@_frozen
class PositionalCoupling:
    penalty: float
    between: Optional[Tuple[str, str]] = None
    pairs: Optional[str] = None          # "coinciding_wire_ends"
    tolerance: Optional[float] = None    # mm, pairs only (resolved)
    type: str = "positional"


@_frozen
class Stabilization:
    damping: float           # c, N/mm² per unit of pseudo-time (fdpetsc/stabilization.py)
    relaxation_steps: int    # repeats of a step with c / 10 each
    relax: str = "every_step"  # "every_step" or "final" (only the step reaching λ = 1)
    # Drag accepted before λ = 1, relative to the convergence test's force scale (None: the
    # convergence test itself)
    relaxation_tolerance: Optional[float] = None
    # Adaptive damping: the largest c (None: c stays ``damping``) and its factor per change
    max_damping: Optional[float] = None
    damping_factor: Optional[float] = None
    # "step" (c per load step) or "load_factor" (c per unit of λ); compared only when set, so
    # that the checkpoints of earlier runs keep their solver digest
    pseudo_time: str = field(default="step", metadata={"compared_when_set": True})
    # β: the reference shifted by β × the last step's motion
    momentum: float = field(default=0.0, metadata={"compared_when_set": True})


@_frozen
class Solver:
    steps: int
    min_step: float
    max_step: float
    cut_factor: float
    max_cuts: int
    grow_factor: float
    easy_iterations: int
    max_iterations: int
    rtol: float
    atol: float
    stol: float
    line_search: str
    petsc_options: FrozenMap      # option name without '-' → string value or None (flag)
    max_increment: Optional[float] = None  # mm per Newton iteration (None: unlimited)
    max_gap_change: Optional[float] = None  # mm of contact gap per Newton iteration (None: unlimited)
    # Depth into the force range a point outside it may enter per iteration, fraction of it
    max_range_entry: Optional[float] = None
    stabilization: Optional[Stabilization] = None  # None: no viscous stabilization
    # rtol of the steps before λ = 1 (None: rtol)
    path_rtol: Optional[float] = field(default=None, metadata={"compared_when_set": True})


@_frozen
class Monitor:
    name: str
    set: str
    quantity: str


@_frozen
class Output:
    dir: Path                     # absolute
    every: int
    vtu: bool
    hdf5: bool
    monitors: Tuple[Monitor, ...]


@_frozen
class Scene:
    beams: Tuple[Beam, ...]
    braid: Optional[Braid]
    node_sets: FrozenMap          # name → NodeSet
    boundary: Tuple[Boundary, ...]
    loads: Tuple[Load, ...]
    contact: Contact
    surfaces: FrozenMap           # name → Tube
    couplings: Tuple[PositionalCoupling, ...]
    solver: Solver
    output: Output
    title: Optional[str] = None
    source: Optional[Path] = None  # the scene file, None for a dict
    base_dir: Path = field(default_factory=Path.cwd)
    overrides: Tuple[Tuple[str, object], ...] = ()  # (key path, value) set on the command line


# ----------------------------------- parsing -------------------------------------------


def _opt(d, key, default_key):
    return d[key] if key in d else _d(default_key)


def _parse_material(v, p):
    mapping(v, p)
    keys(v, p, ("E", "nu", "G"), required=("E",))
    E = number(v["E"], join(p, "E"), gt=0)
    if ("nu" in v) == ("G" in v):
        raise SceneError(p, "give exactly one of nu or G" +
                         (" (got both)" if "nu" in v else " (got neither)"))
    if "nu" in v:
        nu = number(v["nu"], join(p, "nu"), ge=0, lt=0.5)
        G = E / (2.0 * (1.0 + nu))
    else:
        G = number(v["G"], join(p, "G"), gt=0)
        nu = E / (2.0 * G) - 1.0
        if not 0.0 <= nu < 0.5:
            raise SceneError(join(p, "G"), f"implies nu = E/(2G) - 1 = {nu:.6g}, outside "
                                           f"[0, 0.5): need E/3 < G <= E/2 (got G={G!r}, E={E!r})")
    return Material(E=E, G=G, nu=nu)


_GENERAL = ("area", "inertia_2", "inertia_3", "torsion", "shear_area_2", "shear_area_3")


def _parse_section(v, p):
    mapping(v, p)
    if "radius" in v:
        for k in _GENERAL + ("contact_radius",):
            if k in v:
                raise SceneError(join(p, k), "cannot be combined with radius: give either "
                                             "radius or the general section properties")
        keys(v, p, ("radius", "shear_correction"))
        r = number(v["radius"], join(p, "radius"), gt=0)
        k = number(_opt(v, "shear_correction", "beams[].section.shear_correction"),
                   join(p, "shear_correction"), gt=0)
        return _circular(r, k)
    if not any(k in v for k in _GENERAL):
        keys(v, p, ("radius", "shear_correction") + _GENERAL + ("contact_radius",))
        raise SceneError(p, "needs either radius or all of " + ", ".join(_GENERAL))
    keys(v, p, _GENERAL + ("contact_radius",), required=_GENERAL)
    vals = {k: number(v[k], join(p, k), gt=0) for k in _GENERAL}
    if "contact_radius" in v:
        cr = number(v["contact_radius"], join(p, "contact_radius"), gt=0)
    else:
        cr = math.sqrt(vals["area"] / math.pi)
    return Section(contact_radius=cr, **vals)


def _unit(v):
    """v / |v| for a nonzero vector, scaled first so that |v|² cannot under- or overflow."""
    big = max(abs(x) for x in v)
    n = math.sqrt(sum((x / big) ** 2 for x in v))
    return tuple(x / big / n for x in v)


def _parse_curve(v, p):
    mapping(v, p)
    if "type" not in v:
        raise SceneError(join(p, "type"), "required key is missing "
                                          "(line | arc | helix | points)")
    kind = choice(v["type"], join(p, "type"), ("line", "arc", "helix", "points"))
    if kind == "line":
        keys(v, p, ("type", "start", "end"), required=("start", "end"))
        a, b = vector(v["start"], join(p, "start")), vector(v["end"], join(p, "end"))
        if a == b:
            raise SceneError(join(p, "end"), f"coincides with start {list(a)}")
        return LineCurve(start=a, end=b)
    if kind == "arc":
        keys(v, p, ("type", "center", "start", "normal", "angle"),
             required=("center", "start", "normal", "angle"))
        c = vector(v["center"], join(p, "center"))
        s = vector(v["start"], join(p, "start"))
        n = vector(v["normal"], join(p, "normal"), nonzero=True)
        ang = number(v["angle"], join(p, "angle"))
        if ang == 0.0 or abs(ang) > 360.0:
            raise SceneError(join(p, "angle"), f"must be nonzero with |angle| <= 360 degrees "
                                               f"(got {ang!r})")
        r = [si - ci for si, ci in zip(s, c)]
        d = sum(ri * ni for ri, ni in zip(r, _unit(n)))
        perp = math.sqrt(max(sum(x * x for x in r) - d * d, 0.0))
        if perp <= 1e-12 * max(1.0, math.sqrt(sum(x * x for x in r))):
            raise SceneError(join(p, "start"), "lies on the arc's axis (center + t normal): "
                                               "the radius is zero")
        return ArcCurve(center=c, start=s, normal=n, angle_deg=ang)
    if kind == "helix":
        keys(v, p, ("type", "radius", "pitch_angle", "length", "phase"),
             required=("radius", "pitch_angle", "length"))
        return HelixCurve(
            radius=number(v["radius"], join(p, "radius"), gt=0),
            pitch_angle_deg=number(v["pitch_angle"], join(p, "pitch_angle"), ge=0, lt=90),
            length=number(v["length"], join(p, "length"), gt=0),
            phase_deg=number(_opt(v, "phase", "beams[].curve.phase"), join(p, "phase")))
    keys(v, p, ("type", "points"), required=("points",))
    pts = v["points"]
    pp = join(p, "points")
    if not isinstance(pts, (list, tuple)) or len(pts) < 2:
        raise SceneError(pp, "must be a list of at least 2 points [x, y, z]")
    pts = tuple(vector(x, index(pp, i)) for i, x in enumerate(pts))
    for i in range(1, len(pts)):
        if pts[i] == pts[i - 1]:
            raise SceneError(index(pp, i), f"coincides with the previous point {list(pts[i])}")
    return PointsCurve(points=pts)


def _parse_beams(v, p):
    if not isinstance(v, (list, tuple)):
        raise SceneError(p, "must be a list of beams")
    out, seen = [], {}
    for i, b in enumerate(v):
        bp = index(p, i)
        mapping(b, bp)
        keys(b, bp, ("name", "curve", "elements", "section", "material"),
             required=("name", "curve", "elements", "section", "material"))
        nm = name(b["name"], join(bp, "name"))
        if nm in seen:
            raise SceneError(join(bp, "name"), f"duplicate beam name '{nm}' "
                                               f"(also {index(p, seen[nm])}.name)")
        seen[nm] = i
        out.append(Beam(name=nm, curve=_parse_curve(b["curve"], join(bp, "curve")),
                        elements=integer(b["elements"], join(bp, "elements"), ge=1),
                        section=_parse_section(b["section"], join(bp, "section")),
                        material=_parse_material(b["material"], join(bp, "material"))))
    return tuple(out)


def _parse_braid(v, p):
    mapping(v, p)
    req = ("wires_per_family", "radius", "length", "pitch_angle", "wire_radius",
           "elements_per_wire", "material")
    keys(v, p, req + ("interweave", "shear_correction"), required=req)
    r = number(v["radius"], join(p, "radius"), gt=0)
    rw = number(v["wire_radius"], join(p, "wire_radius"), gt=0)
    if rw >= r:
        raise SceneError(join(p, "wire_radius"), f"must be < braid radius {r!r} (got {rw!r})")
    ip = join(p, "interweave")
    iw = v.get("interweave", {})
    mapping(iw, ip)
    keys(iw, ip, ("amplitude", "every", "allowed_overlap"))
    amp = number(iw.get("amplitude", rw), join(ip, "amplitude"), ge=0)
    if amp >= r:
        raise SceneError(join(ip, "amplitude"), f"must be < braid radius {r!r} (got {amp!r})")
    every = integer(_opt(iw, "every", "braid.interweave.every"), join(ip, "every"), ge=1,
                    le=MAX_INTERWEAVE_EVERY)
    ov = number(_opt(iw, "allowed_overlap", "braid.interweave.allowed_overlap"),
                join(ip, "allowed_overlap"), ge=0)
    if ov >= 2 * rw:
        raise SceneError(join(ip, "allowed_overlap"),
                         f"must be < 2 wire_radius = {2 * rw!r} (got {ov!r})")
    return Braid(
        wires_per_family=integer(v["wires_per_family"], join(p, "wires_per_family"), ge=2),
        radius=r,
        length=number(v["length"], join(p, "length"), gt=0),
        pitch_angle_deg=number(v["pitch_angle"], join(p, "pitch_angle"), gt=0, lt=90),
        wire_radius=rw,
        interweave=Interweave(amplitude=amp, every=every, allowed_overlap=ov),
        elements_per_wire=integer(v["elements_per_wire"], join(p, "elements_per_wire"), ge=1),
        material=_parse_material(v["material"], join(p, "material")),
        shear_correction=number(_opt(v, "shear_correction", "braid.shear_correction"),
                                join(p, "shear_correction"), gt=0))


def _window(v, p):
    w = vector(v, p, n=2)
    if not w[0] < w[1]:
        raise SceneError(p, f"must be [a, b] with a < b (got {list(w)})")
    return w


def _parse_node_sets(v, p, beams, braid):
    mapping(v, p)
    out = {}
    beam_names = [b.name for b in beams]
    for nm, s in v.items():
        sp = join(p, nm)
        name(nm, sp)
        mapping(s, sp)
        if "braid" in s and "beam" in s:
            raise SceneError(sp, "give either beam or braid, not both")
        if "braid" in s:
            keys(s, sp, ("braid", "axial_window"))
            sel = choice(s["braid"], join(sp, "braid"), BRAID_SELECTORS)
            if braid is None:
                raise SceneError(join(sp, "braid"), "the scene has no braid")
            win = _window(s["axial_window"], join(sp, "axial_window")) \
                if "axial_window" in s else None
            out[nm] = NodeSet(name=nm, braid=sel, axial_window=win)
            continue
        if "beam" not in s:
            keys(s, sp, ("beam", "at", "braid", "axial_window"))
            raise SceneError(sp, "needs beam (with at) or braid")
        keys(s, sp, ("beam", "at"), required=("at",))
        bn = string(s["beam"], join(sp, "beam"))
        if bn not in beam_names:
            raise SceneError(join(sp, "beam"), _undefined("beam", bn, beam_names))
        at, ap = s["at"], join(sp, "at")
        if isinstance(at, dict):
            mapping(at, ap)
            if len(at) != 1:
                raise SceneError(ap, "must be start, end, all, {near: [x, y, z]} or "
                                     "{axial_window: [a, b]}")
            keys(at, ap, ("near", "axial_window"))
            if "near" in at:
                out[nm] = NodeSet(name=nm, beam=bn, at="near",
                                  near=vector(at["near"], join(ap, "near")))
            else:
                w = _window(at["axial_window"], join(ap, "axial_window"))
                if w[0] < 0:
                    raise SceneError(join(ap, "axial_window"),
                                     f"arc-length window must start at >= 0 (got {list(w)})")
                out[nm] = NodeSet(name=nm, beam=bn, at="axial_window", axial_window=w)
        else:
            out[nm] = NodeSet(name=nm, beam=bn, at=choice(at, ap, ("start", "end", "all")))
    return FrozenMap(out)


def _undefined(what, nm, known):
    import difflib
    close = difflib.get_close_matches(nm, list(known), n=1, cutoff=0.6)
    hint = f" (did you mean '{close[0]}'?)" if close else ""
    have = ", ".join(known) if known else "none"
    return f"no {what} named '{nm}'{hint}; defined: {have}"


def _set_ref(v, p, sets):
    nm = string(v, p)
    if nm not in sets:
        raise SceneError(p, _undefined("node set", nm, list(sets)))
    return nm


def _parse_axis(v, p):
    mapping(v, p)
    keys(v, p, ("start", "direction"), required=("start", "direction"))
    s = vector(v["start"], join(p, "start"))
    d = vector(v["direction"], join(p, "direction"), nonzero=True)
    return Axis(start=s, direction=_unit(d))


_BRAID_AXIS = Axis(start=(0.0, 0.0, 0.0), direction=(0.0, 0.0, 1.0))


def _parse_boundary(v, p, sets):
    if not isinstance(v, (list, tuple)):
        raise SceneError(p, "must be a list of {set, fix | displace | rotate} entries")
    out, taken = [], {}
    for i, b in enumerate(v):
        bp = index(p, i)
        mapping(b, bp)
        keys(b, bp, ("set", "fix", "displace", "rotate", "frame", "axis"), required=("set",))
        st = _set_ref(b["set"], join(bp, "set"), sets)
        if not any(k in b for k in ("fix", "displace", "rotate")):
            raise SceneError(bp, "needs at least one of fix, displace, rotate")
        comps = {}
        fix = ()
        if "fix" in b:
            fp, f = join(bp, "fix"), b["fix"]
            if f == "all":
                fix = DOF_NAMES
            elif isinstance(f, (list, tuple)) and f:
                for j, c in enumerate(f):
                    choice(c, index(fp, j), DOF_NAMES)
                    if c in f[:j]:
                        raise SceneError(index(fp, j), f"'{c}' is listed twice")
                fix = tuple(c for c in DOF_NAMES if c in f)
            else:
                raise SceneError(fp, "must be 'all' or a non-empty list of "
                                     + ", ".join(DOF_NAMES))
            comps.update({c: fp for c in fix})
        vals = {}
        for key, names in (("displace", ("x", "y", "z")), ("rotate", ("rx", "ry", "rz"))):
            if key not in b:
                vals[key] = None
                continue
            kp = join(bp, key)
            vec = vector(b[key], kp, nullable=True)
            if all(x is None for x in vec):
                raise SceneError(kp, "prescribes nothing (all entries null)")
            for c, x in zip(names, vec):
                if x is not None:
                    if c in comps:
                        raise SceneError(kp, f"component {c} is also fixed by {comps[c]}")
                    comps[c] = kp
            vals[key] = vec
        frame = choice(_opt(b, "frame", "boundary[].frame"), join(bp, "frame"),
                       ("global", "local"))
        if vals["rotate"] is not None:
            rp = join(bp, "rotate")
            if any(x is None for x in vals["rotate"]):
                raise SceneError(rp, "a finite rotation is prescribed as a whole: give all three "
                                     "components (rx, ry, rz; 0 where there is none)")
            if frame != "global":
                raise SceneError(rp, "prescribed rotations act in the global frame (frame: global)")
        axis = None
        if "axis" in b:
            if frame != "local":
                raise SceneError(join(bp, "axis"), "only meaningful with frame: local")
            axis = _parse_axis(b["axis"], join(bp, "axis"))
        elif frame == "local":
            axis = _BRAID_AXIS
        for c, kp in comps.items():
            prev = taken.get((st, frame, c))
            if prev is not None:
                raise SceneError(kp, f"component {c} of set '{st}' is already prescribed by "
                                     f"{prev}")
            taken[(st, frame, c)] = bp
        out.append(Boundary(set=st, fix=fix, displace=vals["displace"], rotate=vals["rotate"],
                            frame=frame, axis=axis))
    return tuple(out)


def _parse_loads(v, p, sets):
    if not isinstance(v, (list, tuple)):
        raise SceneError(p, "must be a list of {set, force | moment} entries")
    out = []
    for i, ld in enumerate(v):
        lp = index(p, i)
        mapping(ld, lp)
        keys(ld, lp, ("set", "force", "moment"), required=("set",))
        st = _set_ref(ld["set"], join(lp, "set"), sets)
        if "force" not in ld and "moment" not in ld:
            raise SceneError(lp, "needs force or moment")
        out.append(Load(set=st,
                        force=vector(ld["force"], join(lp, "force")) if "force" in ld else None,
                        moment=vector(ld["moment"], join(lp, "moment"))
                        if "moment" in ld else None))
    return tuple(out)


def _parse_penalty(v, p):
    if isinstance(v, dict):
        keys(v, p, ("start", "end"), required=("start", "end"))
        return Penalty(start=number(v["start"], join(p, "start"), gt=0),
                       end=number(v["end"], join(p, "end"), gt=0))
    x = number(v, p, gt=0)
    return Penalty(start=x, end=x)


def _contact_radius_max(beams, braid):
    rs = [b.section.contact_radius for b in beams]
    if braid is not None:
        rs.append(braid.wire_radius)
    return max(rs)


def _parse_law(c, q, D, beams, braid):
    """``law`` and ``regularization`` (g0 of linear_quadratic) of a contact section."""
    return {"law": choice(_opt(c, "law", D + "law"), join(q, "law"), ("linear", "linear_quadratic")),
            "regularization": (number(c["regularization"], join(q, "regularization"), gt=0)
                               if "regularization" in c else
                               _d(D + "regularization_factor")
                               * _contact_radius_max(beams, braid))}


def _parse_line_contact(v, p, min_angle):
    mapping(v, p)
    keys(v, p, ("shift_angles", "gauss_points", "penalty_factor"))
    D = "contact.beam_to_beam.line_contact."
    a1, a2 = vector(_opt(v, "shift_angles", D + "shift_angles"), join(p, "shift_angles"), n=2)
    if not min_angle <= a1 < a2 <= 90:
        # below min_angle point contact is off, so line contact must take over from there
        raise SceneError(join(p, "shift_angles"), f"must satisfy min_angle ({min_angle:g}) "
                                                  f"≤ first < second ≤ 90 (got [{a1:g}, {a2:g}])")
    return LineContact(
        shift_angles=(a1, a2),
        gauss_points=integer(_opt(v, "gauss_points", D + "gauss_points"),
                             join(p, "gauss_points"), ge=1, le=MAX_GAUSS_POINTS),
        penalty_factor=number(_opt(v, "penalty_factor", D + "penalty_factor"),
                              join(p, "penalty_factor"), gt=0))


def _parse_contact(v, p, beams, braid, surfaces):
    mapping(v, p)
    keys(v, p, ("beam_to_beam", "beam_to_surface"))
    bb = bs = None
    if "beam_to_beam" in v:
        q = join(p, "beam_to_beam")
        c = mapping(v["beam_to_beam"], q)
        keys(c, q, ("penalty", "law", "history_normal", "candidates", "search",
                    "search_margin", "exclude_neighbours", "min_angle", "regularization",
                    "line_contact"),
             required=("penalty",))
        D = "contact.beam_to_beam."
        cand = choice(_opt(c, "candidates", D + "candidates"), join(q, "candidates"),
                      ("all", "opposite_families"))
        if cand == "opposite_families" and braid is None:
            raise SceneError(join(q, "candidates"), "opposite_families needs a braid")
        if "search_margin" in c:
            margin = number(c["search_margin"], join(q, "search_margin"), ge=0)
        else:
            margin = _d(D + "search_margin_factor") * _contact_radius_max(beams, braid)
        bb = BeamToBeam(
            penalty=_parse_penalty(c["penalty"], join(q, "penalty")),
            **_parse_law(c, q, D, beams, braid),
            history_normal=boolean(_opt(c, "history_normal", D + "history_normal"),
                                   join(q, "history_normal")),
            candidates=cand,
            search=choice(_opt(c, "search", D + "search"), join(q, "search"),
                          ("per_step",)),
            search_margin=margin,
            exclude_neighbours=integer(_opt(c, "exclude_neighbours", D + "exclude_neighbours"),
                                       join(q, "exclude_neighbours"), ge=0),
            min_angle=number(_opt(c, "min_angle", D + "min_angle"), join(q, "min_angle"),
                             ge=0, lt=90))
        line = _opt(c, "line_contact", D + "line_contact")
        if line is not None:
            bb = replace(bb, line_contact=_parse_line_contact(
                line, join(q, "line_contact"), bb.min_angle))
    if "beam_to_surface" in v:
        q = join(p, "beam_to_surface")
        c = mapping(v["beam_to_surface"], q)
        keys(c, q, ("surface", "penalty", "gauss_points", "law", "regularization"),
             required=("surface", "penalty"))
        sn = string(c["surface"], join(q, "surface"))
        if sn not in surfaces:
            raise SceneError(join(q, "surface"), _undefined("surface", sn, list(surfaces)))
        bs = BeamToSurface(
            surface=sn, penalty=_parse_penalty(c["penalty"], join(q, "penalty")),
            **_parse_law(c, q, "contact.beam_to_surface.", beams, braid),
            gauss_points=integer(_opt(c, "gauss_points", "contact.beam_to_surface.gauss_points"),
                                 join(q, "gauss_points"), ge=1, le=MAX_GAUSS_POINTS))
    return Contact(beam_to_beam=bb, beam_to_surface=bs)


def _parse_motion(v, p, r0, length):
    mapping(v, p)
    if "type" not in v:
        raise SceneError(join(p, "type"), "required key is missing "
                                          "(none | uniform | crimp_front | stepwise)")
    kind = choice(v["type"], join(p, "type"), ("none", "uniform", "crimp_front", "stepwise"))
    if kind == "none":
        keys(v, p, ("type",))
        return NoMotion()
    if kind == "uniform":
        keys(v, p, ("type", "final_inner_radius"), required=("final_inner_radius",))
        return UniformMotion(final_inner_radius=number(
            v["final_inner_radius"], join(p, "final_inner_radius"), gt=0))
    if kind == "crimp_front":
        keys(v, p, ("type", "final_inner_radius", "front_width", "front_start", "front_end"),
             required=("final_inner_radius", "front_width"))
        ends = {k: number(v[k], join(p, k)) for k in ("front_start", "front_end") if k in v}
        if len(ends) == 2 and not ends["front_end"] > ends["front_start"]:
            raise SceneError(join(p, "front_end"), "must be > front_start (the front moves along "
                                                   "the axis direction)")
        return CrimpFrontMotion(
            final_inner_radius=number(v["final_inner_radius"], join(p, "final_inner_radius"),
                                      gt=0),
            front_width=number(v["front_width"], join(p, "front_width"), gt=0), **ends)
    D = "surfaces.*.motion(stepwise)."
    keys(v, p, ("type", "segments", "plateau", "transition", "k_t", "lambda_shift", "k_x",
                "rounding"), required=("segments", "transition"))
    sp = join(p, "segments")
    segs = v["segments"]
    if not isinstance(segs, (list, tuple)) or not segs:
        raise SceneError(sp, "must be a non-empty list of {center, radius}")
    out = []
    for i, s in enumerate(segs):
        q = index(sp, i)
        mapping(s, q)
        keys(s, q, ("center", "radius"), required=("center", "radius"))
        c = number(s["center"], join(q, "center"), ge=0, le=length)
        if out and not c > out[-1].center:
            raise SceneError(join(q, "center"), f"segment centers must increase (got {c!r} "
                                                f"after {out[-1].center!r})")
        out.append(Segment(center=c, radius=number(s["radius"], join(q, "radius"), gt=0)))
    tr = number(v["transition"], join(p, "transition"), ge=0)
    gaps = [b.center - a.center for a, b in zip(out[:-1], out[1:])]
    if gaps and tr > min(gaps):
        raise SceneError(join(p, "transition"), f"must be <= the smallest distance between "
                                                f"segment centers {min(gaps)!r} (got {tr!r})")
    pl = _opt(v, "plateau", D + "plateau")
    if pl is not None:
        pl = number(pl, join(p, "plateau"), gt=0)
    k_x = number(v["k_x"], join(p, "k_x")) if "k_x" in v else 20.0 / length
    k_t = number(_opt(v, "k_t", D + "k_t"), join(p, "k_t"), gt=0)
    rounding = number(_opt(v, "rounding", D + "rounding"), join(p, "rounding"), ge=0)
    if rounding > 0.5 * tr:
        raise SceneError(join(p, "rounding"), f"must be <= transition / 2 = {0.5 * tr!r} "
                                              f"(got {rounding!r})")
    return StepwiseMotion(segments=tuple(out), transition=tr, plateau=pl, k_t=k_t,
                          lambda_shift=number(_opt(v, "lambda_shift", D + "lambda_shift"),
                                              join(p, "lambda_shift")),
                          k_x=k_x, rounding=rounding)


def _parse_surfaces(v, p):
    mapping(v, p)
    out = {}
    for nm, s in v.items():
        sp = join(p, nm)
        name(nm, sp)
        mapping(s, sp)
        if "type" not in s:
            raise SceneError(join(sp, "type"), "required key is missing (tube)")
        choice(s["type"], join(sp, "type"), ("tube",))
        keys(s, sp, ("type", "axis", "length", "inner_radius", "thickness", "motion"),
             required=("axis", "length", "inner_radius", "thickness"))
        length = number(s["length"], join(sp, "length"), gt=0)
        r0 = number(s["inner_radius"], join(sp, "inner_radius"), gt=0)
        motion = _parse_motion(s["motion"], join(sp, "motion"), r0, length) \
            if "motion" in s else NoMotion()
        out[nm] = Tube(name=nm, axis=_parse_axis(s["axis"], join(sp, "axis")), length=length,
                       inner_radius=r0,
                       thickness=number(s["thickness"], join(sp, "thickness"), gt=0),
                       motion=motion)
    return FrozenMap(out)


def _parse_couplings(v, p, sets, beams, braid):
    if not isinstance(v, (list, tuple)):
        raise SceneError(p, "must be a list of couplings")
    out = []
    for i, c in enumerate(v):
        cp = index(p, i)
        mapping(c, cp)
        if "type" not in c:
            raise SceneError(join(cp, "type"), "required key is missing (positional)")
        choice(c["type"], join(cp, "type"), ("positional",))
        keys(c, cp, ("type", "between", "pairs", "penalty", "tolerance"),
             required=("penalty",))
        pen = number(c["penalty"], join(cp, "penalty"), gt=0)
        if ("between" in c) == ("pairs" in c):
            raise SceneError(cp, "give exactly one of between or pairs")
        if "between" in c:
            if "tolerance" in c:
                raise SceneError(join(cp, "tolerance"), "only meaningful with pairs")
            bp = join(cp, "between")
            bw = c["between"]
            if not isinstance(bw, (list, tuple)) or len(bw) != 2:
                raise SceneError(bp, "must be a list of two node set names [set_a, set_b]")
            a = _set_ref(bw[0], index(bp, 0), sets)
            b = _set_ref(bw[1], index(bp, 1), sets)
            if a == b:
                raise SceneError(index(bp, 1), f"couples set '{a}' with itself")
            out.append(PositionalCoupling(penalty=pen, between=(a, b)))
        else:
            pr = choice(c["pairs"], join(cp, "pairs"), ("coinciding_wire_ends",))
            if "tolerance" in c:
                tol = number(c["tolerance"], join(cp, "tolerance"), gt=0)
            else:
                tol = _d("couplings[].tolerance_factor") * _contact_radius_max(beams, braid)
            out.append(PositionalCoupling(penalty=pen, pairs=pr, tolerance=tol))
    return tuple(out)


def _parse_solver(v, p):
    mapping(v, p)
    D = "solver."
    keys(v, p, ("steps", "min_step", "max_step", "cut_factor", "max_cuts", "grow_factor",
                "easy_iterations", "max_iterations", "rtol", "atol", "stol", "line_search",
                "max_increment", "max_gap_change", "max_range_entry", "stabilization",
                "petsc_options", "path_rtol"))

    def g(k):
        return _opt(v, k, D + k)
    steps = integer(g("steps"), join(p, "steps"), ge=1)
    min_step = number(g("min_step"), join(p, "min_step"), gt=0, le=1)
    if "max_step" in v:
        max_step = number(v["max_step"], join(p, "max_step"), gt=0, le=1)
    else:
        max_step = min(1.0, 4.0 / steps)
    if not min_step <= 1.0 / steps:
        raise SceneError(join(p, "min_step"), f"must be <= the initial step 1/steps = "
                                              f"{1.0 / steps!r} (got {min_step!r})")
    if not max_step >= 1.0 / steps:
        raise SceneError(join(p, "max_step"), f"must be >= the initial step 1/steps = "
                                              f"{1.0 / steps!r} (got {max_step!r})")
    rtol = number(g("rtol"), join(p, "rtol"), ge=0, lt=1)
    path_rtol = None
    if "path_rtol" in v:
        path_rtol = number(v["path_rtol"], join(p, "path_rtol"), gt=0, lt=1)
        if path_rtol < rtol:
            raise SceneError(join(p, "path_rtol"), f"must be >= rtol = {rtol!r} (got "
                                                   f"{path_rtol!r})")
    opts = dict(_d(D + "petsc_options"))
    op = join(p, "petsc_options")
    for k, x in mapping(v.get("petsc_options", {}), op).items():
        kk = k.lstrip("-")
        if not kk or not re.match(r"^[A-Za-z0-9_]+$", kk):
            raise SceneError(join(op, k), "is not a PETSc option name")
        if x is None:
            opts[kk] = None
        elif isinstance(x, bool):
            opts[kk] = "true" if x else "false"
        elif isinstance(x, (int, float, str)):
            opts[kk] = str(x)
        else:
            raise SceneError(join(op, k), f"must be a string, number, boolean or null "
                                          f"(got {type(x).__name__})")
    return Solver(
        steps=steps, min_step=min_step, max_step=max_step,
        cut_factor=number(g("cut_factor"), join(p, "cut_factor"), gt=0, lt=1),
        max_cuts=integer(g("max_cuts"), join(p, "max_cuts"), ge=0),
        grow_factor=number(g("grow_factor"), join(p, "grow_factor"), ge=1),
        easy_iterations=integer(g("easy_iterations"), join(p, "easy_iterations"), ge=0),
        max_iterations=integer(g("max_iterations"), join(p, "max_iterations"), ge=1),
        rtol=rtol, path_rtol=path_rtol,
        atol=number(g("atol"), join(p, "atol"), ge=0),
        stol=number(g("stol"), join(p, "stol"), ge=0, lt=1),
        line_search=choice(g("line_search"), join(p, "line_search"), ("bt", "basic", "l2", "cp")),
        max_increment=(number(v["max_increment"], join(p, "max_increment"), gt=0)
                       if "max_increment" in v else None),
        max_gap_change=(number(v["max_gap_change"], join(p, "max_gap_change"), gt=0)
                        if "max_gap_change" in v else None),
        max_range_entry=(number(v["max_range_entry"], join(p, "max_range_entry"), gt=0, le=1)
                         if "max_range_entry" in v else None),
        stabilization=(_parse_stabilization(v["stabilization"], join(p, "stabilization"))
                       if "stabilization" in v else None),
        petsc_options=FrozenMap(opts))


def _parse_stabilization(v, p):
    mapping(v, p)
    keys(v, p, ("damping", "relaxation_steps", "relax", "relaxation_tolerance", "max_damping",
                "damping_factor", "pseudo_time", "momentum"), required=("damping",))
    damping = number(v["damping"], join(p, "damping"), gt=0)
    max_damping = factor = None
    if "max_damping" in v:
        max_damping = number(v["max_damping"], join(p, "max_damping"), gt=damping)
        factor = number(_opt(v, "damping_factor", "solver.stabilization.damping_factor"),
                        join(p, "damping_factor"), gt=1)
    elif "damping_factor" in v:
        raise SceneError(join(p, "damping_factor"), "needs max_damping (adaptive damping)")
    return Stabilization(
        damping=damping, max_damping=max_damping, damping_factor=factor,
        pseudo_time=choice(_opt(v, "pseudo_time", "solver.stabilization.pseudo_time"),
                           join(p, "pseudo_time"), ("step", "load_factor")),
        momentum=number(_opt(v, "momentum", "solver.stabilization.momentum"),
                        join(p, "momentum"), ge=0, lt=1),
        relaxation_steps=integer(_opt(v, "relaxation_steps", "solver.stabilization.relaxation_steps"),
                                 join(p, "relaxation_steps"), ge=0),
        relax=choice(_opt(v, "relax", "solver.stabilization.relax"), join(p, "relax"),
                     ("every_step", "final")),
        relaxation_tolerance=(number(v["relaxation_tolerance"], join(p, "relaxation_tolerance"),
                                     gt=0, lt=1)
                              if "relaxation_tolerance" in v else None))


def _parse_output(v, p, sets, base_dir, stem, has_contact):
    mapping(v, p)
    keys(v, p, ("dir", "every", "vtu", "hdf5", "monitors"))
    d = Path(string(v["dir"], join(p, "dir"))) if "dir" in v else Path("out") / stem
    d = Path(os.path.abspath(base_dir / d.expanduser()))
    mons, seen = [], {}
    mp = join(p, "monitors")
    ms = v.get("monitors", [])
    if not isinstance(ms, (list, tuple)):
        raise SceneError(mp, "must be a list of {name, set, quantity}")
    for i, m in enumerate(ms):
        q = index(mp, i)
        mapping(m, q)
        keys(m, q, ("name", "set", "quantity"), required=("name", "set", "quantity"))
        nm = name(m["name"], join(q, "name"))
        if nm in seen:
            raise SceneError(join(q, "name"), f"duplicate monitor name '{nm}' "
                                              f"(also {index(mp, seen[nm])}.name)")
        seen[nm] = i
        st = _set_ref(m["set"], join(q, "set"), sets)
        qt = choice(m["quantity"], join(q, "quantity"), MONITOR_QUANTITIES)
        if qt == "contact_force" and not has_contact:
            raise SceneError(join(q, "quantity"), "contact_force needs a contact section")
        mons.append(Monitor(name=nm, set=st, quantity=qt))
    return Output(dir=d,
                  every=integer(_opt(v, "every", "output.every"), join(p, "every"), ge=1),
                  vtu=boolean(_opt(v, "vtu", "output.vtu"), join(p, "vtu")),
                  hdf5=boolean(_opt(v, "hdf5", "output.hdf5"), join(p, "hdf5")),
                  monitors=tuple(mons))


TOP_KEYS = ("title", "beams", "braid", "node_sets", "boundary", "loads", "contact",
            "surfaces", "couplings", "solver", "output")


def parse_scene(data, base_dir=None, stem="scene", source=None):
    """Validate an already-loaded mapping (what ``yaml.safe_load`` gives) → Scene."""
    mapping(data, "", "a mapping of top-level keys (beams, braid, node_sets, ...)")
    keys(data, "", TOP_KEYS)
    base_dir = Path(base_dir) if base_dir is not None else Path.cwd()
    title = string(data["title"], "title") if data.get("title") is not None else None
    beams = _parse_beams(data["beams"], "beams") if data.get("beams") is not None else ()
    braid = _parse_braid(data["braid"], "braid") if data.get("braid") is not None else None
    if not beams and braid is None:
        raise SceneError("beams", "the scene needs beams (a non-empty list) or a braid")

    def sec(k, default):
        return data[k] if data.get(k) is not None else default
    sets = _parse_node_sets(sec("node_sets", {}), "node_sets", beams, braid)
    surfaces = _parse_surfaces(sec("surfaces", {}), "surfaces")
    boundary = _parse_boundary(sec("boundary", []), "boundary", sets)
    loads = _parse_loads(sec("loads", []), "loads", sets)
    contact = _parse_contact(sec("contact", {}), "contact", beams, braid, surfaces)
    couplings = _parse_couplings(sec("couplings", []), "couplings", sets, beams, braid)
    solver = _parse_solver(sec("solver", {}), "solver")
    if solver.max_range_entry is not None and not any(
            c is not None and c.law == "linear_quadratic"
            for c in (contact.beam_to_beam, contact.beam_to_surface)):
        raise SceneError("solver.max_range_entry", "needs a contact law with a force range "
                         "before contact (contact.*.law: linear_quadratic); the scene has none")
    has_contact = contact.beam_to_beam is not None or contact.beam_to_surface is not None
    output = _parse_output(sec("output", {}), "output", sets, base_dir, stem, has_contact)
    return Scene(beams=beams, braid=braid, node_sets=sets, boundary=boundary, loads=loads,
                 contact=contact, surfaces=surfaces, couplings=couplings, solver=solver,
                 output=output, title=title, source=source, base_dir=base_dir)


# ----------------------------------- YAML ----------------------------------------------


class _Loader(yaml.SafeLoader):
    """SafeLoader with YAML 1.2 floats (``1e7`` is a number) and duplicate-key errors."""


_Loader.yaml_implicit_resolvers = {k: list(v) for k, v in
                                   yaml.SafeLoader.yaml_implicit_resolvers.items()}
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"""),
    list("-+0123456789"))


def _construct_mapping(loader, node, deep=False):
    loader.flatten_mapping(node)
    seen = {}
    for key_node, _ in node.value:
        k = loader.construct_object(key_node, deep=deep)
        try:
            dup = k in seen
        except TypeError:
            dup = False
        if dup:
            m = key_node.start_mark
            raise SceneError("", f"line {m.line + 1}: duplicate key '{k}' (first at line "
                                 f"{seen[k] + 1})")
        try:
            seen[k] = key_node.start_mark.line
        except TypeError:
            pass
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def read_yaml(text, file=None):
    """Parse YAML text with the scene loader (SceneError on invalid YAML)."""
    try:
        return yaml.load(text, Loader=_Loader)
    except SceneError as e:
        e.file = file
        raise
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(e, "problem", None) or str(e)
        raise SceneError("", f"invalid YAML{where}: {problem}", file) from None
    except RecursionError:
        raise SceneError("", "invalid YAML: nested too deeply", file) from None
    except ValueError as e:  # a scalar its tag cannot hold: !!int abc, 2001-13-45, 10**5000
        raise SceneError("", f"invalid YAML: {e}", file) from None


def load_scene(path_or_dict, base_dir=None, overrides=None):
    """Load and validate a scene: a file path (str / PathLike) or an already-parsed dict,
    with ``overrides`` (key path → value, ``fdpetsc run --set``) replacing keys before it is
    validated.

    Relative paths in the scene (output.dir) are resolved against ``base_dir``, which
    defaults to the scene file's folder (for a dict: the current working directory).
    Raises SceneError (first problem found) for any bad input.
    """
    if isinstance(path_or_dict, dict):
        data, stem, source, file = path_or_dict, "scene", None, None
    elif isinstance(path_or_dict, (str, os.PathLike)):
        path = Path(path_or_dict)
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as e:
            reason = getattr(e, "strerror", None) or str(e)
            raise SceneError("", f"cannot read scene file '{path}': {reason}", str(path)) from None
        data = read_yaml(text, str(path))
        if data is None:
            raise SceneError("", f"scene file '{path}' is empty", str(path))
        stem, source, file = path.stem, path.resolve(), str(path)
        base_dir = base_dir if base_dir is not None else source.parent
    else:
        raise SceneError("", f"expected a scene file path or a mapping "
                             f"(got {type(path_or_dict).__name__})")
    try:
        if overrides:
            data = _overridden(data, overrides)
        scene = parse_scene(data, base_dir=base_dir, stem=stem, source=source)
    except SceneError as e:
        if overrides and any(e.path == k or e.path.startswith((f"{k}.", f"{k}["))
                             for k in overrides):
            raise SceneError(e.path, f"{e.message} (set by --set)", file) from None
        e.file = file
        raise
    return replace(scene, overrides=tuple(overrides.items())) if overrides else scene


def _overridden(data, overrides):
    """The scene mapping with the ``--set`` keys replaced (fdpetsc.variants.override)."""
    from fdpetsc.variants import override

    mapping(data, "", "a mapping of top-level keys (beams, braid, node_sets, ...)")
    try:
        return override(data, overrides)
    except ValueError as e:
        raise SceneError("", f"--set {e}") from None
