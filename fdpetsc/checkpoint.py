"""checkpoint.h5: what a run needs to continue from its last converged step as if it had
not stopped (``fdpetsc run SCENE --restart``; docs/output.md "checkpoint.h5", docs/solver.md
"Restart").

It holds the gathered DOF vector U and the base triads Λ_n (so it is independent of the
number of ranks), λ and the load-step controller's state (``LoadStepper.checkpoint``), every
Term's state between steps (``Problem.checkpoint``), the timers, and a SHA-256 digest of each
section of the validated scene. Rank 0 replaces it atomically after each converged step's
output, so it never names a step whose output is incomplete.

File layout: a state tree of nested dicts; arrays are datasets, dicts are groups, every other
value of a group is JSON text in its string dataset ``_json`` (floats round-trip exactly).
"""
import csv
import dataclasses
import hashlib
import json
import os
from collections.abc import Mapping
from pathlib import PurePath

import h5py
import numpy as np

from fdpetsc.output import CHECKPOINT, atomic_path

FORMAT = "fdpetsc checkpoint"
VERSION = 1
# Scene fields that change neither the solution nor the files written: not compared.
# output.dir is left out too: the checkpoint is found there (--out or a moved scene file).
UNCOMPARED = ("title", "source", "base_dir", "overrides")  # overrides: in the sections
# Compared, but a restart may change it: the load-step controller and Newton's settings decide
# how the same problem is solved (a run that stalled continues with smaller increments or
# tighter limits), not which problem.
# Line contact has a digest of its own and may be added (or changed) by a restart too: a
# run whose point contact stalls where wires lie along each other continues with it (the
# beam-to-beam contact's stats record from which step, ``line_contact_since_step``).
LINE_CONTACT = "contact.beam_to_beam.line_contact"
RESTART_MAY_CHANGE = ("solver", LINE_CONTACT)
_JSON = "_json"


class CheckpointError(Exception):
    """No usable checkpoint: missing, unreadable, or written for another scene."""


def _plain(value):
    """The scene as JSON values (dataclasses → dicts, tuples → lists, paths → strings)."""
    if dataclasses.is_dataclass(value):
        # A field added to the scene later, at its default, leaves the digest of the scenes
        # written before it unchanged, so their checkpoints still restart.
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)
                if not (f.metadata.get("compared_when_set")
                        and getattr(value, f.name) == f.default)}
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_plain(v) for v in value]
    if isinstance(value, PurePath):
        return str(value)
    if isinstance(value, np.generic):
        return value.item()
    return value


def scene_digest(scene):
    """Section name → SHA-256 of the validated section (defaults filled in)."""
    out = {}
    for f in dataclasses.fields(scene):
        if f.name in UNCOMPARED:
            continue
        value = _plain(getattr(scene, f.name))
        if f.name == "output":
            value.pop("dir")
        if f.name == "contact" and value.get("beam_to_beam"):
            line = value["beam_to_beam"].pop("line_contact", None)
            if line is not None:
                out[LINE_CONTACT] = _sha(line)
        out[f.name] = _sha(value)
    return out


def _sha(value):
    return hashlib.sha256(json.dumps(value, sort_keys=True).encode()).hexdigest()


def _write(group, tree):
    plain = {}
    for key, value in tree.items():
        if isinstance(value, np.ndarray):
            group.create_dataset(key, data=value)
        elif isinstance(value, dict):
            _write(group.create_group(key), value)
        else:
            plain[key] = value
    # A dataset, not an attribute: attributes are limited to 64 kB (per-step lists grow).
    group.create_dataset(_JSON, data=json.dumps(plain, default=_plain))


def _read(group):
    tree = json.loads(group[_JSON].asstr()[()])
    for key, item in group.items():
        if key != _JSON:
            tree[key] = _read(item) if isinstance(item, h5py.Group) else item[()]
    return tree


def save(out_dir, digest, problem, stepper):
    """Write the checkpoint of the step just converged (collective; rank 0 writes)."""
    state = problem.checkpoint()
    if state is None:
        return
    tree = {"format": FORMAT, "version": VERSION, "step": stepper.steps_done,
            "load_factor": stepper.lam, "ranks": problem.comm.getSize(), "scene": digest,
            "problem": state, "stepper": stepper.checkpoint()}
    with atomic_path(os.path.join(out_dir, CHECKPOINT)) as tmp, h5py.File(tmp, "w") as h5:
        _write(h5, tree)


def _steps_on_disk(out_dir, scene):
    """Steps the output holds (monitors.csv, and results.h5 when written)."""
    with open(os.path.join(out_dir, "monitors.csv"), newline="") as f:
        steps = {int(r[0]) for r in list(csv.reader(f))[1:] if r and r[0].isdigit()}
    if scene.output.hdf5:
        with h5py.File(os.path.join(out_dir, "results.h5"), "r") as h5:
            steps &= {int(n) for n in h5["steps"]}
    return steps


def read(path):
    """The state tree of a checkpoint file (CheckpointError if missing or unreadable)."""
    if not os.path.exists(path):
        raise CheckpointError(f"{path}: no checkpoint to restart from (a run writes it after "
                              "each converged step; run without --restart to start)")
    try:
        with h5py.File(path, "r") as h5:
            tree = _read(h5)
    except (OSError, KeyError, ValueError) as exc:
        raise CheckpointError(f"{path}: not a readable checkpoint ({exc})") from None
    if tree.get("format") != FORMAT or tree.get("version") != VERSION:
        raise CheckpointError(f"{path}: not a checkpoint of this fdpetsc version (format "
                              f"{tree.get('format')!r}, version {tree.get('version')!r})")
    return tree


def _load(out_dir, scene, term_names):
    path = os.path.join(out_dir, CHECKPOINT)
    tree = read(path)
    now = scene_digest(scene)
    changed = sorted(k for k in set(now) | set(tree["scene"]) if now.get(k) != tree["scene"].get(k))
    refused = [k for k in changed if k not in RESTART_MAY_CHANGE]
    if refused:
        raise CheckpointError(f"{path} belongs to a different scene: section(s) "
                              f"{', '.join(refused)} changed since it was written (a restart "
                              "continues the same scene, only `solver` and "
                              "`contact.beam_to_beam.line_contact` may change; run without "
                              "--restart to start over)")
    tree["changed_sections"] = changed
    if list(tree["problem"]["term_names"]) != list(term_names):
        raise CheckpointError(f"{path} was written with the Terms {tree['problem']['term_names']}, "
                              f"this scene has {list(term_names)}")
    try:
        on_disk = _steps_on_disk(out_dir, scene)
    except (OSError, KeyError) as exc:
        raise CheckpointError(f"{out_dir}: the output files of the checkpoint's run are "
                              f"missing or unreadable ({exc})") from None
    if not set(range(tree["step"] + 1)) <= on_disk:
        raise CheckpointError(f"{out_dir}: monitors.csv / results.h5 lack steps up to the "
                              f"checkpoint's step {tree['step']}: they are not the files of "
                              "its run")
    return tree


def load(mpi, out_dir, scene, term_names):
    """The checkpoint tree of ``out_dir`` on every rank (collective: rank 0 reads it).

    CheckpointError when there is none, it is unreadable, it was written for a scene that
    differs in any compared section but ``solver`` or with other Terms, or the output files
    do not reach its step. ``changed_sections`` lists the compared sections that differ.
    """
    result = None
    if mpi.Get_rank() == 0:
        try:
            result = _load(out_dir, scene, term_names)
        except CheckpointError as exc:
            result = exc
    result = mpi.bcast(result)
    if isinstance(result, CheckpointError):
        raise result
    return result
