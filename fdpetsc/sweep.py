"""``fdpetsc sweep``: one base scene over a grid of key values, run here or as a Slurm array.

The sweep file (docs/sweep.md) names the base scene and, under ``parameters``, scene key paths
with lists of values. The points are the full grid of those lists (``itertools.product`` in
the file's order, the last parameter fastest); the keys of one ``zip`` group take their
values together (i-th with i-th) and count as one axis of the grid. Every point becomes
OUT/points/NNNN (see fdpetsc.variants), all validated before anything runs; the gathered
OUT/sweep.csv has one row per point and OUT/plots/ one PNG per quantity against each
parameter.
"""
import csv
import itertools
import math
import shlex
from dataclasses import dataclass
from pathlib import Path

from fdpetsc import variants as V
from fdpetsc.quantities import QoiSpec, QUANTITIES, parse_qoi
from fdpetsc.scene import SceneError
from fdpetsc.scene._check import index

MANIFEST, POINTS, TABLE, PLOTS, SBATCH = "sweep.json", "points", "sweep.csv", "plots", "sweep.sbatch"
RUN_COLUMNS = ("status", "reason", "wall_s", "steps", "cut_steps", "newton_iterations")
ROOT = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class Sweep:
    definition: V.Definition
    parameters: dict       # key path → list of values, in file order
    zip: tuple             # groups (tuples of keys) whose values go together
    qois: list             # QoiSpec; empty: every monitor of the scene


def parse_sweep(path):
    """The sweep file → Sweep (SceneError naming the key of the sweep file)."""
    data = V.read_definition(path)
    d = V.parse_definition(data, path, ("parameters", "zip", "quantities"),
                           required=("parameters",))
    params = V.key_list(data["parameters"], "parameters")
    if not params:
        raise SceneError("parameters", "must name at least one scene key")
    for k, values in params.items():
        if not isinstance(values, list) or not values:
            raise SceneError(index("parameters", k), "must be a non-empty list of values")
        if k in d.fixed:
            raise SceneError(index("parameters", k), "is also fixed under set")
    groups, grouped = [], {}
    zp = data.get("zip") or []
    if not isinstance(zp, list):
        raise SceneError("zip", "must be a list of groups (lists of parameter keys)")
    for i, g in enumerate(zp):
        gp = index("zip", i)
        if not isinstance(g, list) or len(g) < 2:
            raise SceneError(gp, "must be a list of at least two parameter keys")
        for k in g:
            if k not in params:
                raise SceneError(gp, f"'{k}' is not one of the parameters")
            if k in grouped:
                raise SceneError(gp, f"'{k}' is already in zip[{grouped[k]}]")
            grouped[k] = i
        lengths = {k: len(params[k]) for k in g}
        if len(set(lengths.values())) != 1:
            raise SceneError(gp, "the keys of a zip group need lists of equal length (got "
                                 + ", ".join(f"{k}: {n}" for k, n in lengths.items()) + ")")
        groups.append(tuple(g))
    return Sweep(d, params, tuple(groups), parse_qois(data.get("quantities") or []))


def parse_qois(entries):
    if not isinstance(entries, list):
        raise SceneError("quantities", "must be a list of {name, qoi, …}")
    qois = [parse_qoi(e, index("quantities", i)) for i, e in enumerate(entries)]
    seen = set(RUN_COLUMNS) | {"point"}
    for i, q in enumerate(qois):
        if q.name in seen:
            raise SceneError(index("quantities", i), f"name '{q.name}' is taken (names must "
                                                     "be unique and not a run column)")
        seen.add(q.name)
    return qois


def grid(parameters, groups=()):
    """The points: one mapping key → value each, full grid over the axes (a zip group is one
    axis, placed where the first of its keys stands in ``parameters``), last axis fastest."""
    group_of = {k: g for g in groups for k in g}
    axes, done = [], set()
    for k in parameters:
        if k in done:
            continue
        g = group_of.get(k, (k,))
        done.update(g)
        axes.append([{key: parameters[key][i] for key in g}
                     for i in range(len(parameters[g[0]]))])
    points = []
    for combo in itertools.product(*axes):
        merged = {}
        for part in combo:
            merged.update(part)
        points.append({k: merged[k] for k in parameters})
    return points


def default_qois(scene):
    """Without ``quantities``: every monitor at the last step."""
    return [QoiSpec(m.name, QUANTITIES["final_monitor"], (("monitor", m.name),))
            for m in scene.output.monitors]


def qoi_entry(q):
    return {"name": q.name, "qoi": q.quantity.name, **dict(q.params)}


# --------------------------------------------------------------------------- command


def validated_points(sweep, root):
    """The sweep's points and QoIs, every point checked as ``fdpetsc run`` checks it before
    solving and every QoI readable from it (VariantError otherwise); nothing written."""
    points = V.make_variants(sweep.definition, grid(sweep.parameters, sweep.zip), "point")
    scenes = V.validate(points, "point", root)
    qois = sweep.qois or default_qois(scenes[0])
    V.check_qois(points, scenes, qois, "point")
    return points, qois


def expand(path, out=None):
    """Parse, expand and validate the sweep, then write OUT/points and OUT/sweep.json.
    Returns OUT (a Path). SceneError / VariantError for bad input, nothing written then."""
    try:
        sweep = parse_sweep(path)
    except SceneError as exc:
        raise V.VariantError(f"{path}: {exc}") from None
    out = Path(out).resolve() if out else sweep.definition.out
    points, qois = validated_points(sweep, out / POINTS)
    V.write_variants(points, out / POINTS, out / MANIFEST, "point", sweep.definition.path)
    V.write_json(out / MANIFEST, {
        "kind": "sweep", "source": str(sweep.definition.path),
        "base": str(sweep.definition.base_path), "set": sweep.definition.fixed,
        "parameters": list(sweep.parameters), "zip": [list(g) for g in sweep.zip],
        "quantities": [qoi_entry(q) for q in qois],
        "points": [{"id": p.id, "values": p.values} for p in points]})
    return out


def _point_line(manifest, point_id, outcome):
    values = next(p["values"] for p in manifest["points"] if p["id"] == point_id)
    what = ", ".join(f"{k} = {V.show(v)}" for k, v in values.items())
    tail = f" in {outcome.wall_s:.3g} s" if math.isfinite(outcome.wall_s) else ""
    why = f": {outcome.reason}" if outcome.reason else ""
    return f"point {point_id} ({what}): {outcome.status}{tail}{why}"


def command(path, out=None, slurm=False, ranks=None, jobs=1, gather_dir=None, petsc_args=()):
    """``fdpetsc sweep``: exit status 0 every point converged, 1 some did not (sweep.csv says
    why), 2 bad input (nothing run)."""
    from fdpetsc.cli import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK
    from fdpetsc.driver import _error, _say

    if gather_dir is not None:
        try:
            return EXIT_OK if gather(gather_dir) else EXIT_FAILED
        except V.VariantError as exc:
            _error(exc)
            return EXIT_BAD_INPUT
    try:
        out = expand(path, out)
    except V.VariantError as exc:
        _error(exc)
        return EXIT_BAD_INPUT
    manifest = read_manifest(out)
    n = len(manifest["points"])
    if slurm:
        write_sbatch(out, n, ranks, jobs, petsc_args)
        _say(f"wrote {n} points to {out / POINTS} and {out / SBATCH}")
        _say(f"submit:  sbatch {out / SBATCH}")
        _say(f"then:    fdpetsc sweep --gather {out}")
        return EXIT_OK
    _say(f"sweep: {n} points in {out / POINTS}, {jobs} at a time")
    V.run_variants([out / POINTS / p["id"] for p in manifest["points"]], ranks, jobs,
                   petsc_args, on_done=lambda d: _say(
                       _point_line(manifest, d.name, V.read_outcome(d))))
    return EXIT_OK if gather(out) else EXIT_FAILED


# ----------------------------------------------------------------------------- Slurm


def write_sbatch(out, n, ranks=None, jobs=None, petsc_args=()):
    """OUT/sweep.sbatch: slurm/sweep_array.sbatch with this sweep's array range and ranks."""
    ranks = ranks or 1
    throttle = f"%{jobs}" if jobs and jobs > 1 else ""
    generic = ROOT / "slurm" / "sweep_array.sbatch"
    args = " ".join(shlex.quote(a) for a in [str(out)] + list(petsc_args))
    text = f"""#!/usr/bin/env bash
# Sweep {out.name}: {n} points; Slurm array task i runs point i ({out / POINTS}/NNNN)
# through {generic} (its header documents the resources).
# Written by `fdpetsc sweep --slurm`. Submit (from any directory):
#   sbatch {out / SBATCH}
# When the array has finished, gather the points into {out / TABLE}:
#   {ROOT / '.venv/bin/fdpetsc'} sweep --gather {out}
# or queue that behind the array:
#   sbatch --dependency=afterany:JOBID --wrap "{ROOT / '.venv/bin/fdpetsc'} sweep --gather {out}"
# Without Slurm, `bash {out / SBATCH}` runs every point, one after another, then gathers.
#SBATCH --job-name=sweep-{out.name}
#SBATCH --array=0-{n - 1}{throttle}
#SBATCH --ntasks={ranks}
#SBATCH --cpus-per-task=1
#SBATCH --mem-per-cpu=4G
#SBATCH --time=04:00:00
#SBATCH --output={out}/slurm-%A_%a.log
export FDPETSC_ROOT={shlex.quote(str(ROOT))}
export FDPETSC_RANKS=${{FDPETSC_RANKS:-{ranks}}}
exec bash {shlex.quote(str(generic))} {args}
"""
    (out / SBATCH).write_text(text)


# ---------------------------------------------------------------------------- gather


def read_manifest(out):
    p = Path(out) / MANIFEST
    if not p.exists():
        raise V.VariantError(f"{out}: not a sweep directory (no {MANIFEST}; write one with "
                             "fdpetsc sweep SWEEP.yaml --out DIR)")
    import json

    with open(p) as f:
        return json.load(f)


def _cell(x):
    if isinstance(x, float):
        return "nan" if math.isnan(x) else f"{x:.10g}"
    return V.show(x) if not isinstance(x, int) else str(x)


def gather(out):
    """OUT/sweep.csv and OUT/plots/*.png from the points' outcomes and QoIs. True when every
    point converged."""
    out = Path(out).resolve()
    manifest = read_manifest(out)
    qois = [parse_qoi(e, index("quantities", i)) for i, e in enumerate(manifest["quantities"])]
    columns = [c for q in qois for c in q.columns]
    rows = []
    for p in manifest["points"]:
        d = out / POINTS / p["id"]
        o = V.read_outcome(d)
        reason = o.reason
        if o.status == "converged":
            values, problem = V.read_qois(d, qois)
            values = [x for v in values for x in v]
            reason = problem
        else:
            values = [math.nan] * len(columns)
        rows.append({"point": p["id"], **{k: p["values"][k] for k in manifest["parameters"]},
                     "status": o.status, "reason": reason, "wall_s": o.wall_s,
                     "steps": o.steps, "cut_steps": o.cut_steps,
                     "newton_iterations": o.newton_iterations, **dict(zip(columns, values))})
    header = ["point"] + manifest["parameters"] + list(RUN_COLUMNS) + columns
    with open(out / f"{TABLE}.tmp", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for r in rows:
            w.writerow([_cell(r[k]) for k in header])
    (out / f"{TABLE}.tmp").replace(out / TABLE)
    plot(out / PLOTS, rows, manifest["parameters"], [list(g) for g in manifest["zip"]], columns)
    bad = [r for r in rows if r["status"] != "converged"]
    print(f"gathered {len(rows)} points into {out / TABLE}: {len(rows) - len(bad)} converged"
          + "".join(f"\n  point {r['point']}: {r['status']} {r['reason']}" for r in bad),
          flush=True)
    return not bad


def _numeric(values):
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def plot(directory, rows, parameters, groups, columns):
    """One PNG per quantity column: a panel per parameter, the quantity against it, one line
    per combination of the other axes' values (failed points leave gaps)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.transforms import blended_transform_factory

    directory.mkdir(exist_ok=True)
    partners = {k: set(g) for g in groups for k in g}
    for col in columns:
        fig, axes = plt.subplots(1, len(parameters), figsize=(4.5 * len(parameters), 3.8),
                                 squeeze=False)
        for ax, key in zip(axes[0], parameters):
            together = partners.get(key, {key})
            others = [k for k in parameters if k not in together]
            xs = [r[key] for r in rows]
            numeric = _numeric(xs)
            labels = list(dict.fromkeys(V.show(x) for x in xs))

            def at(x):
                return x if numeric else labels.index(V.show(x))

            lines = {}
            for r in rows:
                lines.setdefault(tuple(V.show(r[k]) for k in others), []).append(r)
            for combo, rs in lines.items():
                rs = sorted(rs, key=lambda r: at(r[key]))
                label = ", ".join(f"{k} = {v}" for k, v in zip(others, combo)) or None
                ax.plot([at(r[key]) for r in rs], [r[col] for r in rs], "o-", label=label)
            bad = [at(r[key]) for r in rows if r["status"] != "converged"]
            if bad:
                # no value to plot: mark where along the parameter the points did not converge
                ax.plot(bad, [0.03] * len(bad), "rx", ms=9, label="not converged",
                        transform=blended_transform_factory(ax.transData, ax.transAxes))
            if not numeric:
                ax.set_xticks(range(len(labels)), labels)
            ax.set_xlabel(key)
            ax.set_ylabel(col)
            ax.grid(True, alpha=0.3)
            if (others or bad) and len(lines) <= 8:
                ax.legend(fontsize="small")
        fig.tight_layout()
        fig.savefig(directory / f"{col}.png", dpi=110)
        plt.close(fig)
