"""Variants of one base scene: key overrides → scene files → validation → runs → outcomes.

The common machinery of ``fdpetsc sweep`` and ``fdpetsc study``. A *variant* is the base
scene with some keys replaced, each named by its key path as in scene errors
(``braid.pitch_angle``, ``beams[0].elements``, ``surfaces.tube.inner_radius``). Every variant
has its own directory ``DIR/NNNN``:

    scene.yaml    the variant scene (its output.dir is ``out``, next to it)
    out/          the output of ``fdpetsc run scene.yaml`` (docs/output.md)
    run.log       stdout of that run
    run.err       stderr of that run
    exit_status   its exit status, written when the run has ended

``slurm/sweep_array.sbatch`` writes the same files, so an outcome reads the same however the
variant ran. All variants are validated (scene, model, checks, Terms: what ``fdpetsc run``
refuses with exit status 2) before a file is written or a run starts.
"""
import copy
import json
import math
import os
import re
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import yaml

from fdpetsc.scene import SceneError, read_yaml
from fdpetsc.scene._check import index, join, keys, mapping, string

SCENE, OUT, LOG, ERR, EXIT_STATUS = "scene.yaml", "out", "run.log", "run.err", "exit_status"

_KEY = re.compile(r"[A-Za-z0-9_\-]+(\[\d+\])*(\.[A-Za-z0-9_\-]+(\[\d+\])*)*")
_PART = re.compile(r"([A-Za-z0-9_\-]+)|\[(\d+)\]")


class VariantError(Exception):
    """Bad input of a sweep or study (exit status 2): the message names the variant and key."""


# ------------------------------------------------------------------------- key paths


def key_parts(key):
    """``"beams[0].section.radius"`` → ``("beams", 0, "section", "radius")``; ValueError when
    the text is not a key path."""
    if not isinstance(key, str) or not _KEY.fullmatch(key):
        raise ValueError(f"{key!r} is not a scene key path (names joined by '.', list entries "
                         "as [i]: braid.pitch_angle, beams[0].elements)")
    return tuple(name if name else int(i) for name, i in _PART.findall(key))


def override(base, values):
    """A deep copy of the scene mapping ``base`` with ``values`` (key path → value) set.

    Missing mappings on the way are created (``solver.steps`` in a scene without a solver
    section); list entries must exist. ValueError names the key.
    """
    scene = copy.deepcopy(base)
    for key, value in values.items():
        parts = key_parts(key)
        node, where = scene, ""
        for part, nxt in zip(parts[:-1], parts[1:]):
            node = _child(node, part, where, key, create=not isinstance(nxt, int))
            where = index(where, part) if isinstance(part, int) else join(where, part)
        _child(node, parts[-1], where, key, create=False)
        node[parts[-1]] = copy.deepcopy(value)
    return scene


def _child(node, part, where, key, create):
    if isinstance(part, int):
        if not isinstance(node, list):
            raise ValueError(f"{key}: {where} is not a list, so [{part}] selects nothing")
        if part >= len(node):
            raise ValueError(f"{key}: {where} has {len(node)} entries, no [{part}]")
        return node[part]
    if not isinstance(node, dict):
        raise ValueError(f"{key}: {where or 'the scene'} is not a mapping, so it has no key "
                         f"'{part}'")
    if create and node.get(part) is None:
        node[part] = {}
    return node.get(part)


def show(value):
    """A value as a table cell and in messages: strings as they are, the rest as JSON."""
    return value if isinstance(value, str) else json.dumps(value)


# -------------------------------------------------------------------- definition files


@dataclass(frozen=True)
class Definition:
    """What sweep and study files share: the base scene, fixed overrides, the output dir."""
    path: Path            # the sweep / study file
    base_path: Path
    base: dict            # the base scene mapping
    fixed: dict           # ``set``: key path → value for every variant
    out: Path             # absolute


def read_definition(path):
    """The YAML mapping of a sweep or study file (SceneError naming the file)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise SceneError("", f"cannot read it: {getattr(e, 'strerror', None) or e}",
                         str(p)) from None
    data = read_yaml(text, str(p))
    mapping(data, "", "a mapping of top-level keys")
    return data


def key_list(v, path):
    """A mapping key path → value (``set``, ``parameters``); SceneError naming a bad key."""
    mapping(v, path)
    for k in v:
        try:
            key_parts(k)
        except ValueError as exc:
            raise SceneError(index(path, k), str(exc)) from None
        if k == "output.dir":
            raise SceneError(index(path, k), "is set by fdpetsc: every variant writes into its "
                                             "own directory (OUT/…/NNNN/out)")
    return dict(v)


def parse_definition(data, path, allowed, required=()):
    """The shared keys (base, set, out) of a sweep or study file; ``allowed`` and
    ``required`` list the file's own keys."""
    path = Path(path).resolve()
    keys(data, "", ("base", "set", "out") + tuple(allowed), required=("base",) + tuple(required))
    base_path = (path.parent / string(data["base"], "base")).resolve()
    try:
        base = read_yaml(base_path.read_text(encoding="utf-8"), str(base_path))
    except (OSError, UnicodeDecodeError) as e:
        raise SceneError("base", f"cannot read the base scene '{base_path}': "
                                 f"{getattr(e, 'strerror', None) or e}") from None
    mapping(base, "base", "a scene file (a mapping of top-level keys)")
    fixed = key_list(data.get("set") or {}, "set")
    out = Path(string(data["out"], "out")) if "out" in data else Path("out") / path.stem
    return Definition(path, base_path, base, fixed, (path.parent / out).resolve())


# -------------------------------------------------------------------------- variants


@dataclass(frozen=True)
class Variant:
    id: str           # directory name: zero-padded position
    values: dict      # the keys this variant varies (key path → value), in definition order
    scene: dict       # the complete scene mapping

    def label(self, noun):
        what = ", ".join(f"{k} = {show(v)}" for k, v in self.values.items())
        return f"{noun} {self.id}" + (f" ({what})" if what else "")


def make_variants(definition, value_sets, noun):
    """One Variant per mapping of ``value_sets`` (key path → value) on the definition's base
    with its ``set`` keys; VariantError names the variant and key."""
    width = max(4, len(str(len(value_sets) - 1)))
    out = []
    for i, values in enumerate(value_sets):
        v = Variant(f"{i:0{width}d}", dict(values), {})
        try:
            scene = override(definition.base, {**definition.fixed, **values, "output.dir": OUT})
        except ValueError as exc:
            raise VariantError(f"{v.label(noun)}: {exc}") from None
        out.append(Variant(v.id, v.values, scene))
    return out


def validate(variants, noun, root):
    """Everything ``fdpetsc run`` would refuse (scene, model, braid clearance, Terms), for
    every variant, before anything is written: the parsed Scenes, or VariantError."""
    from fdpetsc.driver import BadInput, prepare

    scenes = []
    for v in variants:
        try:
            scenes.append(prepare(v.scene, os.path.join(root, v.id, OUT))[0])
        except BadInput as exc:
            raise VariantError(f"{v.label(noun)}: {exc}") from None
    return scenes


def check_qois(variants, scenes, qois, noun):
    """Every QoI can be read from every variant's output (VariantError naming both)."""
    for v, scene in zip(variants, scenes):
        for q in qois:
            try:
                q.check(scene)
            except ValueError as exc:
                what = q.name if q.name == q.quantity.name else f"{q.name} ({q.quantity.name})"
                raise VariantError(f"{v.label(noun)}: quantity {what}: {exc}") from None


def write_variants(variants, root, manifest_path, noun, source):
    """DIR/NNNN/scene.yaml for every variant. A directory left by an earlier sweep or study
    (its manifest exists) is replaced; any other existing DIR is refused."""
    root = Path(root)
    if root.exists():
        if not Path(manifest_path).exists():
            raise VariantError(f"{root} exists and was not written by fdpetsc; choose another "
                               "--out")
        shutil.rmtree(root)
    for v in variants:
        d = root / v.id
        d.mkdir(parents=True)
        head = f"# {v.label(noun)} of {source}, written by fdpetsc\n"
        (d / SCENE).write_text(head + yaml.safe_dump(v.scene, sort_keys=False), encoding="utf-8")


def write_json(path, data):
    """Replace ``path`` atomically (a reader never sees half a file)."""
    tmp = f"{path}.tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(data, f, indent=1, sort_keys=False)
        f.write("\n")
    os.replace(tmp, path)


# ------------------------------------------------------------------------------ runs


def run_variant(directory, ranks=None, petsc_args=()):
    """``fdpetsc run scene.yaml [--np N] [PETSc options]`` in a variant's directory: stdout
    to run.log, stderr to run.err, then exit_status. Returns the exit status."""
    from fdpetsc._env import configure_environment

    d = Path(directory)
    (d / EXIT_STATUS).unlink(missing_ok=True)
    cmd = ([sys.executable, "-m", "fdpetsc", "run", str(d / SCENE)]
           + (["--np", str(ranks)] if ranks else []) + list(petsc_args))
    with open(d / LOG, "w") as log, open(d / ERR, "w") as err:
        status = subprocess.call(cmd, stdout=log, stderr=err, cwd=str(d),
                                 env=configure_environment(dict(os.environ)))
    (d / EXIT_STATUS).write_text(f"{status}\n")
    return status


def run_variants(directories, ranks=None, jobs=1, petsc_args=(), on_done=None):
    """Run every variant, ``jobs`` at a time; ``on_done(directory)`` after each one. A
    failing variant does not stop the others."""
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(run_variant, d, ranks, petsc_args): d for d in directories}
        for f in as_completed(futures):
            f.result()
            if on_done is not None:
                on_done(futures[f])


# -------------------------------------------------------------------------- outcomes

STATUSES = ("converged", "failed", "crashed", "unfinished", "not_run")


@dataclass(frozen=True)
class Outcome:
    """How a variant's run ended (docs/sweep.md "Failures"). Counts are NaN without run.json."""
    status: str
    reason: str
    wall_s: float               # run.json wall_s.total: the run after the model was built
    steps: float
    cut_steps: float
    newton_iterations: float


def _last_message(path):
    """The last line of a log that says something (not blank, not a rule of dashes)."""
    try:
        lines = Path(path).read_text(errors="replace").splitlines()
    except OSError:
        return ""
    said = [ln.strip() for ln in lines if re.search(r"[A-Za-z0-9]", ln)]
    return said[-1] if said else ""


def read_outcome(directory):
    """The Outcome of a variant from its exit_status, out/run.json and run.err."""
    d = Path(directory)
    info = None
    if (d / OUT / "run.json").exists():
        with open(d / OUT / "run.json") as f:
            info = json.load(f)
    status_text = (d / EXIT_STATUS).read_text().strip() if (d / EXIT_STATUS).exists() else None
    nan = math.nan
    counts = ((info.get("wall_s", {}).get("total", nan), info.get("steps", nan),
               info.get("cut_steps", nan), info.get("newton_iterations", nan))
              if info else (nan,) * 4)
    if status_text is None:
        if info is None:
            return Outcome("not_run", "not run (yet)", *counts)
        return Outcome("unfinished", f"no exit status: still running or killed (run.json status "
                                     f"{info.get('status')}, λ = {info.get('load_factor')})",
                       *counts)
    code = int(status_text)
    run_status = info.get("status") if info else None
    if code == 0 and run_status == "converged":
        return Outcome("converged", "", *counts)
    if code == 1 and run_status == "failed":
        return Outcome("failed", str(info.get("message", "")), *counts)
    said = _last_message(d / ERR)
    how = f"killed by signal {-code}" if code < 0 else f"exit status {code}"
    return Outcome("crashed", how + (f": {said}" if said else ""), *counts)


def read_qois(directory, qois):
    """QoI values of a converged variant: (list of floats per QoI's columns, problem text).
    A QoI that cannot be read gives NaNs and names itself in the problem text."""
    values, problems = [], []
    for q in qois:
        try:
            values.append(q.read(str(Path(directory) / OUT)))
        except (OSError, KeyError, IndexError, ValueError, TypeError) as exc:
            values.append([math.nan] * len(q.columns))
            problems.append(f"quantity {q.name}: {type(exc).__name__}: {exc}")
    return values, "; ".join(problems)
