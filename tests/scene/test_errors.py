"""Every kind of bad input raises SceneError naming the offending key path and value."""
import copy

import pytest

from fdpetsc.scene import SceneError, load_scene

BEAM = {"name": "bar", "curve": {"type": "line", "start": [0, 0, 0], "end": [100, 0, 0]},
        "elements": 10, "section": {"radius": 1.0}, "material": {"E": 1.0e7, "nu": 0.0}}
BRAID = {"wires_per_family": 12, "radius": 8.355, "length": 87.5, "pitch_angle": 61.73,
         "wire_radius": 0.11, "interweave": {"amplitude": 0.11, "every": 1},
         "elements_per_wire": 80, "material": {"E": 206000, "G": 81500}}
TUBE = {"type": "tube", "axis": {"start": [0, 0, -10], "direction": [0, 0, 1]},
        "length": 175, "inner_radius": 9.0, "thickness": 0.1,
        "motion": {"type": "uniform", "final_inner_radius": 4.0}}


def base():
    return {"beams": [copy.deepcopy(BEAM)], "braid": copy.deepcopy(BRAID),
            "node_sets": {"root": {"beam": "bar", "at": "start"},
                          "tip": {"beam": "bar", "at": "end"},
                          "front": {"braid": "ends_start"}},
            "boundary": [{"set": "root", "fix": "all"}],
            "loads": [{"set": "tip", "force": [0, 0, 1]}],
            "contact": {"beam_to_beam": {"penalty": 500},
                        "beam_to_surface": {"surface": "tube", "penalty": 1000}},
            "surfaces": {"tube": copy.deepcopy(TUBE)},
            "couplings": [{"type": "positional", "between": ["root", "tip"], "penalty": 1e4}],
            "solver": {"steps": 10},
            "output": {"monitors": [{"name": "tip", "set": "tip", "quantity": "position"}]}}


def test_base_is_valid():
    load_scene(base())


def setp(d, path, value):
    """Set d[path] (path a tuple of keys/indices); value DEL deletes."""
    for k in path[:-1]:
        d = d[k]
    if value is DEL:
        del d[path[-1]]
    else:
        d[path[-1]] = value


DEL = object()

CASES = [
    # (what to set, value, expected path, message fragment)
    (("beams", 0, "section", "radius"), -1.0, "beams[0].section.radius",
     "must be > 0 (got -1.0)"),
    (("beams", 0, "section", "radius"), True, "beams[0].section.radius", "must be a number"),
    (("beams", 0, "section", "radius"), "abc", "beams[0].section.radius", "must be a number"),
    (("beams", 0, "section", "radius"), float("nan"), "beams[0].section.radius", "finite"),
    (("beams", 0, "sektion"), {"radius": 1}, "beams[0].sektion", "did you mean 'section'"),
    (("beams", 0, "section"), {"area": 1, "inertia_2": 1}, "beams[0].section.inertia_3",
     "required key is missing"),
    (("beams", 0, "section"), {"radius": 1, "area": 1}, "beams[0].section.area",
     "cannot be combined with radius"),
    (("beams", 0, "section"), {}, "beams[0].section", "needs either radius"),
    (("beams", 0, "elements"), 0, "beams[0].elements", "must be >= 1 (got 0)"),
    (("beams", 0, "elements"), 2.5, "beams[0].elements", "must be an integer"),
    (("beams", 0, "elements"), DEL, "beams[0].elements", "required key is missing"),
    (("beams", 0, "name"), "a b", "beams[0].name", "must be a name"),
    (("beams", 0, "material"), {"E": 1, "nu": 0.5}, "beams[0].material.nu",
     "must be < 0.5 (got 0.5)"),
    (("beams", 0, "material"), {"E": 1, "nu": -0.1}, "beams[0].material.nu", "must be >= 0"),
    (("beams", 0, "material"), {"E": 0, "nu": 0.1}, "beams[0].material.E", "must be > 0"),
    (("beams", 0, "material"), {"E": 1, "nu": 0.1, "G": 0.4}, "beams[0].material",
     "exactly one of nu or G (got both)"),
    (("beams", 0, "material"), {"E": 1}, "beams[0].material",
     "exactly one of nu or G (got neither)"),
    (("beams", 0, "material"), {"E": 1, "G": 0}, "beams[0].material.G", "must be > 0"),
    (("beams", 0, "material"), {"E": 1, "G": 0.3}, "beams[0].material.G", "implies nu"),
    (("beams", 0, "curve", "type"), "spline", "beams[0].curve.type",
     "must be one of line, arc, helix, points"),
    (("beams", 0, "curve", "type"), DEL, "beams[0].curve.type", "required key is missing"),
    (("beams", 0, "curve", "end"), [0, 0], "beams[0].curve.end", "must have 3 entries (got 2)"),
    (("beams", 0, "curve", "end"), [0, 0, 0], "beams[0].curve.end", "coincides with start"),
    (("beams", 0, "curve", "end"), [0, "x", 0], "beams[0].curve.end[1]", "must be a number"),
    (("beams", 0, "curve"), {"type": "arc", "center": [0, 0, 0], "start": [0, 0, 1],
                             "normal": [0, 0, 1], "angle": 30},
     "beams[0].curve.start", "lies on the arc's axis"),
    (("beams", 0, "curve"), {"type": "arc", "center": [0, 0, 0], "start": [1, 0, 0],
                             "normal": [0, 0, 0], "angle": 30},
     "beams[0].curve.normal", "zero vector"),
    (("beams", 0, "curve"), {"type": "arc", "center": [0, 0, 0], "start": [1, 0, 0],
                             "normal": [0, 0, 1], "angle": 0},
     "beams[0].curve.angle", "nonzero"),
    (("beams", 0, "curve"), {"type": "helix", "radius": 1, "pitch_angle": 90, "length": 1},
     "beams[0].curve.pitch_angle", "must be < 90"),
    (("beams", 0, "curve"), {"type": "helix", "radius": 1, "pitch_angel": 9, "length": 1},
     "beams[0].curve.pitch_angel", "did you mean 'pitch_angle'"),
    (("beams", 0, "curve"), {"type": "points", "points": [[0, 0, 0]]},
     "beams[0].curve.points", "at least 2 points"),
    (("beams", 0, "curve"), {"type": "points", "points": [[0, 0, 0], [1, 0, 0], [1, 0, 0]]},
     "beams[0].curve.points[2]", "coincides with the previous point"),
    (("beams",), [BEAM, BEAM], "beams[1].name", "duplicate beam name 'bar'"),
    (("beams",), {"bar": BEAM}, "beams", "must be a list"),
    (("braid", "wires_per_family"), 1, "braid.wires_per_family", "must be >= 2 (got 1)"),
    (("braid", "pitch_angle"), 0, "braid.pitch_angle", "must be > 0"),
    (("braid", "pitch_angle"), 90.0, "braid.pitch_angle", "must be < 90"),
    (("braid", "wire_radius"), 9.0, "braid.wire_radius", "must be < braid radius"),
    (("braid", "interweave", "amplitude"), -0.1, "braid.interweave.amplitude", "must be >= 0"),
    (("braid", "interweave", "every"), 0, "braid.interweave.every", "must be >= 1"),
    (("braid", "interweave", "allowed_overlap"), -1, "braid.interweave.allowed_overlap",
     "must be >= 0"),
    (("braid", "interweave", "allowed_overlap"), 0.3, "braid.interweave.allowed_overlap",
     "must be < 2 wire_radius"),
    (("braid", "elements_per_wire"), DEL, "braid.elements_per_wire", "required key is missing"),
    (("braid", "material"), {"E": 1, "G": 1, "nu": 0}, "braid.material", "exactly one"),
    (("node_sets", "root", "beam"), "rod", "node_sets.root.beam", "no beam named 'rod'"),
    (("node_sets", "root", "at"), "middle", "node_sets.root.at", "must be one of start, end"),
    (("node_sets", "root", "at"), {"near": [0, 0]}, "node_sets.root.at.near",
     "must have 3 entries"),
    (("node_sets", "root", "at"), {"axial_window": [2, 1]}, "node_sets.root.at.axial_window",
     "a < b"),
    (("node_sets", "root", "at"), {"nearest": [0, 0, 0]}, "node_sets.root.at.nearest",
     "did you mean 'near'"),
    (("node_sets", "root", "at"), DEL, "node_sets.root.at", "required key is missing"),
    (("node_sets", "front", "braid"), "ends_middle", "node_sets.front.braid", "must be one of"),
    (("node_sets", "front", "axial_window"), [0], "node_sets.front.axial_window",
     "must have 2 entries"),
    (("node_sets", "front", "beam"), "bar", "node_sets.front", "either beam or braid"),
    (("node_sets", "x"), {"at": "start"}, "node_sets.x", "needs beam (with at) or braid"),
    (("node_sets", "x"), {"bean": "bar"}, "node_sets.x.bean", "did you mean 'beam'"),
    (("boundary", 0, "set"), "nowhere", "boundary[0].set", "no node set named 'nowhere'"),
    (("boundary", 0, "fix"), DEL, "boundary[0]", "at least one of fix, displace, rotate"),
    (("boundary", 0, "fix"), ["x", "q"], "boundary[0].fix[1]", "must be one of x, y, z"),
    (("boundary", 0, "fix"), ["x", "x"], "boundary[0].fix[1]", "listed twice"),
    (("boundary", 0, "fix"), [], "boundary[0].fix", "must be 'all' or a non-empty list"),
    (("boundary", 0, "displace"), [1, None, None], "boundary[0].displace",
     "component x is also fixed by boundary[0].fix"),
    (("boundary", 0), {"set": "root", "displace": [None, None, None]}, "boundary[0].displace",
     "prescribes nothing"),
    (("boundary", 0), {"set": "root", "rotate": [0, 0]}, "boundary[0].rotate",
     "must have 3 entries"),
    (("boundary", 0, "frame"), "lokal", "boundary[0].frame", "did you mean 'local'"),
    (("boundary", 0, "axis"), {"start": [0, 0, 0], "direction": [0, 0, 1]}, "boundary[0].axis",
     "only meaningful with frame: local"),
    (("boundary",), [{"set": "root", "fix": ["x"]}, {"set": "root", "displace": [1, 0, 0]}],
     "boundary[1].displace", "already prescribed by boundary[0]"),
    (("loads", 0, "set"), "nowhere", "loads[0].set", "no node set named 'nowhere'"),
    (("loads", 0, "force"), DEL, "loads[0]", "needs force or moment"),
    (("loads", 0, "force"), [0, 0, 1, 0], "loads[0].force", "must have 3 entries (got 4)"),
    (("loads", 0, "forces"), [0, 0, 1], "loads[0].forces", "did you mean 'force'"),
    (("contact", "beam_to_beam", "penalty"), 0, "contact.beam_to_beam.penalty", "must be > 0"),
    (("contact", "beam_to_beam", "penalty"), {"start": 1}, "contact.beam_to_beam.penalty.end",
     "required key is missing"),
    (("contact", "beam_to_beam", "penalty"), {"start": 1, "end": -1},
     "contact.beam_to_beam.penalty.end", "must be > 0"),
    (("contact", "beam_to_beam", "law"), "cubic", "contact.beam_to_beam.law", "must be one of"),
    (("contact", "beam_to_beam", "line_contact"), [10, 20], "contact.beam_to_beam.line_contact",
     "must be a mapping"),
    (("contact", "beam_to_beam", "line_contact"), {"shift_angles": [20, 10]},
     "contact.beam_to_beam.line_contact.shift_angles", "first < second ≤ 90 (got [20, 10])"),
    (("contact", "beam_to_beam", "line_contact"), {"shift_angles": [1, 10]},
     "contact.beam_to_beam.line_contact.shift_angles", "must satisfy min_angle (2)"),
    (("contact", "beam_to_beam", "line_contact"), {"shift_angles": [10]},
     "contact.beam_to_beam.line_contact.shift_angles", "must have 2 entries"),
    (("contact", "beam_to_beam", "line_contact"), {"gauss_points": 0},
     "contact.beam_to_beam.line_contact.gauss_points", "must be >= 1"),
    (("contact", "beam_to_beam", "line_contact"), {"penalty_factor": 0},
     "contact.beam_to_beam.line_contact.penalty_factor", "must be > 0"),
    (("contact", "beam_to_beam", "line_contact"), {"gauss": 4},
     "contact.beam_to_beam.line_contact.gauss", "allowed here: shift_angles, gauss_points"),
    (("contact", "beam_to_beam", "history_normal"), "yes",
     "contact.beam_to_beam.history_normal", "must be true or false"),
    (("contact", "beam_to_beam", "candidates"), "opposite", "contact.beam_to_beam.candidates",
     "did you mean 'opposite_families'"),
    (("contact", "beam_to_beam", "search"), "always", "contact.beam_to_beam.search",
     "must be one of per_step"),
    (("contact", "beam_to_beam", "search_margin"), -1, "contact.beam_to_beam.search_margin",
     "must be >= 0"),
    (("contact", "beam_to_beam", "exclude_neighbours"), -1,
     "contact.beam_to_beam.exclude_neighbours", "must be >= 0"),
    (("contact", "beam_to_surface", "surface"), "pipe", "contact.beam_to_surface.surface",
     "no surface named 'pipe'"),
    (("contact", "beam_to_surface", "gauss_points"), 0, "contact.beam_to_surface.gauss_points",
     "must be >= 1"),
    (("contact", "beam_to_wall"), {}, "contact.beam_to_wall", "did you mean"),
    (("surfaces", "tube", "type"), "box", "surfaces.tube.type", "must be one of tube"),
    (("surfaces", "tube", "axis", "direction"), [0, 0, 0], "surfaces.tube.axis.direction",
     "zero vector"),
    (("surfaces", "tube", "axis"), DEL, "surfaces.tube.axis", "required key is missing"),
    (("surfaces", "tube", "length"), 0, "surfaces.tube.length", "must be > 0"),
    (("surfaces", "tube", "inner_radius"), -9, "surfaces.tube.inner_radius", "must be > 0"),
    (("surfaces", "tube", "thickness"), 0, "surfaces.tube.thickness", "must be > 0"),
    (("surfaces", "tube", "motion"), {"type": "uniform", "final_inner_radius": 0},
     "surfaces.tube.motion.final_inner_radius", "must be > 0"),
    (("surfaces", "tube", "motion"), {"type": "uniform"},
     "surfaces.tube.motion.final_inner_radius", "required key is missing"),
    (("surfaces", "tube", "motion"), {"type": "shrink"}, "surfaces.tube.motion.type",
     "must be one of none, uniform, crimp_front, stepwise"),
    (("surfaces", "tube", "motion"), {"type": "crimp_front", "final_inner_radius": 4},
     "surfaces.tube.motion.front_width", "required key is missing"),
    (("surfaces", "tube", "motion"), {"type": "crimp_front", "final_inner_radius": 4,
                                      "front_width": 0},
     "surfaces.tube.motion.front_width", "must be > 0"),
    (("surfaces", "tube", "motion"), {"type": "stepwise", "segments": [], "transition": 1},
     "surfaces.tube.motion.segments", "non-empty list"),
    (("surfaces", "tube", "motion"), {"type": "stepwise", "transition": 1, "segments": [
        {"center": 5, "radius": 1}, {"center": 4, "radius": 1}]},
     "surfaces.tube.motion.segments[1].center", "must increase"),
    (("surfaces", "tube", "motion"), {"type": "stepwise", "transition": 1, "segments": [
        {"center": 5, "radius": 0}]},
     "surfaces.tube.motion.segments[0].radius", "must be > 0"),
    (("surfaces", "tube", "motion"), {"type": "stepwise", "transition": 1, "segments": [
        {"center": 200, "radius": 1}]},
     "surfaces.tube.motion.segments[0].center", "must be <= 175"),
    (("surfaces", "tube", "motion"), {"type": "stepwise", "transition": 3, "segments": [
        {"center": 1, "radius": 1}, {"center": 3, "radius": 2}]},
     "surfaces.tube.motion.transition", "smallest distance"),
    (("surfaces", "tube", "motion"), {"type": "stepwise", "transition": 1, "rounding": 0.6,
                                      "segments": [{"center": 1, "radius": 1},
                                                   {"center": 3, "radius": 2}]},
     "surfaces.tube.motion.rounding", "must be <= transition / 2 = 0.5 (got 0.6)"),
    (("surfaces", "tube", "motion"), {"type": "stepwise", "transition": 1, "rounding": -0.1,
                                      "segments": [{"center": 1, "radius": 1}]},
     "surfaces.tube.motion.rounding", "must be >= 0"),
    (("couplings", 0, "between"), ["root", "nowhere"], "couplings[0].between[1]",
     "no node set named 'nowhere'"),
    (("couplings", 0, "between"), ["root"], "couplings[0].between", "two node set names"),
    (("couplings", 0, "between"), ["root", "root"], "couplings[0].between[1]", "with itself"),
    (("couplings", 0, "pairs"), "coinciding_wire_ends", "couplings[0]", "exactly one of"),
    (("couplings", 0, "penalty"), -1, "couplings[0].penalty", "must be > 0"),
    (("couplings", 0, "type"), "rigid", "couplings[0].type", "must be one of positional"),
    (("couplings", 0, "tolerance"), 1.0, "couplings[0].tolerance", "only meaningful with pairs"),
    (("couplings",), [{"type": "positional", "pairs": "ends", "penalty": 1}],
     "couplings[0].pairs", "must be one of coinciding_wire_ends"),
    (("solver", "steps"), 0, "solver.steps", "must be >= 1 (got 0)"),
    (("solver", "steps"), True, "solver.steps", "must be an integer"),
    (("solver", "cut_factor"), 1.0, "solver.cut_factor", "must be < 1"),
    (("solver", "grow_factor"), 0.9, "solver.grow_factor", "must be >= 1"),
    (("solver", "min_step"), 0.5, "solver.min_step", "initial step"),
    (("solver", "max_step"), 0.05, "solver.max_step", "initial step"),
    (("solver", "line_search"), "cubic", "solver.line_search", "must be one of bt, basic"),
    (("solver", "rtol"), -1, "solver.rtol", "must be >= 0"),
    (("solver", "path_rtol"), 1e-9, "solver.path_rtol", "must be >= rtol = 1e-08"),
    (("solver", "path_rtol"), 1.0, "solver.path_rtol", "must be < 1"),
    (("solver", "petsc_options"), {"ksp type": "gmres"}, "solver.petsc_options.ksp type",
     "not a PETSc option name"),
    (("solver", "petsc_options"), {"ksp_type": ["gmres"]}, "solver.petsc_options.ksp_type",
     "must be a string, number"),
    (("solver", "stepz"), 1, "solver.stepz", "did you mean 'steps'"),
    (("solver", "stabilization"), {"relax": "final"}, "solver.stabilization.damping",
     "required key is missing"),
    (("solver", "max_range_entry"), 1.5, "solver.max_range_entry", "must be <= 1"),
    (("solver", "max_range_entry"), 0, "solver.max_range_entry", "must be > 0"),
    (("solver", "stabilization"), {"damping": 0.1, "relaxation_tolerance": 1.5},
     "solver.stabilization.relaxation_tolerance", "must be < 1"),
    (("solver", "stabilization"), {"damping": 0.1, "relaxation_tolerance": 0},
     "solver.stabilization.relaxation_tolerance", "must be > 0"),
    (("solver", "stabilization"), {"damping": 0.1, "max_damping": 0.1},
     "solver.stabilization.max_damping", "must be > 0.1"),
    (("solver", "stabilization"), {"damping": 0.1, "max_damping": 1, "damping_factor": 1},
     "solver.stabilization.damping_factor", "must be > 1"),
    (("solver", "stabilization"), {"damping": 0.1, "damping_factor": 3},
     "solver.stabilization.damping_factor", "needs max_damping"),
    (("solver", "stabilization"), {"damping": 0.1, "pseudo_time": "time"},
     "solver.stabilization.pseudo_time", "must be one of"),
    (("solver", "stabilization"), {"damping": 0.1, "momentum": 1},
     "solver.stabilization.momentum", "must be < 1"),
    (("output", "every"), 0, "output.every", "must be >= 1"),
    (("output", "vtu"), 1, "output.vtu", "must be true or false"),
    (("output", "monitors", 0, "set"), "nowhere", "output.monitors[0].set",
     "no node set named 'nowhere'"),
    (("output", "monitors", 0, "quantity"), "stress", "output.monitors[0].quantity",
     "must be one of position"),
    (("output", "monitors", 0, "name"), "a.b", "output.monitors[0].name", "must be a name"),
    (("output", "monitors"), [{"name": "m", "set": "tip", "quantity": "position"},
                              {"name": "m", "set": "root", "quantity": "position"}],
     "output.monitors[1].name", "duplicate monitor name 'm'"),
    (("breads",), 1, "breads", "did you mean 'braid'"),
]


@pytest.mark.parametrize("where,value,path,fragment", CASES,
                         ids=[f"{c[2]}:{c[3][:25]}" for c in CASES])
def test_bad_input(where, value, path, fragment):
    d = base()
    setp(d, where, value)
    with pytest.raises(SceneError) as e:
        load_scene(d)
    assert e.value.path == path, str(e.value)
    assert fragment in e.value.message, str(e.value)
    assert str(e.value) == f"{path}: {e.value.message}"


def test_exact_message():
    d = base()
    d["beams"][0]["section"]["radius"] = -1.0
    with pytest.raises(SceneError) as e:
        load_scene(d)
    assert str(e.value) == "beams[0].section.radius: must be > 0 (got -1.0)"


def test_no_beams_no_braid():
    d = base()
    del d["beams"], d["braid"]
    d["node_sets"] = {}
    d["boundary"] = d["loads"] = d["couplings"] = []
    d["output"] = {}
    with pytest.raises(SceneError) as e:
        load_scene(d)
    assert e.value.path == "beams" and "beams" in e.value.message


def test_braid_sets_without_braid():
    d = base()
    del d["braid"]
    with pytest.raises(SceneError) as e:
        load_scene(d)
    assert e.value.path == "node_sets.front.braid" and "no braid" in e.value.message


def test_beam_set_without_beams():
    d = base()
    del d["beams"]
    with pytest.raises(SceneError) as e:
        load_scene(d)
    assert e.value.path == "node_sets.root.beam" and "defined: none" in e.value.message


def test_opposite_families_needs_braid():
    d = base()
    del d["braid"], d["node_sets"]["front"]
    d["contact"]["beam_to_beam"]["candidates"] = "opposite_families"
    with pytest.raises(SceneError) as e:
        load_scene(d)
    assert e.value.path == "contact.beam_to_beam.candidates"


def test_contact_force_monitor_needs_contact():
    d = base()
    del d["contact"]
    d["output"]["monitors"][0]["quantity"] = "contact_force"
    with pytest.raises(SceneError) as e:
        load_scene(d)
    assert e.value.path == "output.monitors[0].quantity"


def test_top_level_not_mapping():
    for bad in ([1, 2], "text"):
        with pytest.raises(SceneError) as e:
            from fdpetsc.scene import parse_scene
            parse_scene(bad)
        assert e.value.path == "" and "mapping" in e.value.message


def test_non_string_key():
    d = base()
    d["node_sets"][1] = {"beam": "bar", "at": "end"}
    with pytest.raises(SceneError) as e:
        load_scene(d)
    assert e.value.path == "node_sets.1" and "keys must be strings" in e.value.message
