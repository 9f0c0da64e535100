"""DESIGN.md contract examples load, and every default comes out as documented."""
import math
import pickle
import re
from pathlib import Path

import pytest

from fdpetsc.scene import DEFAULTS, load_scene, read_yaml, SceneError

BEAM_SCENE = """
beams:
  - name: bar
    curve: {type: line, start: [0, 0, 0], end: [100, 0, 0]}
    elements: 10
    section: {radius: 1.0}
    material: {E: 1.0e7, nu: 0.0}
node_sets:
  root: {beam: bar, at: start}
  tip:  {beam: bar, at: end}
boundary:
  - {set: root, fix: all}
  - {set: tip, displace: [0, 0, 62.5], frame: global}
loads:
  - {set: tip, force: [0, 0, 600]}
  - {set: tip, moment: [0, 0, 1.0e5]}
solver:
  steps: 10
output:
  dir: out/bar
  monitors:
    - {name: tip, set: tip, quantity: position}
"""

BRAID_SCENE = """
braid:
  wires_per_family: 12
  radius: 8.355
  length: 87.5
  pitch_angle: 61.73
  wire_radius: 0.11
  interweave: {amplitude: 0.11, every: 1}
  elements_per_wire: 80
  material: {E: 206000, G: 81500}
node_sets:
  front: {braid: ends_start}
  back: {braid: ends_end}
boundary:
  - {set: front, fix: [x, z], frame: local}
contact:
  beam_to_beam: {penalty: {start: 1, end: 8500}}
  beam_to_surface: {surface: tube, penalty: 1000}
surfaces:
  tube:
    type: tube
    axis: {start: [0, 0, -10], direction: [0, 0, 1]}
    length: 175
    inner_radius: 9.0
    thickness: 0.1
    motion: {type: uniform, final_inner_radius: 4.0}
couplings:
  - {type: positional, between: [front, back], penalty: 1.0e4}
  - {type: positional, pairs: coinciding_wire_ends, penalty: 1.0e4}
solver:
  steps: 20
output:
  monitors:
    - {name: front, set: front, quantity: displacement}
    - {name: push, set: front, quantity: contact_force}
    - {name: reac, set: back, quantity: reaction_force}
"""


def write(tmp_path, text, name="case.yaml"):
    f = tmp_path / name
    f.write_text(text)
    return f


def test_beam_scene_contract(tmp_path):
    s = load_scene(write(tmp_path, BEAM_SCENE, "bar.yaml"))
    (b,) = s.beams
    assert b.name == "bar" and b.elements == 10
    assert b.curve.type == "line" and b.curve.start == (0.0, 0.0, 0.0)
    assert b.curve.end == (100.0, 0.0, 0.0)
    assert b.section.radius == 1.0
    assert b.section.area == pytest.approx(math.pi)
    assert b.section.inertia_2 == b.section.inertia_3 == pytest.approx(math.pi / 4)
    assert b.section.torsion == pytest.approx(math.pi / 2)
    assert b.section.shear_area_2 == pytest.approx(math.pi)      # shear_correction 1
    assert b.material.E == 1.0e7 and b.material.nu == 0.0 and b.material.G == 5.0e6
    assert s.braid is None
    assert s.node_sets["root"].beam == "bar" and s.node_sets["root"].at == "start"
    assert s.node_sets["tip"].at == "end" and s.node_sets["tip"].kind == "beam"
    fix, disp = s.boundary
    assert fix.fix == ("x", "y", "z", "rx", "ry", "rz", "tx", "ty", "tz")
    assert fix.displace is None and fix.frame == "global" and fix.axis is None
    assert disp.displace == (0.0, 0.0, 62.5) and disp.fix == () and disp.rotate is None
    assert s.loads[0].force == (0.0, 0.0, 600.0) and s.loads[0].moment is None
    assert s.loads[1].moment == (0.0, 0.0, 1.0e5)
    assert s.output.dir == tmp_path / "out" / "bar"        # relative to the scene's folder
    assert s.output.monitors[0].quantity == "position"
    assert s.source == (tmp_path / "bar.yaml").resolve()
    assert s.contact.beam_to_beam is None and s.contact.beam_to_surface is None
    assert len(s.surfaces) == 0 and s.couplings == ()


def test_braid_scene_contract(tmp_path):
    s = load_scene(write(tmp_path, BRAID_SCENE, "tensile.yaml"))
    b = s.braid
    assert s.beams == ()
    assert b.n_w == 12 and b.n_wires == 24 and b.r_fd == 8.355 and b.l_fd == 87.5
    assert b.pitch_angle_deg == 61.73
    assert b.beta_fd == pytest.approx(math.radians(61.73))
    assert b.turns == pytest.approx(3.1, abs=0.05)          # DESIGN.md check
    assert b.A_p == 0.11 and b.n_if == 1 and b.interweave.allowed_overlap == 0.0
    assert b.material.G == 81500 and b.material.nu == pytest.approx(206000 / 163000 - 1)
    assert b.section.radius == 0.11
    assert s.node_sets["front"].braid == "ends_start" and s.node_sets["front"].kind == "braid"
    (bc,) = s.boundary
    assert bc.fix == ("x", "z") and bc.frame == "local"
    assert bc.axis.start == (0.0, 0.0, 0.0) and bc.axis.direction == (0.0, 0.0, 1.0)
    bb = s.contact.beam_to_beam
    assert bb.penalty.start == 1.0 and bb.penalty.end == 8500.0
    assert bb.penalty.at(0.5) == pytest.approx(4250.5)
    assert (bb.law, bb.history_normal, bb.candidates, bb.search, bb.exclude_neighbours) == \
        ("linear", True, "all", "per_step", 1)
    assert bb.search_margin == pytest.approx(0.5 * 0.11)
    bs = s.contact.beam_to_surface
    assert bs.surface == "tube" and bs.penalty.start == bs.penalty.end == 1000.0
    assert bs.gauss_points == 6
    t = s.surfaces["tube"]
    assert t.type == "tube" and t.length == 175 and t.inner_radius == 9.0
    assert t.axis.direction == (0.0, 0.0, 1.0)
    assert t.motion.type == "uniform" and t.motion.final_inner_radius == 4.0
    c0, c1 = s.couplings
    assert c0.between == ("front", "back") and c0.penalty == 1.0e4 and c0.pairs is None
    assert c1.pairs == "coinciding_wire_ends" and c1.tolerance == pytest.approx(2.5 * 0.11)
    assert s.solver.steps == 20 and s.solver.max_step == pytest.approx(0.2)
    assert s.output.dir == tmp_path / "out" / "tensile"     # default out/<stem>
    assert [m.quantity for m in s.output.monitors] == \
        ["displacement", "contact_force", "reaction_force"]


def test_defaults(tmp_path):
    s = load_scene(read_yaml(BEAM_SCENE), base_dir=tmp_path)
    v = s.solver
    assert (v.steps, v.min_step, v.max_step, v.cut_factor, v.max_cuts, v.grow_factor,
            v.easy_iterations, v.max_iterations, v.rtol, v.atol, v.stol, v.line_search) == \
        (10, 1e-6, 0.4, 0.5, 10, 1.5, 4, 25, 1e-8, 1e-10, 1e-12, "basic")
    # pc_type is left to the solver: LDLᵀ for symmetric tangents, LU otherwise
    assert dict(v.petsc_options) == {"ksp_type": "preonly", "pc_factor_mat_solver_type": "mumps"}
    assert dict(v.petsc_options) == DEFAULTS["solver.petsc_options"]
    o = s.output
    assert (o.every, o.vtu, o.hdf5) == (1, True, True)
    assert o.dir == tmp_path / "out" / "bar"
    assert s.title is None


def test_dict_defaults_cwd_and_stem(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    d = read_yaml(BEAM_SCENE)
    del d["output"]["dir"]
    s = load_scene(d)
    assert s.output.dir == tmp_path / "out" / "scene" and s.source is None


def test_braid_interweave_defaults():
    d = read_yaml(BRAID_SCENE)
    del d["braid"]["interweave"]
    s = load_scene(d)
    iw = s.braid.interweave
    assert (iw.amplitude, iw.every, iw.allowed_overlap) == (0.11, 1, 0.0)


def test_extras_roundtrip():
    d = read_yaml(BRAID_SCENE)
    d["title"] = "tensile"
    d["surfaces"]["tube"]["motion"] = {"type": "stepwise", "transition": 1.0625,
                                       "plateau": 4.78125,
                                       "segments": [{"center": 2.83, "radius": 1.0},
                                                    {"center": 8.5, "radius": 1.25}]}
    d["contact"]["beam_to_beam"].update(candidates="opposite_families", search="per_step",
                                        search_margin=0.3, exclude_neighbours=2,
                                        history_normal=False)
    d["solver"].update(petsc_options={"-snes_monitor": None, "ksp_type": "gmres",
                                      "pc_factor_levels": 2, "snes_converged_reason": True},
                       max_step=0.5, line_search="l2")
    s = load_scene(d)
    m = s.surfaces["tube"].motion
    assert (m.k_t, m.lambda_shift, m.k_x, m.plateau) == (20.0, 0.01, 20 / 175, 4.78125)
    assert [(g.center, g.radius) for g in m.segments][:2] == [(2.83, 1.0), (8.5, 1.25)]
    po = s.solver.petsc_options
    assert po["snes_monitor"] is None and po["ksp_type"] == "gmres"
    assert po["pc_factor_levels"] == "2" and po["snes_converged_reason"] == "true"
    assert "pc_type" not in po
    bb = s.contact.beam_to_beam
    assert (bb.candidates, bb.search, bb.search_margin, bb.exclude_neighbours,
            bb.history_normal) == ("opposite_families", "per_step", 0.3, 2, False)
    assert s.title == "tensile" and s.solver.max_step == 0.5


def test_crimp_front_reaches_target():
    d = read_yaml(BRAID_SCENE)
    d["surfaces"]["tube"]["motion"] = {"type": "crimp_front", "final_inner_radius": 4.0,
                                       "front_width": 20.0}
    t = load_scene(d).surfaces["tube"]
    assert t.motion.front_start is None and t.motion.front_end is None
    assert (t.motion.final_inner_radius, t.motion.front_width) == (4.0, 20.0)


def test_other_curves_and_sections():
    d = read_yaml(BEAM_SCENE)
    d["beams"] += [
        {"name": "arc", "curve": {"type": "arc", "center": [0, 0, 0], "start": [10, 0, 0],
                                  "normal": [0, 0, 2], "angle": 90}, "elements": 4,
         "section": {"area": 2, "inertia_2": 1, "inertia_3": 1.5, "torsion": 2,
                     "shear_area_2": 1.8, "shear_area_3": 1.8},
         "material": {"E": 100, "G": 40}},
        {"name": "hel", "curve": {"type": "helix", "radius": 2, "pitch_angle": 30,
                                  "length": 10}, "elements": 4,
         "section": {"radius": 0.1, "shear_correction": 0.9}, "material": {"E": 100, "nu": 0.3}},
        {"name": "pts", "curve": {"type": "points", "points": [[0, 0, 0], [1, 1, 0], [2, 0, 0]]},
         "elements": 2, "section": {"radius": 0.1}, "material": {"E": 100, "nu": 0.3}},
    ]
    d["node_sets"].update(mid={"beam": "arc", "at": {"near": [0, 10, 0]}},
                          win={"beam": "hel", "at": {"axial_window": [1, 2]}})
    s = load_scene(d)
    arc, hel, pts = s.beams[1:]
    assert arc.curve.angle_deg == 90 and arc.curve.angle_rad == pytest.approx(math.pi / 2)
    assert arc.section.radius is None
    assert arc.section.contact_radius == pytest.approx(math.sqrt(2 / math.pi))
    assert arc.material.nu == pytest.approx(0.25)
    assert hel.curve.phase_deg == 0.0 and hel.curve.pitch_angle_rad == pytest.approx(math.pi / 6)
    assert hel.section.shear_area_2 == pytest.approx(0.9 * math.pi * 0.01)
    assert hel.material.G == pytest.approx(100 / 2.6)
    assert pts.curve.points[1] == (1.0, 1.0, 0.0)
    assert s.node_sets["mid"].at == "near" and s.node_sets["mid"].near == (0.0, 10.0, 0.0)
    assert s.node_sets["win"].axial_window == (1.0, 2.0)


def test_scene_is_frozen_and_picklable():
    s = load_scene(read_yaml(BRAID_SCENE))
    with pytest.raises(Exception):
        s.solver.steps = 3
    with pytest.raises(TypeError):
        s.node_sets["x"] = 1
    assert pickle.loads(pickle.dumps(s)) == s


def test_yaml_floats_without_dot(tmp_path):
    s = load_scene(write(tmp_path, BEAM_SCENE.replace("E: 1.0e7", "E: 1e7")))
    assert s.beams[0].material.E == 1.0e7
    s = load_scene(write(tmp_path, BEAM_SCENE.replace("E: 1.0e7", "E: '2.5E+3'")))
    assert s.beams[0].material.E == 2500.0


DESIGN = Path("/work/shared/DESIGN.md")


@pytest.mark.skipif(not DESIGN.exists(), reason="DESIGN.md not available")
def test_design_md_contract_block_loads():
    """The whole contract block of DESIGN.md, with set_a / set_b defined."""
    text = DESIGN.read_text()
    block = text.split("## Scene contract", 1)[1].split("```yaml", 1)[1].split("```", 1)[0]
    d = read_yaml(block)
    d["node_sets"].update(set_a={"braid": "ends_start"}, set_b={"braid": "ends_end"})
    s = load_scene(d)
    assert s.braid.n_w == 12 and s.beams[0].name == "bar"
    assert s.contact.beam_to_surface.surface == "tube"


def test_every_default_is_documented():
    doc = (Path(__file__).resolve().parents[2] / "docs" / "scene.md").read_text()
    for key in DEFAULTS:
        leaf = re.split(r"[.\]]", key)[-1]
        assert re.search(rf"`[^`\n]*\b{leaf}\b[^`\n]*`", doc), key
