"""Quantities of interest (QoIs): named functions that read one number (or a small vector)
from a run's output directory. ``fdpetsc sweep`` and ``fdpetsc study`` gather them.

A QoI is ``read(out_dir, **params) -> float`` (or a sequence of floats for a vector QoI,
whose component names ``components(**params)`` gives). Registering one is the one function
below a ``@quantity`` line; its keyword parameters become the keys a sweep or study file may
give it (docs/sweep.md). The optional ``check(scene, **params)`` raises ValueError when the
scene cannot produce the QoI, so a sweep refuses it before anything runs.
"""
import csv
import difflib
import inspect
import os
from dataclasses import dataclass
from typing import Callable, Optional

import h5py

from fdpetsc.scene._check import SceneError, join, keys, mapping, name


@dataclass(frozen=True)
class Quantity:
    name: str
    read: Callable
    check: Optional[Callable] = None
    components: Optional[Callable] = None  # (**params) → component names, None: a scalar

    @property
    def parameters(self):
        """Keyword parameters of ``read`` (name → default, ``inspect.Parameter.empty`` when
        required)."""
        sig = inspect.signature(self.read).parameters
        return {k: p.default for k, p in list(sig.items())[1:]}


QUANTITIES = {}


def quantity(check=None, components=None):
    """Register the decorated ``read(out_dir, **params)`` under its function name."""
    def register(read):
        QUANTITIES[read.__name__] = Quantity(read.__name__, read, check, components)
        return read
    return register


# --------------------------------------------------------------------------- checks


def _monitor_columns(scene):
    cols = ["load_factor", "newton_iterations", "wall_s"]
    for m in scene.output.monitors:
        cols += [f"{m.name}.{a}" for a in "xyz"]
    return cols


def _check_monitor(scene, column=None, monitor=None):
    if (column is None) == (monitor is None):
        raise ValueError("give exactly one of column (one monitors.csv column, e.g. tip.x) or "
                         "monitor (a monitor name: its x, y, z components)")
    if column is not None and column not in _monitor_columns(scene):
        raise ValueError(f"column '{column}' is not written to monitors.csv by this scene "
                         f"(columns: {', '.join(_monitor_columns(scene))})")
    names = [m.name for m in scene.output.monitors]
    if monitor is not None and monitor not in names:
        raise ValueError(f"monitor '{monitor}' is not in output.monitors "
                         f"({', '.join(names) or 'none'})")


def _needs_results(scene):
    if not scene.output.hdf5:
        raise ValueError("needs results.h5, but the scene sets output.hdf5: false")


def _check_braid(scene):
    if scene.braid is None:
        raise ValueError("needs a braid in the scene")
    _needs_results(scene)


def _check_diameter(scene, statistic="mean"):
    if statistic not in ("mean", "min", "max"):
        raise ValueError(f"statistic must be mean, min or max (got {statistic!r})")
    _check_braid(scene)


def _check_surface(scene):
    if scene.contact.beam_to_surface is None:
        raise ValueError("needs beam-to-surface contact (contact.beam_to_surface)")
    _needs_results(scene)


# ------------------------------------------------------------------------------ QoIs


def _monitor_components(column=None, monitor=None):
    return None if monitor is None else ("x", "y", "z")


@quantity(check=_check_monitor, components=_monitor_components)
def final_monitor(out_dir, column=None, monitor=None):
    """A monitors.csv column (or a monitor's x, y, z) at the last converged step."""
    with open(os.path.join(out_dir, "monitors.csv"), newline="") as f:
        last = list(csv.DictReader(f))[-1]
    if column is not None:
        return float(last[column])
    return [float(last[f"{monitor}.{a}"]) for a in "xyz"]


def _last_braid(out_dir, key):
    from fdpetsc.post.braid import braid_response
    from fdpetsc.post.results import Results

    return float(braid_response(Results(out_dir))[key][-1])


@quantity(check=_check_braid)
def braid_axial_force(out_dir):
    """F at the last step: the axial reaction force summed over the far-end wire ends."""
    return _last_braid(out_dir, "axial_force")


@quantity(check=_check_diameter)
def braid_diameter(out_dir, statistic="mean"):
    """D at the last step in the paper's axial window: its mean, min or max over the nodes."""
    return _last_braid(out_dir, f"d_{statistic}")


@quantity(check=_check_surface)
def surface_pressure(out_dir):
    """The tube's mean contact pressure at the last step (results.h5 step attribute)."""
    with h5py.File(os.path.join(out_dir, "results.h5"), "r") as h5:
        last = sorted(h5["steps"])[-1]
        return float(h5["steps"][last].attrs["surface_pressure"])


def _check_segments(scene, segments):
    _check_surface(scene)
    name = scene.contact.beam_to_surface.surface
    motion = scene.surfaces[name].motion
    if motion is None or motion.type != "stepwise":
        raise ValueError(f"needs a stepwise motion of the tube '{name}'")
    n = len(motion.segments)
    if not isinstance(segments, (list, tuple)) or not segments or any(
            not isinstance(k, int) or isinstance(k, bool) or not 1 <= k <= n for k in segments):
        raise ValueError(f"segments must list segment numbers 1 … {n} (got {segments!r})")


def _segment_components(segments):
    return tuple(f"segment_{k}" for k in segments)


@quantity(check=_check_segments, components=_segment_components)
def segment_mcr(out_dir, segments):
    """MCR [%] of the listed stepwise segments (1 = smallest centre) at the last step: the
    paper's per-segment metal coverage (docs/postprocessing.md)."""
    from fdpetsc.post.coverage import segment_mcr as values
    from fdpetsc.post.results import Results

    mcr = values(Results(out_dir))
    return [float(mcr[k - 1]) for k in segments]


# ------------------------------------------------------------------------- QoI specs


@dataclass(frozen=True)
class QoiSpec:
    """One QoI of a sweep or study file: ``{name, qoi, <parameters of the QoI>}``."""
    name: str
    quantity: Quantity
    params: tuple  # ((key, value), …)

    def check(self, scene):
        if self.quantity.check is not None:
            self.quantity.check(scene, **dict(self.params))

    @property
    def components(self):
        """Component names of a vector QoI, None for a scalar."""
        c = self.quantity.components
        names = c(**dict(self.params)) if c is not None else None
        return None if names is None else tuple(names)

    @property
    def columns(self):
        """Table columns: ``name`` for a scalar, ``name.component`` for a vector."""
        comps = self.components
        return [self.name] if comps is None else [f"{self.name}.{c}" for c in comps]

    def read(self, out_dir):
        """The values of ``columns`` (a list of floats) read from a run's output directory."""
        value = self.quantity.read(out_dir, **dict(self.params))
        return [float(value)] if self.components is None else [float(x) for x in value]


def parse_qoi(v, path, default_name=None):
    """A QoI entry of a sweep or study file → QoiSpec (SceneError naming the key)."""
    mapping(v, path)
    if "qoi" not in v:
        raise SceneError(join(path, "qoi"), f"required key is missing "
                                            f"({' | '.join(sorted(QUANTITIES))})")
    kind = v["qoi"]
    if not isinstance(kind, str) or kind not in QUANTITIES:
        close = difflib.get_close_matches(str(kind), list(QUANTITIES), n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        raise SceneError(join(path, "qoi"), f"no quantity named {kind!r}{hint}; known: "
                                            f"{', '.join(sorted(QUANTITIES))}")
    q = QUANTITIES[kind]
    params = q.parameters
    keys(v, path, ["name", "qoi"] + list(params),
         required=[k for k, d in params.items() if d is inspect.Parameter.empty])
    label = name(v["name"], join(path, "name")) if "name" in v else (default_name or kind)
    return QoiSpec(label, q, tuple((k, v[k]) for k in params if k in v))
