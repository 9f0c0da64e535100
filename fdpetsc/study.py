"""``fdpetsc study``: one case over ladders of settings, one key at a time, against a reference.

Each ladder varies one scene key from the base (the others keep the base's values), its
values listed from the cheapest to the most accurate. For every run i the study records the
quantity of interest q_i and the wall time t_i (run.json ``wall_s.total``) and measures

    e_i = ‖q_i − q_ref‖₂   (|q_i − q_ref| for a scalar QoI),   e_i / ‖q_ref‖₂ relative,

against the exact value ``reference`` of the study file or, without one, the reference run:
the base with every ladder at its last (finest) value. A run is on the Pareto front when no
other run is at most as slow and at most as wrong, and better in one of the two. The
recommended setting of a ladder is its cheapest run with e_i within the stated tolerance.
Runs whose scenes coincide (a ladder value equal to the base, the reference run) run once.
"""
import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fdpetsc import variants as V
from fdpetsc.quantities import parse_qoi
from fdpetsc.scene import SceneError
from fdpetsc.scene._check import index, join, keys, mapping, number

MANIFEST, RUNS = "study.json", "runs"
TABLE, REPORT, PLOT = "study.csv", "study.md", "study.png"
REFERENCE_RUN = "reference"


@dataclass(frozen=True)
class Study:
    definition: V.Definition
    ladders: dict              # key path → values, cheapest first
    qoi: object                # QoiSpec
    reference: object          # tuple of floats (the QoI's columns) or None: the reference run
    tolerance: tuple           # ("relative" | "absolute", value)


def parse_study(path):
    """The study file → Study (SceneError naming the key of the study file)."""
    data = V.read_definition(path)
    d = V.parse_definition(data, path, ("ladders", "quantity", "reference", "tolerance"),
                           required=("ladders", "quantity", "tolerance"))
    ladders = V.key_list(data["ladders"], "ladders")
    if not ladders:
        raise SceneError("ladders", "must name at least one scene key")
    for k, values in ladders.items():
        if not isinstance(values, list) or not values:
            raise SceneError(index("ladders", k), "must be a non-empty list of values, "
                                                  "cheapest first")
        if k in d.fixed:
            raise SceneError(index("ladders", k), "is also fixed under set")
    qoi = parse_qoi(data["quantity"], "quantity")
    reference = None
    if data.get("reference") is not None:
        ref = data["reference"]
        ref = ref if isinstance(ref, list) else [ref]
        if len(ref) != len(qoi.columns):
            raise SceneError("reference", f"needs {len(qoi.columns)} number(s), one per "
                                          f"column of the quantity ({', '.join(qoi.columns)}); "
                                          f"got {len(ref)}")
        reference = tuple(number(x, index("reference", i)) for i, x in enumerate(ref))
    tol = data["tolerance"]
    mapping(tol, "tolerance")
    keys(tol, "tolerance", ("relative", "absolute"))
    if len(tol) != 1:
        raise SceneError("tolerance", "give exactly one of relative or absolute")
    kind = next(iter(tol))
    tolerance = (kind, number(tol[kind], join("tolerance", kind), gt=0))
    return Study(d, ladders, qoi, reference, tolerance)


# --------------------------------------------------------------- errors and choices


def errors(values, reference):
    """e_i = ‖q_i − q_ref‖₂ and e_i / ‖q_ref‖₂ for values (n, m) against reference (m,)."""
    q = np.atleast_2d(np.asarray(values, dtype=float))
    ref = np.asarray(reference, dtype=float)
    e = np.linalg.norm(q - ref, axis=1)
    scale = np.linalg.norm(ref)
    return e, (e / scale if scale > 0 else np.full_like(e, np.nan))


def pareto_front(cost, error):
    """Mask of the runs no other run dominates (cost_j ≤ cost_i and error_j ≤ error_i, one of
    them strictly); runs with a NaN cost or error are never on the front."""
    c, e = np.asarray(cost, float), np.asarray(error, float)
    ok = np.isfinite(c) & np.isfinite(e)
    cj, ej = c[None, :], e[None, :]
    ci, ei = c[:, None], e[:, None]
    dominated = (ok[None, :] & (cj <= ci) & (ej <= ei) & ((cj < ci) | (ej < ei))).any(axis=1)
    return ok & ~dominated


def cheapest_within(cost, error, tolerance):
    """Index of the cheapest run with error ≤ tolerance (NaNs excluded), or None."""
    c, e = np.asarray(cost, float), np.asarray(error, float)
    ok = np.flatnonzero(np.isfinite(c) & (e <= tolerance))
    return int(ok[np.argmin(c[ok])]) if ok.size else None


# --------------------------------------------------------------------------- runs


@dataclass(frozen=True)
class Entry:
    """One row of the study: a ladder's value (key REFERENCE_RUN: the reference run)."""
    key: str
    value: object
    run: int          # index of the distinct run


def entries_and_runs(study):
    """The rows and the distinct runs (variants): identical scenes run once."""
    rows = [(k, v, {k: v}) for k, values in study.ladders.items() for v in values]
    if study.reference is None and len(study.ladders) > 1:
        rows.append((REFERENCE_RUN, None, {k: vs[-1] for k, vs in study.ladders.items()}))
    candidates = V.make_variants(study.definition, [ov for _, _, ov in rows], "run")
    distinct, where, entries = [], {}, []
    for (key, value, _), v in zip(rows, candidates):
        sig = json.dumps(v.scene, sort_keys=True)
        if sig not in where:
            where[sig] = len(distinct)
            distinct.append(v.values)
        entries.append(Entry(key, value, where[sig]))
    return entries, V.make_variants(study.definition, distinct, "run")


def reference_run(study, entries):
    """Index of the reference run, None when the study gives the reference value."""
    if study.reference is not None:
        return None
    last_key = next(reversed(study.ladders)) if len(study.ladders) == 1 else REFERENCE_RUN
    return [e.run for e in entries if e.key == last_key][-1]


def validated_runs(study, root):
    """``entries_and_runs`` with every run checked as ``fdpetsc run`` checks it before
    solving and the quantity readable from it (VariantError otherwise); nothing written."""
    entries, runs = entries_and_runs(study)
    V.check_qois(runs, V.validate(runs, "run", root), [study.qoi], "run")
    return entries, runs


def command(path, out=None, ranks=None, petsc_args=()):
    """``fdpetsc study``: exit status 0 all runs converged, 1 some did not (the table says
    why; without the reference run nothing can be compared), 2 bad input (nothing run)."""
    from fdpetsc.cli import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK
    from fdpetsc.driver import _error, _say

    try:
        try:
            study = parse_study(path)
        except SceneError as exc:
            raise V.VariantError(f"{path}: {exc}") from None
        out = Path(out).resolve() if out else study.definition.out
        entries, runs = validated_runs(study, out / RUNS)
        V.write_variants(runs, out / RUNS, out / MANIFEST, "run", study.definition.path)
    except V.VariantError as exc:
        _error(exc)
        return EXIT_BAD_INPUT
    V.write_json(out / MANIFEST, {"kind": "study", "source": str(study.definition.path),
                                  "runs": [{"id": r.id, "values": r.values} for r in runs]})
    _say(f"study: {len(runs)} runs in {out / RUNS}, one after another")
    for r in runs:
        V.run_variant(out / RUNS / r.id, ranks, petsc_args)
        o = V.read_outcome(out / RUNS / r.id)
        _say(f"{r.label('run')}: {o.status} in {o.wall_s:.3g} s"
             + (f": {o.reason}" if o.reason else ""))
    result = evaluate(study, entries, runs, out)
    write_outputs(out, study, entries, runs, result)
    for line in result["summary"]:
        _say(line)
    ok = all(o.status == "converged" for o in result["outcomes"]) and result["reference"]
    return EXIT_OK if ok else EXIT_FAILED


def evaluate(study, entries, runs, out):
    """Outcomes, QoIs, errors, Pareto front and recommendations of the finished runs."""
    outcomes = [V.read_outcome(out / RUNS / r.id) for r in runs]
    values = np.full((len(runs), len(study.qoi.columns)), np.nan)
    problems = [o.reason for o in outcomes]
    for i, (r, o) in enumerate(zip(runs, outcomes)):
        if o.status == "converged":
            v, problems[i] = V.read_qois(out / RUNS / r.id, [study.qoi])
            values[i] = v[0]
    cost = np.array([o.wall_s for o in outcomes])
    ref_run = reference_run(study, entries)
    reference = study.reference
    if reference is None and np.all(np.isfinite(values[ref_run])):
        reference = tuple(values[ref_run])
    kind, tol = study.tolerance
    summary = []
    if reference is None:
        e = rel = np.full(len(runs), np.nan)
        summary.append(f"no reference: the reference run {runs[ref_run].id} did not converge "
                       f"({problems[ref_run]})")
    else:
        e, rel = errors(values, reference)
    measure = rel if kind == "relative" else e
    front = pareto_front(cost, measure)
    recommended = {}
    for key in study.ladders:
        rows = [x for x in entries if x.key == key]
        best = cheapest_within(cost[[x.run for x in rows]], measure[[x.run for x in rows]], tol)
        recommended[key] = None if best is None else rows[best]
    overall = cheapest_within(cost, measure, tol)
    if reference is not None:
        summary.append("reference " + ", ".join(f"{c} = {x:.10g}" for c, x in
                                                zip(study.qoi.columns, reference))
                       + (" (given)" if study.reference is not None
                          else f" (run {runs[ref_run].id})"))
        for key, row in recommended.items():
            if row is None:
                summary.append(f"recommended {key}: none of its values is within the "
                               f"{kind} tolerance {tol:g}")
            else:
                summary.append(f"recommended {key} = {V.show(row.value)}: {kind} error "
                               f"{measure[row.run]:.3g} ≤ {tol:g} in {cost[row.run]:.3g} s")
        if overall is not None:
            summary.append(f"cheapest run within tolerance: {runs[overall].label('run')}, "
                           f"{cost[overall]:.3g} s")
    return {"outcomes": outcomes, "problems": problems, "values": values, "cost": cost,
            "error": e, "relative_error": rel, "measure": measure, "pareto": front,
            "reference": reference, "reference_run": ref_run, "recommended": recommended,
            "overall": overall, "summary": summary}


# ------------------------------------------------------------------------- outputs


def _num(x):
    return "nan" if not math.isfinite(x) else f"{x:.6g}"


def _table(study, entries, runs, res):
    head = (["key", "value", "run", "status", "reason", "wall_s", "steps", "cut_steps",
             "newton_iterations"] + study.qoi.columns
            + ["error", "relative_error", "pareto", "within_tolerance"])
    body = []
    for x in entries:
        i, o = x.run, res["outcomes"][x.run]
        within = bool(res["measure"][i] <= study.tolerance[1])
        body.append([x.key, "" if x.value is None else V.show(x.value), runs[i].id, o.status,
                     res["problems"][i], _num(o.wall_s), _num(o.steps), _num(o.cut_steps),
                     _num(o.newton_iterations)] + [_num(v) for v in res["values"][i]]
                    + [_num(res["error"][i]), _num(res["relative_error"][i]),
                       "yes" if res["pareto"][i] else "no", "yes" if within else "no"])
    return head, body


def write_outputs(out, study, entries, runs, res):
    """study.csv, study.md, study.png and the results in study.json."""
    head, body = _table(study, entries, runs, res)
    with open(out / TABLE, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(head)
        w.writerows(body)
    kind, tol = study.tolerance
    md = [f"# Study {study.definition.path.name}", "",
          f"Base scene `{study.definition.base_path}`; quantity `{study.qoi.name}` "
          f"({study.qoi.quantity.name}); {kind} tolerance {tol:g}; cost = run wall time "
          "(run.json wall_s.total).", "",
          "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    md += ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in body]
    md += [""] + [f"- {line}" for line in res["summary"]] + [""]
    (out / REPORT).write_text("\n".join(md))
    manifest = json.loads((out / MANIFEST).read_text())
    manifest["reference"] = None if res["reference"] is None else list(res["reference"])
    manifest["recommended"] = {k: (None if r is None else r.value)
                               for k, r in res["recommended"].items()}
    manifest["cheapest_within_tolerance"] = (None if res["overall"] is None
                                             else runs[res["overall"]].id)
    V.write_json(out / MANIFEST, manifest)
    plot(out / PLOT, study, entries, runs, res)


def plot(path, study, entries, runs, res):
    """Error against wall time, log–log: each ladder, the Pareto front, the tolerance."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kind, tol = study.tolerance
    cost, err = res["cost"], res["measure"]
    fig, ax = plt.subplots(figsize=(7, 5))
    for key in list(study.ladders) + [REFERENCE_RUN]:
        rows = [x for x in entries if x.key == key and err[x.run] > 0]
        if rows:
            ax.plot([cost[x.run] for x in rows], [err[x.run] for x in rows], "o-", label=key)
            for x in rows:
                ax.annotate(V.show(x.value) if x.value is not None else key,
                            (cost[x.run], err[x.run]), textcoords="offset points",
                            xytext=(4, 4), fontsize="small")
    front = np.flatnonzero(res["pareto"] & (err > 0))
    if front.size:
        order = front[np.argsort(cost[front])]
        ax.step(cost[order], err[order], "k--", where="post", lw=1, label="Pareto front")
        ax.plot(cost[order], err[order], "s", mfc="none", mec="k", ms=11)
    zero = [i for i in range(len(runs)) if err[i] == 0]
    for i in zero:
        ax.axvline(cost[i], color="grey", ls=":", label=f"reference run {runs[i].id} "
                                                         "(error 0)")
    ax.axhline(tol, color="r", ls="-.", lw=1, label=f"{kind} tolerance {tol:g}")
    if res["overall"] is not None and err[res["overall"]] > 0:
        i = res["overall"]
        ax.plot(cost[i], err[i], "*", color="gold", mec="k", ms=16, label="recommended")
    if np.any(np.isfinite(err) & (err > 0)):
        ax.set_xscale("log")
        ax.set_yscale("log")
    ax.set_xlabel("wall time [s]")
    ax.set_ylabel(f"{kind} error of {study.qoi.name}")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
