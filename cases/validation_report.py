"""Regenerate docs/validation.md from the validation runs' output directories.

    .venv/bin/python cases/validation_report.py [--out-root out] [--docs docs]

Reads only output directories (``fdpetsc run`` + ``fdpetsc post`` of each case, see
docs/validation.md "Reproducing"): run.json, post.json, braid.csv/pressure.csv and the PNGs,
which it copies to docs/validation/<case>/. A case whose output is missing or did not reach
λ = 1 is reported as such, with what it reached.
"""
import argparse
import csv
import json
import os
import shutil

import numpy as np

import fdpetsc  # noqa: F401
from fdpetsc.post.results import Results
from fdpetsc.post.strain import StrainScreening

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# name, scene, title
CASES = [
    ("tensile", "cases/tensile/tensile.yaml", "Tensile test"),
    ("crimping", "cases/crimping/crimping.yaml", "Radial crimping"),
    ("stepwise", "cases/stepwise/stepwise.yaml", "Stepwise compression, 2β = 137.6°"),
    ("stepwise_wide_end", "cases/stepwise/stepwise_wide_end.yaml",
     "Stepwise compression, 2β = 137.6°, held at its wide end"),
    ("stepwise_133.6", "cases/stepwise/stepwise_133.6.yaml", "Stepwise compression, 2β = 133.6°"),
    ("stepwise_141.6", "cases/stepwise/stepwise_141.6.yaml", "Stepwise compression, 2β = 141.6°"),
    ("tensile_coarse", "cases/tensile/tensile_coarse.yaml", "Tensile test, coarse (CI)"),
    ("crimping_coarse", "cases/crimping/crimping_coarse.yaml", "Radial crimping, coarse (CI)"),
    ("stepwise_coarse", "cases/stepwise/stepwise_coarse.yaml", "Stepwise compression, coarse (CI)"),
]
PAPER_EPS_MAX = {"tensile": 8.7383e-4, "crimping": 1.0533e-4}
SHAPIRO_MCR = (31.0, 41.0)
PICTURES = ("braid.png", "pressure.png", "coverage.png", "pitch.png", "spacing.png",
            "strain.png")


def _load(path):
    with open(path) as f:
        return json.load(f)


def _rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def interior_strain(out_dir, margin=0.1):
    """ε_max over the steps and the elements whose reference axial position lies at least
    ``margin`` × l_fd away from both braid ends (the clamps bend the end elements)."""
    res = Results(out_dir)
    scr = StrainScreening(res)
    z = res.reference["positions"][res.elements[:, 2], 2]
    lo, hi = z.min(), z.max()
    inner = (z > lo + margin * (hi - lo)) & (z < hi - margin * (hi - lo))
    best = 0.0
    for _, fields in res.steps(("positions", "tangents", "quaternions")):
        best = max(best, float(scr.evaluate(fields)["eps"][inner].max()))
    return best


def _fmt(v, spec=".4g"):
    return "—" if v is None else format(v, spec)


def case_section(name, scene, title, out_dir, pictures_dir):
    lines = [f"## {title}", "", f"Scene `{scene}`, output `{os.path.relpath(out_dir, ROOT)}`.", ""]
    run_path = os.path.join(out_dir, "run.json")
    if not os.path.exists(run_path):
        return lines + ["Not run in this report (no output directory).", ""], None
    run = _load(run_path)
    wall = run["wall_s"]
    lines += [
        "| DOFs | ranks | status | λ reached | steps | cut steps | Newton iterations | wall time |",
        "|---|---|---|---|---|---|---|---|",
        f"| {run['dofs']:,} | {run['ranks']} | {run['status']} | {run['load_factor']:.4g} | "
        f"{run['steps']} | {run['cut_steps']} | {run['newton_iterations']} | "
        f"{wall['total']:.0f} s |", "",
        f"Wall time split: assembly {wall['assembly']:.0f} s, contact search "
        f"{wall['contact_search']:.1f} s, contact evaluation {wall['contact_evaluation']:.0f} s, "
        f"linear solve {wall['linear_solve']:.0f} s, output {wall['output']:.0f} s.", ""]
    post_path = os.path.join(out_dir, "post.json")
    if not os.path.exists(post_path):
        return lines + ["Not post-processed (`fdpetsc post` not run).", ""], None
    post = _load(post_path)
    os.makedirs(pictures_dir, exist_ok=True)
    shown = [p for p in PICTURES if os.path.exists(os.path.join(out_dir, p))]
    renders = sorted(f for f in os.listdir(out_dir) if f.startswith("render_"))
    for p in os.listdir(pictures_dir):  # renders of an earlier run of the case
        if p.startswith("render_") and p not in renders:
            os.remove(os.path.join(pictures_dir, p))
    for p in shown + renders:
        shutil.copy(os.path.join(out_dir, p), os.path.join(pictures_dir, p))
    rel = os.path.relpath(pictures_dir, os.path.join(ROOT, "docs"))
    lines += [" ".join(f"![{p}]({rel}/{p})" for p in renders + shown), ""]
    return lines, {"run": run, "post": post}


def key_numbers(results, out_root):
    """The table of key numbers beside the paper's."""
    rows = ["| case | quantity | fdpetsc | paper / reference |", "|---|---|---|---|"]
    for name in ("tensile", "crimping"):
        r = results.get(name)
        if r is None:
            continue
        s = r["post"]["strain"]
        inner = interior_strain(os.path.join(out_root, name))
        rows.append(f"| {name} | ε_max over all elements (at {s['wire']}, element "
                    f"{s['element_in_wire']}, λ = {s['load_factor']:.3g}) | {s['eps_max']:.4e} | "
                    f"{PAPER_EPS_MAX[name]:.4e} |")
        rows.append(f"| {name} | ε_max away from the ends (middle 80 % of the length) | "
                    f"{inner:.4e} | {PAPER_EPS_MAX[name]:.4e} |")
    t = results.get("tensile")
    if t is not None:
        b = _rows(os.path.join(out_root, "tensile", "braid.csv"))[-1]
        rows.append(f"| tensile | window diameter at L = {float(b['length']):.1f} mm (min / mean "
                    f"/ max) | {float(b['d_min']):.2f} / {float(b['d_mean']):.2f} / "
                    f"{float(b['d_max']):.2f} mm | J&C {float(b['d_jedwab_clerc']):.2f} mm |")
        rows.append(f"| tensile | axial force at L = {float(b['length']):.1f} mm | "
                    f"{float(b['axial_force']):.2f} N | J&C {float(b['axial_force_jedwab_clerc']):.2f} N |")
    c = results.get("crimping")
    if c is not None and "pressure" in c["post"]:
        p = c["post"]["pressure"]
        rows.append(f"| crimping | pressure at d = {p['diameter_final']:.2f} mm | "
                    f"{p['pressure_final_mmHg']:.1f} mmHg | J&C "
                    f"{p['pressure_jedwab_clerc_final'] * 7500.62:.1f} mmHg |")
    for name in ("stepwise_133.6", "stepwise", "stepwise_wide_end", "stepwise_141.6",
                 "stepwise_coarse"):
        r = results.get(name)
        if r is None or "coverage" not in r["post"]:
            continue
        cov = r["post"]["coverage"]
        ref = "≈ 27 %" if name in ("stepwise", "stepwise_wide_end") else "—"
        rows.append(f"| {name} | initial MCR | {cov['MCR_initial']:.1f} % | {ref} |")
        lam = r["run"].get("load_factor", 0.0)
        if lam < 1.0:  # the segments' MCR is the compressed state's: none before λ = 1
            rows.append(f"| {name} | MCR per segment | not reached (run stopped at λ = "
                        f"{lam:.3g}) | Shapiro [31, 41] % |")
            continue
        for seg in cov.get("segments", []):
            if seg["MCR_final"] is None:
                rows.append(f"| {name} | MCR segment {seg['segment']} (r_i = {seg['radius']:.2f} "
                            f"mm) | — (no braid in the segment) | Shapiro [31, 41] % |")
                continue
            inside = SHAPIRO_MCR[0] <= seg["MCR_final"] <= SHAPIRO_MCR[1]
            rows.append(f"| {name} | MCR segment {seg['segment']} (r_i = {seg['radius']:.2f} mm) "
                        f"| {_fmt(seg['MCR_final'], '.1f')} % | Shapiro [31, 41] % "
                        f"({'inside' if inside else 'outside'}) |")
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out-root", default=os.path.join(ROOT, "out"))
    ap.add_argument("--docs", default=os.path.join(ROOT, "docs"))
    args = ap.parse_args(argv)
    with open(os.path.join(args.docs, "validation_discussion.md")) as f:
        discussion = f.read()
    body, results = [], {}
    for name, scene, title in CASES:
        lines, r = case_section(name, scene, title, os.path.join(args.out_root, name),
                                os.path.join(args.docs, "validation", name))
        body += lines
        if r is not None:
            results[name] = r
    text = ["# Validation against the paper", "",
            "Generated by `.venv/bin/python cases/validation_report.py` from the output "
            "directories under `out/`; the discussion is docs/validation_discussion.md.", "",
            "## Key numbers", ""] + key_numbers(results, args.out_root) + [""] + \
        [discussion, ""] + body
    with open(os.path.join(args.docs, "validation.md"), "w") as f:
        f.write("\n".join(text))
    print(f"wrote {os.path.join(args.docs, 'validation.md')}")


if __name__ == "__main__":
    main()
