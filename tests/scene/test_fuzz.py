"""Input fuzzing: invalid scenes exit with status 2 naming the offending key, never crash.

A seeded generator mutates the valid scenes (cases/examples/*.yaml, cases/tensile/tensile.yaml
and a small braid-in-a-tube scene like tests/surface/): a value replaced by one of another
type, a key deleted, an unknown key inserted, a number set out of range, a list of the
wrong length, deeply nested garbage, a reference between sections broken. Every mutant goes
in-process through ``driver.prepare``, the validation behind ``fdpetsc check|geometry|run``
(scene, model, problem, output directory). A mutant is either valid (prepare returns) or
raises ``BadInput`` whose message names the mutated key; anything else is a crash (the CLI
would exit 1 with a traceback) and fails the test. Hand-written cases cover contradictions
between sections, the file itself (empty, a directory, unreadable, not UTF-8, bad YAML) and
the output directory; a handful go through the real CLI as subprocesses (exit 2, the
message on stderr, nothing created).
"""
import copy
import os
import random
import re
import reprlib
import traceback
from concurrent.futures import ThreadPoolExecutor

import pytest
import yaml

from fdpetsc import driver
from fdpetsc.scene import read_yaml
from tests.conftest import ROOT, run_cli, write_scene

SEED = 85  # issue 8, item 5
EXAMPLES = ["cases/examples/bathe_bolourchi.yaml", "cases/examples/braid_stretch.yaml",
            "cases/tensile/tensile.yaml"]
# Mutants per base scene: a valid mutant of a 24 × 80 braid costs ~0.2 s (model + problem).
MUTANTS = {"bathe_bolourchi": 200, "braid_stretch": 60, "tensile": 60, "tube": 160}


def tube_scene():
    """A coarse braid crimped by a tube, wire ends coupled (tests/surface/test_end_treatment)."""
    from tests.surface.test_end_treatment import scene

    sc = scene(1.97)
    sc["output"] = {"vtu": False, "monitors": sc["output"]["monitors"]}
    return sc


def _base_scenes():
    out = {}
    for rel in EXAMPLES:
        with open(os.path.join(ROOT, rel), encoding="utf-8") as f:
            out[os.path.splitext(os.path.basename(rel))[0]] = read_yaml(f.read(), rel)
    out["tube"] = tube_scene()
    return out


BASES = _base_scenes()


def base(name, out_dir):
    """A fresh copy of a base scene writing to out_dir."""
    scene = copy.deepcopy(BASES[name])
    scene.setdefault("output", {})["dir"] = str(out_dir)
    return scene


# ----------------------------------------------------------------------------- key paths
def fmt(path):
    """('beams', 0, 'section', 'radius') → 'beams[0].section.radius'."""
    s = ""
    for k in path:
        s = f"{s}[{k}]" if isinstance(k, int) else (f"{s}.{k}" if s else str(k))
    return s


def walk(d, path=()):
    """Every (path, value) below d, parents before children."""
    items = d.items() if isinstance(d, dict) else enumerate(d) if isinstance(d, list) else ()
    for k, v in items:
        yield path + (k,), v
        yield from walk(v, path + (k,))


def get(d, path):
    for k in path:
        d = d[k]
    return d


def put(d, path, value):
    get(d, path[:-1])[path[-1]] = value


def nested(depth):
    """[{"k": [{"k": ... [1.0] ...}]}]: garbage deeper than Python's recursion limit."""
    v = [1.0]
    for i in range(depth):
        v = [v] if i % 2 else {"k": v}
    return v


def show(v):
    try:
        return reprlib.repr(v)
    except ValueError:  # an int of more than 4300 digits
        return f"an int of {v.bit_length()} bits"


def kind(v):
    return "number" if isinstance(v, (int, float)) and not isinstance(v, bool) else type(v).__name__


# Values of every YAML type, the awkward numbers included. Shared between mutants: the
# parser never changes its input.
POOL = [None, True, False, 0, -1, 2.5, -2.5, "", "abc", "1e3", " 7 ", "nan", "inf", [], [1],
        [1.0, 2.0, 3.0], ["a", "b", "c"], {}, {"zz": 1}, float("nan"), float("inf"),
        -float("inf"), 10**30, -10**30, 2**63, 10**400, -10**400, 10**5000, nested(8),
        nested(3000)]


def out_of_range(v):
    """Numbers at or beyond the edges of any plausible range for the number v."""
    cands = [0, 0.0, -1, -1e-300, 1e-300, 1e300, -1e300, 10**20, 2**31, 2**63, 10**400,
             float("nan"), float("inf"), -float("inf"), "1e999", "-1"]
    if isinstance(v, float):
        return cands + [-v, v * 1e9, v * 1e-9, str(v)]
    return cands + [-v, v * 10**9, v + 0.5, float(v), str(v), -10**20]


class Mutant:
    """A mutated scene; ``path`` the key path changed; ``names`` the names whose
    definition was removed or whose reference was broken (the message must quote one)."""

    def __init__(self, scene, path, what, names=()):
        self.scene, self.path, self.what, self.names = scene, path, what, names

    def __repr__(self):
        return f"{fmt(self.path)} <- {self.what}"


def references(scene):
    """(path of a name reference, the section the name is defined in), every reference."""
    refs = []
    for path, v in walk(scene):
        if not isinstance(v, str):
            continue
        if path[-1] == "set" or (len(path) >= 2 and path[-2] == "between"):
            refs.append((path, "node_sets"))
        elif path[-1] == "beam" and path[0] == "node_sets":
            refs.append((path, "beams"))
        elif path[-1] == "surface":
            refs.append((path, "surfaces"))
    return refs


def definition(scene, section, name):
    if section == "beams":
        return ("beams", [b["name"] for b in scene["beams"]].index(name))
    return (section, name)


def defined_names(path, value):
    """Names the subtree at path defines (what references to it are written with)."""
    if path in (("node_sets",), ("surfaces",)):
        return tuple(value)
    if len(path) == 2 and path[0] in ("node_sets", "surfaces"):
        return (path[1],)
    if path == ("beams",):
        return tuple(b["name"] for b in value)
    if len(path) == 2 and path[0] == "beams":
        return (value["name"],)
    return ()


def mutants(scene, rng, n):
    """n single mutations of scene."""
    nodes = list(walk(scene))
    numbers = [(p, v) for p, v in nodes if kind(v) == "number"]
    lists = [(p, v) for p, v in nodes if isinstance(v, list) and v]
    dicts = [((), scene)] + [(p, v) for p, v in nodes if isinstance(v, dict) and v]
    keyed = [(p, v) for p, v in nodes if isinstance(p[-1], str)]
    refs = references(scene)
    out = []
    while len(out) < n:
        s = copy.deepcopy(scene)
        op = rng.choice(["type", "type", "delete", "unknown", "range", "range", "length",
                         "reference"])
        if op == "type":
            p, v = rng.choice(nodes)
            new = rng.choice([x for x in POOL if kind(x) != kind(v)])
            put(s, p, new)
            out.append(Mutant(s, p, f"{kind(new)} {show(new)}"))
        elif op == "delete":
            p, v = rng.choice(keyed)
            del get(s, p[:-1])[p[-1]]
            out.append(Mutant(s, p, "deleted", defined_names(p, v)))
        elif op == "unknown":
            p, d = rng.choice(dicts)
            k = rng.choice(list(d))
            new_key = k[:-1] + ("x" if k[-1] != "x" else "y") if rng.random() < 0.5 else "zz_unknown"
            if new_key in d:
                continue
            get(s, p)[new_key] = copy.deepcopy(d[k])
            out.append(Mutant(s, p + (new_key,), f"unknown key (a copy of {k})"))
        elif op == "range":
            p, v = rng.choice(numbers)
            new = rng.choice(out_of_range(v))
            put(s, p, new)
            out.append(Mutant(s, p, f"{show(new)} for {v!r}"))
        elif op == "length":
            p, v = rng.choice(lists)
            new = list(v) + [copy.deepcopy(v[-1])] if rng.random() < 0.5 else list(v)[:-1]
            put(s, p, new)
            out.append(Mutant(s, p, f"a list of {len(new)} instead of {len(v)}"))
        elif refs:
            p, section = rng.choice(refs)
            name = get(scene, p)
            if rng.random() < 0.5:
                put(s, p, name + "_missing")
                out.append(Mutant(s, p, "an undefined name", (name + "_missing",)))
            else:
                dp = definition(scene, section, name)
                del get(s, dp[:-1])[dp[-1]]
                out.append(Mutant(s, dp, f"the definition of '{name}' deleted", (name,)))
    return out


# ------------------------------------------------------------------------------ verdicts
KEY_PATH = re.compile(r"^[A-Za-z0-9_\-\[\].]+$")
COLLECTIONS = ("beams", "node_sets", "boundary", "loads", "surfaces", "couplings")


def error_path(message):
    """The key path an error message starts with ('' when it names none)."""
    head = message.split(": ", 1)[0]
    return head if ": " in message and KEY_PATH.match(head) else ""


def key_of(path):
    """The key of a path: an entry of a vector (list of scalars) stands for its vector."""
    while isinstance(path[-1], int) and len(path) > 1 and path[-2] not in COLLECTIONS:
        path = path[:-1]
    return path


def owner(path):
    """The object a key belongs to: ('beams', 0) for beams[0].curve.end, ('braid',) for
    braid.interweave.every."""
    return path[:2] if path[0] in COLLECTIONS and len(path) > 1 else path[:1]


def names_mutation(message, m):
    """Does the error message name the mutated key? Accepted:
    - its key path (or the vector it is an entry of), or a key below it;
    - for a removed definition or a broken reference, the name that no longer resolves;
    - an ancestor of it as the message's key path ("boundary[0]: needs at least one of fix,
      displace, rotate" after deleting boundary[0].fix);
    - a sibling key as the message's key path when the check relates the two and names the
      mutated one in words ("braid.wire_radius: must be < braid radius 1e-300");
    - the object the key belongs to, as a key path, in a check made outside that object
      (the braid's interpenetration, a tube that does not enclose the braid's wires)."""
    key, here = key_of(m.path), error_path(message)
    p, parent = fmt(key), fmt(key[:-1])
    if p in message or (m.names and any(f"'{n}'" in message for n in m.names)):
        return True
    if here and parent.startswith(here) and len(here) < len(p) and \
            p[len(here)] in ".[":
        return True
    if isinstance(key[-1], str) and parent and here.startswith(parent + ".") and \
            re.search(rf"(?<![\w.]){re.escape(key[-1])}(?!\w)", message):
        return True
    own = fmt(owner(key))
    return not here.startswith(own) and \
        re.search(rf"(?<![\w.+-]){re.escape(own)}[.:\[),]", message) is not None


def verdict(m, out_dir):
    """'valid', 'error' (BadInput naming the key) or what went wrong."""
    try:
        driver.prepare(m.scene)
    except driver.BadInput as exc:
        msg = str(exc)
        if os.path.exists(out_dir):
            return f"{m}: the output directory was created ({msg})"
        return "error" if names_mutation(msg, m) else f"{m}: the message does not name it: {msg}"
    except Exception as exc:  # noqa: BLE001 — a crash: the CLI would exit 1 with a traceback
        tb = traceback.format_exception(type(exc), exc, exc.__traceback__)
        return f"{m}: CRASH {type(exc).__name__}: {exc}\n{''.join(tb[-3:])}"
    return "valid"


@pytest.mark.parametrize("name", list(MUTANTS))
def test_generated_mutants(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # a relative output.dir lands here, and must not appear
    out_dir = tmp_path / "out"
    scene = base(name, out_dir)
    driver.prepare(scene)  # the base itself is valid
    counts, failures = {"valid": 0, "error": 0}, []
    for m in mutants(scene, random.Random(f"{SEED}-{name}"), MUTANTS[name]):
        v = verdict(m, str(out_dir))
        if v in counts:
            counts[v] += 1
        else:
            failures.append(v)
    assert not failures, f"{len(failures)} of {MUTANTS[name]}:\n" + "\n".join(failures)
    # Mostly errors, and some mutants that are valid scenes (an optional key deleted, a
    # number still in range, a string holding a number): otherwise the generator is broken.
    assert counts["error"] > 0.6 * MUTANTS[name] and counts["valid"] > 0, counts
    assert os.listdir(tmp_path) == []


def test_matching_rejects_a_wrong_key():
    """names_mutation is not satisfied by just any error."""
    m = Mutant({}, ("braid", "radius"), "-1")
    assert names_mutation("braid.radius: must be > 0 (got -1.0)", m)
    assert names_mutation("braid.wire_radius: must be < braid radius -1 (got 0.1)", m)
    assert not names_mutation("braid.wire_radius: must be > 0 (got -0.1)", m)
    assert not names_mutation("solver.steps: must be >= 1 (got 0)", m)
    assert not names_mutation("surfaces.tube: does not enclose wire braid+01 at λ = 0", m)
    assert names_mutation("surfaces.tube: does not enclose wire braid+01 (braid) at λ = 0", m)
    v = Mutant({}, ("node_sets", "middle", "axial_window", 1), "-1")
    assert names_mutation("node_sets.middle.axial_window: must be [a, b] with a < b", v)
    assert names_mutation("node_sets.middle: selects no node", v)  # the set of the window
    assert not names_mutation("node_sets.front: selects no node", v)


# ------------------------------------------------------------- contradictions, by hand
def _set(path, value):
    def edit(scene):
        put(scene, path, value)
    return edit


def _append(path, value):
    def edit(scene):
        get(scene, path[:-1]).setdefault(path[-1], []).append(value)
    return edit


def _edits(*edits):
    def edit(scene):
        for e in edits:
            e(scene)
    return edit


# (id, base, edit, fragments the message must contain; None: the scene is valid)
CONTRADICTIONS = [
    ("undefined-set", "braid_stretch", _set(("boundary", 0, "set"), "nowhere"),
     ["boundary[0].set: no node set named 'nowhere'"]),
    ("fix-and-displace-same-component", "braid_stretch",
     _set(("boundary", 1, "displace"), [0.5, None, 6.25]),
     ["boundary[1].displace: component x is also fixed by boundary[1].fix"]),
    ("fix-then-displace-in-another-entry", "braid_stretch",
     _append(("boundary",), {"set": "bottom", "displace": [0, 0, 1]}),
     ["boundary[2].displace: component x of set 'bottom' is already prescribed by boundary[0]"]),
    ("coupling-sets-of-different-sizes", "braid_stretch",
     _set(("couplings",), [{"type": "positional", "between": ["bottom", "middle"], "penalty": 1}]),
     ["couplings[0].between: sets bottom and middle have 24 and"]),
    ("tube-narrower-than-the-braid", "tube", _set(("surfaces", "tube", "inner_radius"), 1.5),
     ["surfaces.tube: does not enclose wire braid", "(braid)"]),
    ("tube-beside-the-braid", "tube", _set(("surfaces", "tube", "axis", "start"), [0, 0, 100]),
     ["surfaces.tube: no wire lies inside the tube"]),
    ("tube-around-a-beam-outside-it", "bathe_bolourchi", _edits(
        _set(("surfaces",), {"tube": copy.deepcopy(tube_scene()["surfaces"]["tube"])}),
        _set(("contact",), {"beam_to_surface": {"surface": "tube", "penalty": 1}})),
     ["surfaces.tube: does not enclose wire bend (beams[0])"]),
    ("axial-window-beyond-the-braid", "tube",
     _set(("node_sets", "middle", "axial_window"), [100, 200]),
     ["node_sets.middle: selects no node", "braid.length"]),
    ("axial-window-beyond-the-beam", "bathe_bolourchi",
     _set(("node_sets", "mid"), {"beam": "bend", "at": {"axial_window": [500, 600]}}),
     ["node_sets.mid: selects no node", "beams[0]"]),
    ("no-coinciding-wire-ends", "tube", _set(("couplings", 0, "tolerance"), 1e-6),
     ["couplings[0]: no wire ends coincide within tolerance"]),
    ("contact-force-without-contact", "bathe_bolourchi",
     _set(("output", "monitors", 0, "quantity"), "contact_force"),
     ["output.monitors[0].quantity: contact_force needs a contact section"]),
    ("undefined-surface", "tube", _set(("contact", "beam_to_surface", "surface"), "pipe"),
     ["contact.beam_to_surface.surface: no surface named 'pipe'"]),
    ("opposite-families-without-braid", "bathe_bolourchi",
     _set(("contact",), {"beam_to_beam": {"penalty": 1, "candidates": "opposite_families"}}),
     ["contact.beam_to_beam.candidates: opposite_families needs a braid"]),
    ("interpenetrating-braid", "braid_stretch",
     _set(("braid", "interweave", "amplitude"), 0.11),
     ["interpenetrate", "braid.interweave.amplitude"]),
    ("braid-without-interweaving", "braid_stretch",
     _set(("braid", "interweave"), {"amplitude": 0, "every": 10**6}),
     ["interpenetrate", "braid.interweave.amplitude"]),
    ("wire-as-thick-as-the-braid", "tube", _set(("braid", "wire_radius"), 2.0),
     ["braid.wire_radius: must be < braid radius 2.0"]),
    ("elements-beyond-petsc-indices", "bathe_bolourchi",
     _set(("beams", 0, "elements"), 2**31 - 1), ["beams[0].elements: the model would have"]),
    ("wires-beyond-petsc-indices", "tube", _set(("braid", "wires_per_family"), 10**8),
     ["braid: the model would have", "braid.wires_per_family"]),
    ("huge-integer", "tube", _set(("braid", "elements_per_wire"), 10**400),
     ["braid.elements_per_wire: must be <= 2147483647"]),
    ("huge-number", "bathe_bolourchi", _set(("beams", 0, "material", "E"), 10**400),
     ["beams[0].material.E: must be a finite number"]),
    ("too-many-gauss-points", "tube", _set(("contact", "beam_to_surface", "gauss_points"), 10**6),
     ["contact.beam_to_surface.gauss_points: must be <= 64"]),
    ("interweave-period-too-long", "braid_stretch", _set(("braid", "interweave", "every"), 2**31 - 1),
     ["braid.interweave.every: must be <= 1000000"]),
    ("negative-element-count", "bathe_bolourchi", _set(("beams", 0, "elements"), -16),
     ["beams[0].elements: must be >= 1 (got -16)"]),
    ("count-as-string", "bathe_bolourchi", _set(("beams", 0, "elements"), "16"),
     ["beams[0].elements: must be an integer (got a string '16')"]),
    ("number-as-string", "bathe_bolourchi", _set(("beams", 0, "material", "E"), "1.0e7"), None),
    ("nan", "tube", _set(("braid", "radius"), float("nan")), ["braid.radius: must be a finite"]),
    ("inf-as-string", "tube", _set(("braid", "radius"), "inf"), ["braid.radius: must be a finite"]),
    ("tiny-axis-direction", "tube", _set(("surfaces", "tube", "axis", "direction"), [0, 0, 1e-300]),
     None),
    ("tiny-arc-normal", "bathe_bolourchi", _set(("beams", 0, "curve", "normal"), [0, 0, 1e-300]),
     ["beams[0].curve: the geometry cannot be computed in double precision"]),
    ("overflowing-arc-normal", "bathe_bolourchi",
     _set(("beams", 0, "curve", "normal"), [0, 0, 1e300]),
     ["beams[0].curve: the geometry cannot be computed in double precision"]),
    ("overflowing-braid-length", "braid_stretch", _set(("braid", "length"), 1e300),
     ["braid: the geometry cannot be computed in double precision"]),
    ("braid-without-crossings", "tube", _set(("braid", "pitch_angle"), 1e-300), None),
    ("deeply-nested-garbage", "tube", _set(("braid",), nested(3000)),
     ["braid: must be a mapping (got a list [{"]),
    ("unknown-top-level-key", "tensile", _set(("solverr",), {}),
     ["solverr: unknown key (did you mean 'solver'?)"]),
    ("vector-of-two", "bathe_bolourchi", _set(("loads", 0, "force"), [0, 600]),
     ["loads[0].force: must have 3 entries (got 2)"]),
    ("output-dir-empty", "tube", _set(("output", "dir"), ""),
     ["output.dir: must be a non-empty string"]),
    ("output-dir-with-nul", "tube", _set(("output", "dir"), "out\0put"),
     ["output.dir: must not contain a NUL character"]),
    ("output-dir-name-too-long", "tube", _set(("output", "dir"), "o" * 300),
     ["output.dir: the name 'oooo", "is longer than"]),
]


@pytest.mark.parametrize("name,scene_name,edit,fragments", CONTRADICTIONS,
                         ids=[c[0] for c in CONTRADICTIONS])
def test_contradictions(name, scene_name, edit, fragments, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # a relative output.dir lands here, and must not appear
    scene = base(scene_name, tmp_path / "out")
    edit(scene)
    if fragments is None:
        driver.prepare(scene)
    else:
        with pytest.raises(driver.BadInput) as exc:
            driver.prepare(scene)
        for fragment in fragments:
            assert fragment in str(exc.value), str(exc.value)
    assert os.listdir(tmp_path) == []


# --------------------------------------------------------------------- the file itself
GOOD = yaml.safe_dump(tube_scene(), sort_keys=False)
# (id, file content, fragments of the message besides the file name)
FILES = [
    ("empty", b"", ["is empty"]),
    ("comments-only", b"# nothing here\n", ["is empty"]),
    ("not-utf8", b"title: caf\xe9\n" + GOOD.encode(), ["cannot read scene file", "utf-8"]),
    ("binary", random.Random(SEED).randbytes(512), ["cannot read scene file", "utf-8"]),
    ("nul-byte", b"title: a\x00b\n", ["invalid YAML", "special characters are not allowed"]),
    ("unclosed-bracket", b"beams: [\n  {name: bar\n", ["invalid YAML at line"]),
    ("tab-indentation", b"braid:\n\tradius: 2\n", ["invalid YAML at line"]),
    ("top-level-list", b"- 1\n- 2\n", ["must be a mapping of top-level keys"]),
    ("top-level-scalar", b"just some text\n", ["must be a mapping of top-level keys"]),
    ("duplicate-key", GOOD.encode() + b"solver: {steps: 3}\n", ["duplicate key 'solver'"]),
    ("deep-nesting", b"title: " + b"[" * 2000 + b"]" * 2000 + b"\n", ["nested too deeply"]),
    ("integer-of-5000-digits", b"title: 1" + b"0" * 5000 + b"\n", ["invalid YAML", "digits"]),
    ("impossible-date", b"title: 2001-13-45\n", ["invalid YAML", "month must be in 1..12"]),
    ("bad-tagged-scalar", b"braid: {radius: !!float two}\n", ["invalid YAML", "'two'"]),
    ("python-tag", b"title: !!python/object/apply:os.system ['true']\n",
     ["invalid YAML", "could not determine a constructor"]),
]


@pytest.mark.parametrize("name,content,fragments", FILES, ids=[f[0] for f in FILES])
def test_bad_files(name, content, fragments, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "scene.yaml"
    path.write_bytes(content)
    with pytest.raises(driver.BadInput) as exc:
        driver.prepare(str(path))
    message = str(exc.value)
    assert str(path) in message, message
    for fragment in fragments:
        assert fragment in message, message
    assert os.listdir(tmp_path) == ["scene.yaml"]


@pytest.mark.parametrize("kind", ["missing", "directory", "unreadable"])
def test_unopenable_files(kind, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "scene.yaml"
    if kind == "directory":
        path.mkdir()
    elif kind == "unreadable":
        path.write_text(GOOD)
        path.chmod(0)
        if os.access(path, os.R_OK):
            path.chmod(0o644)
            pytest.skip("running as root: chmod 000 does not stop reading the file")
    before = sorted(os.listdir(tmp_path))
    with pytest.raises(driver.BadInput) as exc:
        driver.prepare(str(path))
    assert f"cannot read scene file '{path}'" in str(exc.value)
    assert sorted(os.listdir(tmp_path)) == before


# ------------------------------------------------------------------ the output directory
def _output_setup(kind, tmp_path):
    """(scene output.dir, --out or None, the path the message must name, key)."""
    blocker = tmp_path / "a_file"
    blocker.write_text("not a directory\n")
    if kind == "dir-is-a-file":
        return str(blocker), None, str(blocker), "output.dir"
    if kind == "dir-below-a-file":
        return str(blocker / "run"), None, str(blocker), "output.dir"
    if kind == "dir-is-a-dangling-symlink":
        (tmp_path / "link").symlink_to(tmp_path / "nowhere")
        return str(tmp_path / "link"), None, str(tmp_path / "link"), "output.dir"
    if kind == "out-is-a-file":
        return str(tmp_path / "fine"), str(blocker), str(blocker), "--out"
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    if os.access(locked, os.W_OK):
        locked.chmod(0o755)
        pytest.skip("running as root: a read-only directory is still writable")
    return str(locked / "run"), None, str(locked), "output.dir"


@pytest.mark.parametrize("kind", ["dir-is-a-file", "dir-below-a-file", "dir-is-a-dangling-symlink",
                                  "out-is-a-file", "dir-not-writable"])
def test_output_directory(kind, tmp_path):
    out_dir, out, named, key = _output_setup(kind, tmp_path)
    scene = base("tube", out_dir)
    before = sorted(os.listdir(tmp_path))
    with pytest.raises(driver.BadInput) as exc:
        driver.prepare(scene, out)
    assert str(exc.value).startswith(f"{key}: '{named}'"), str(exc.value)
    assert sorted(os.listdir(tmp_path)) == before
    assert (tmp_path / "a_file").read_text() == "not a directory\n"


def test_existing_output_directory_is_accepted(tmp_path):
    (tmp_path / "out").mkdir()
    assert driver.prepare(base("tube", tmp_path / "out"))[4] == str(tmp_path / "out")


def test_prepare_or_report_prints_the_message(tmp_path, capsys):
    scene = base("tube", tmp_path / "out")
    scene["braid"]["radius"] = -2.0
    assert driver._prepare_or_report(scene, None) is None
    assert capsys.readouterr().err == "fdpetsc: error: braid.radius: must be > 0 (got -2.0)\n"


# ------------------------------------------------------------------- the real CLI
def _dumpable(m):
    try:
        return read_yaml(yaml.safe_dump(m.scene)) == m.scene
    except (yaml.YAMLError, RecursionError, ValueError):
        return False


def _cli_cases(tmp_path):
    """(id, argv, text stderr must contain, paths that must not exist afterwards)."""
    cases = []
    out = tmp_path / "out"
    # Generated mutants that a YAML file can hold: the CLI says what prepare says.
    picked = [m for m in mutants(base("tube", out), random.Random(f"{SEED}-cli"), 40)
              if _dumpable(m)]
    for i, m in enumerate([m for m in picked if verdict(m, str(out)) == "error"][:1]):
        d = tmp_path / f"mutant{i}"
        d.mkdir()
        with pytest.raises(driver.BadInput) as exc:
            driver.prepare(m.scene)
        cases.append((f"mutant {m}", ["run", write_scene(d, m.scene)], str(exc.value), [out]))
    d = tmp_path / "files"
    d.mkdir()
    (d / "empty.yaml").write_bytes(b"")
    cases.append(("empty", ["check", str(d / "empty.yaml")], "is empty", []))
    (d / "latin1.yaml").write_bytes(b"title: caf\xe9\n")
    cases.append(("not-utf8", ["run", str(d / "latin1.yaml")], "cannot read scene file", []))
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    cases.append(("dir-is-a-file", ["run", write_scene(d, base("tube", blocker), "f.yaml")],
                  f"output.dir: '{blocker}' exists and is not a directory", []))
    cases.append(("out-below-a-file",
                  ["run", write_scene(d, base("tube", out), "o.yaml"), "--out", str(blocker / "o")],
                  f"--out: '{blocker}' exists and is not a directory", [out]))
    narrow = base("tube", out)
    narrow["surfaces"]["tube"]["inner_radius"] = 1.5
    cases.append(("tube-too-narrow", ["check", write_scene(d, narrow, "narrow.yaml")],
                  "surfaces.tube: does not enclose wire braid", [out]))
    return cases


def _tree(root):
    return sorted((d, sorted(ds), sorted(fs)) for d, ds, fs in os.walk(root))


def test_cli_exits_2_and_writes_nothing(tmp_path):
    cases = _cli_cases(tmp_path)
    before = _tree(tmp_path)
    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(lambda c: run_cli(c[1], timeout=120), cases))
    for (name, argv, expected, absent), r in zip(cases, results):
        assert r.returncode == 2, (name, r.stdout, r.stderr)
        assert r.stderr.startswith("fdpetsc: error: "), (name, r.stderr)
        assert expected in r.stderr, (name, r.stderr)
        assert "Traceback" not in r.stderr, (name, r.stderr)
        assert not any(os.path.exists(p) for p in absent), name
    assert _tree(tmp_path) == before  # nothing created anywhere
    assert (tmp_path / "a_file").read_text() == "x"
