"""The benchmark suite in one command: every figure and ratio below is measured in this run.

    .venv/bin/python benchmarks/run_all.py [--quick] [--save results.json]

Each measurement runs in its own process (``bench_*.py --json``; under mpirun for two
ranks), so its peak memory (ru_maxrss) is its own. Sections:

1. one Newton iteration on 1 rank: element assembly, contact search (per step), contact
   evaluation, MUMPS factor + solve, the whole iteration and its ratio to factor + solve
   (target ≤ 1.3), peak memory; with the contact pattern restricted to pairs near contact
   and with every box candidate in it (the pattern before the restriction);
2. MUMPS settings for the contact Jacobian (orderings, workspace, LU against the default LDLᵀ);
3. a short real solve with contact: the same split from the run's own timers, restricted
   vs full pattern (same Newton iterates);
4. growth of assembly and contact search with model size, with growth exponents;
5. 1 → 2 ranks;
6. simulate only what the scene calls for: no contact search without contact (run.json
   wall_s), no surface in the tensile case (run.json terms), candidates opposite_families
   vs all;
7. kernels and set-up (µs per element and per pair, PED set-up time).

``--quick`` keeps to the tensile braid (23,256 DOFs) except for the size series. The
machine's load average is printed: on a shared machine the CPU times are the steadier
figures. OpenBLAS runs one thread per process (``OPENBLAS_NUM_THREADS=1`` unless set),
so two ranks do not oversubscribe the two cores.
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import common  # noqa: E402

from fdpetsc._env import configure_environment  # noqa: E402
from fdpetsc.cli import mpirun_command  # noqa: E402

OPTION_SETS = {  # label → PETSc options of the factorization (bench_newton --options)
    "PORD (default: ICNTL(7) = 7, auto)": "",
    "AMD  (ICNTL(7) = 0)": "icntl_7=0",
    "AMF  (ICNTL(7) = 2)": "icntl_7=2",
    "QAMD (ICNTL(7) = 6)": "icntl_7=6",
    "METIS (ICNTL(7) = 5)": "icntl_7=5",
    "SCOTCH (ICNTL(7) = 3)": "icntl_7=3",
    "workspace ICNTL(14) = 5 %": "icntl_14=5",
    "LU: pc_type lu (the default before LDLᵀ)": "pc_type=lu,pc_factor_mat_solver_type=mumps",
}
QUICK_OPTION_SETS = ("AMD  (ICNTL(7) = 0)", "METIS (ICNTL(7) = 5)",
                     "LU: pc_type lu (the default before LDLᵀ)")
PARALLEL_OPTION_SETS = {
    "parallel ordering ICNTL(28) = 2, PT-SCOTCH": "icntl_28=2,icntl_29=1",
    "parallel ordering ICNTL(28) = 2, ParMETIS": "icntl_28=2,icntl_29=2",
    "LU: pc_type lu (the default before LDLᵀ)": "pc_type=lu,pc_factor_mat_solver_type=mumps",
}


def environment():
    env = configure_environment(dict(os.environ))
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    return env


def run(script, args, ranks=1, timeout=3600):
    """Results ``common.emit`` printed by ``script args --json`` (under mpirun for ranks > 1)."""
    path = os.path.join(HERE, script)
    if ranks > 1:
        cmd = mpirun_command(ranks, [])[:-2] + [path]  # mpirun … python  (not -m fdpetsc)
    else:
        cmd = [sys.executable, path]
    p = subprocess.run(cmd + list(args) + ["--json"], capture_output=True, text=True,
                       timeout=timeout, env=environment(), cwd=HERE)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd + list(args))} failed:\n{p.stderr[-3000:]}")
    return common.parse(p.stdout)


def fdpetsc_cli(args, timeout=1800):
    p = subprocess.run([sys.executable, "-m", "fdpetsc"] + list(args), capture_output=True,
                       text=True, timeout=timeout, env=environment(), cwd=common.ROOT)
    if p.returncode != 0:
        raise RuntimeError(f"fdpetsc {' '.join(args)} failed:\n{p.stderr[-3000:]}")
    return p


def ms(x):
    return f"{1e3 * x:8.1f}"


def title(text):
    print(f"\n{text}\n{'-' * len(text)}", flush=True)


# 1 + 2 -------------------------------------------------------------------------------------
def newton_section(names, results):
    title("1. One Newton iteration, 1 rank (ms; CPU in brackets)")
    rows = []
    for name in names:
        for label, args in (("beams only", []), ("contact", ["--contact"]),
                            ("contact, full pattern", ["--contact", "--full-pattern"])):
            r = run("bench_newton.py", [name] + args)[0]
            rows.append((f"{name}, {label}", r))
    results["newton"] = {k: r for k, r in rows}
    print(f"{'case':32s} {'DOFs':>7s} {'nnz(J)':>9s} {'pattern':>7s} {'assembly':>8s} "
          f"{'search':>8s} {'c. eval':>8s} {'factor':>8s} {'(CPU)':>8s} {'solve':>7s} "
          f"{'iter.':>8s} {'iter/lin':>8s} {'(CPU)':>6s} {'peak MB':>8s} mallocs")
    for label, r in rows:
        c = r["contact"]
        print(f"{label:32s} {r['dofs']:7d} {r['nnz']:9d} "
              f"{(r['pattern_pairs'] if c else 0):7d} {ms(r['assembly_s'])} "
              f"{ms(r['contact_search_s']) if c else '       -'} "
              f"{ms(r['contact_evaluation_s']) if c else '       -'} {ms(r['factor_s'])} "
              f"{ms(r['factor_cpu'])} {1e3 * r['solve_s']:7.1f} {ms(r['iteration_s'])} "
              f"{r['iteration_over_linear']:8.2f} {r['iteration_over_linear_cpu']:6.2f} "
              f"{r['peak_memory_mb']:8.0f} {r['mallocs']:7d}")
    print("assembly: residual then Jacobian at the same X (beam kernel, insertion, Dirichlet "
          "rows);\nsearch: broad phase + distance bounds, once per step; iter/lin: whole "
          "iteration / (factor + solve), target ≤ 1.3")
    for name in names:
        r, f = results["newton"][f"{name}, contact"], results["newton"][f"{name}, contact, full pattern"]
        print(f"{name}: {r['candidates']} candidates, {r['closest_points']} with a closest point, "
              f"{r['pattern_pairs']} in the restricted pattern; full / restricted: nnz "
              f"{f['nnz'] / r['nnz']:.2f}×, factor entries {f['factor_entries'] / r['factor_entries']:.2f}×, "
              f"factor {f['factor_s'] / r['factor_s']:.2f}× (CPU {f['factor_cpu'] / r['factor_cpu']:.2f}×), "
              f"factor memory {f['factor_memory_mb'] / r['factor_memory_mb']:.2f}×, "
              f"peak memory {f['peak_memory_mb'] / r['peak_memory_mb']:.2f}×")


def mumps_section(names, results, option_sets, ranks=1):
    title(f"2. MUMPS settings for the contact Jacobian ({ranks} rank(s); factor ms, CPU ms)")
    spec = ";".join(v if v else "ksp_type=preonly" for v in option_sets.values())
    out = results.setdefault("mumps", {})
    for name in names:
        r = run("bench_newton.py", [name, "--contact", "--options", spec], ranks=ranks)[0]
        out[f"{name}, {ranks} rank(s)"] = r
        base = r["factor_cpu"]
        print(f"{name} ({r['dofs']} DOFs, nnz {r['nnz']}): default factor {ms(r['factor_s'])} "
              f"(CPU {ms(base)}), {r['ordering']}, {r['factor_entries']} factor entries, "
              f"{r['factor_memory_mb']} MB")
        for label, o in zip(option_sets, r["options"]):
            if "mumps_error" in o:
                print(f"  {label:44s} MUMPS failed: INFOG(1) = {o['mumps_error']}, "
                      f"INFOG(2) = {o['mumps_error_detail']}")
                continue
            info = (f"{o['ordering']:6s} {o['factor_entries']:10d} entries {o['factor_memory_mb']:5d} MB"
                    if "ordering" in o else o.get("solver", ""))
            print(f"  {label:44s} {ms(o['factor_s'])} CPU {ms(o['factor_cpu'])} "
                  f"({o['factor_cpu'] / base:5.2f}× default)  solve {1e3 * o['solve_s']:6.1f}  "
                  f"used: {info}")
    print("'used' is the ordering MUMPS reports (INFOG(7)): one this MUMPS build lacks falls "
          "back to another.")


# 3 -------------------------------------------------------------------------------------------
def solve_section(displace, steps, results):
    title(f"3. A real solve with contact: tensile braid stretched {displace} mm in {steps} "
          "step(s), 1 rank")
    args = ["tensile", "--displace", str(displace), "--steps", str(steps)]
    r = run("bench_solve.py", args)[0]
    f = run("bench_solve.py", args + ["--full-pattern"])[0]
    results["solve"] = {"restricted": r, "full": f}
    for label, x in (("restricted pattern", r), ("full pattern", f)):
        p = x["per_iteration_s"]
        print(f"{label:19s} {x['newton_iterations']:4d} Newton iterations {x['iterations_per_step']}, "
              f"{x['cuts']} cuts, {x['solve_s']:7.2f} s; per iteration assembly {ms(p['assembly'])}, "
              f"contact evaluation {ms(p['contact_evaluation'])}, linear solve + SNES "
              f"{ms(p['linear_solve'])}, whole {ms(p['whole'])} = {p['whole'] / p['linear_solve']:.2f}× "
              f"linear; search {ms(x['contact_search_per_step_s'])} per search; pattern "
              f"{x['pattern_pairs']} pairs, {x['pattern_growths']} in-step growths, "
              f"{x['re_solves']} re-solves, mallocs {x['mallocs']}, peak {x['peak_memory_mb']:.0f} MB")
    same = all(len(a) == len(b) and np.allclose(a, b, rtol=1e-5, atol=1e-9 * a[0])
               for a, b in zip(r["residual_histories"], f["residual_histories"]))
    print(f"same Newton iterates (residual histories to 1e-5): {'yes' if same else 'NO'}; "
          f"solve time full / restricted {f['solve_s'] / r['solve_s']:.2f}×")


# 4 -------------------------------------------------------------------------------------------
def exponent(n, t):
    """Least-squares slope of log t over log n."""
    return float(np.polyfit(np.log(n), np.log(t), 1)[0])


def size_section(series, results):
    title("4. Growth with model size (contact on, 1 rank)")
    rows = []
    for name, elements in series:
        r = run("bench_newton.py", [name, "--contact", "--no-linear", "--elements", str(elements),
                                    "--repeat", "3"])[0]
        rows.append(r)
    results["sizes"] = rows
    print(f"{'braid':12s} {'elements':>8s} {'DOFs':>8s} {'candidates':>10s} {'assembly ms':>11s} "
          f"{'search ms':>9s} {'c. eval ms':>10s} {'prepare s':>9s} {'peak MB':>8s}")
    for r in rows:
        print(f"{r['name'] + ' x' + str(r['elements'] // r['wires']):12s} {r['elements']:8d} "
              f"{r['dofs']:8d} {r['candidates']:10d} {ms(r['assembly_s']):>11s} "
              f"{ms(r['contact_search_s']):>9s} {ms(r['contact_evaluation_s']):>10s} "
              f"{r['prepare_s']:9.2f} {r['peak_memory_mb']:8.0f}")
    n = np.array([r["elements"] for r in rows], float)
    for key, label in (("assembly_s", "assembly"), ("contact_search_s", "contact search"),
                       ("contact_evaluation_s", "contact evaluation"), ("prepare_s", "prepare"),
                       ("peak_memory_mb", "peak memory")):
        t = np.array([r[key] for r in rows])
        steps = ", ".join(f"{math.log(t[i + 1] / t[i]) / math.log(n[i + 1] / n[i]):.2f}"
                          for i in range(len(n) - 1))
        print(f"growth exponent of {label:18s} (time ∝ elements^p): p = {exponent(n, t):.2f} "
              f"(step by step {steps}; 1 is linear)")


# 5 -------------------------------------------------------------------------------------------
def ranks_section(names, results):
    title("5. 1 → 2 ranks (contact, restricted pattern; wall ms)")
    out = results.setdefault("ranks", {})
    for name in names:
        one = results["newton"].get(f"{name}, contact") or run("bench_newton.py", [name, "--contact"])[0]
        two = run("bench_newton.py", [name, "--contact"], ranks=2)[0]
        out[name] = {"1": one, "2": two}
        for key, label in (("assembly_s", "element assembly"), ("contact_evaluation_s", "contact evaluation"),
                           ("contact_search_s", "contact search"), ("factor_s", "MUMPS factor"),
                           ("solve_s", "MUMPS solve"), ("iteration_s", "Newton iteration")):
            print(f"  {name:8s} {label:20s} {ms(one[key])} → {ms(two[key])}   speed-up "
                  f"{one[key] / two[key]:5.2f}")
        print(f"  {name:8s} peak memory per rank {one['peak_memory_mb']:.0f} → "
              f"{two['peak_memory_mb']:.0f} MB, mallocs {two['mallocs']}, iteration / linear "
              f"{two['iteration_over_linear']:.2f}")


# 6 -------------------------------------------------------------------------------------------
def scene_section(names, results):
    title("6. Only what the scene calls for")
    out = results.setdefault("scene", {})
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "nocontact.yaml")
        with open(path, "w") as f:
            yaml.safe_dump(common.braid_scene("tensile", os.path.join(d, "o1")), f)
        fdpetsc_cli(["run", path, "--out", os.path.join(d, "o1")])
        with open(os.path.join(d, "o1", "run.json")) as f:
            info = json.load(f)
        w = info["wall_s"]
        out["no_contact"] = {"terms": info["terms"], "wall_s": w}
        print(f"tensile braid without contact, 1 step: terms {info['terms']}; wall_s contact "
              f"search {w['contact_search']:.3f} s, contact evaluation "
              f"{w['contact_evaluation']:.3f} s, assembly {w['assembly']:.2f} s, total "
              f"{w['total']:.2f} s -> {'no' if w['contact_search'] == 0 else 'SOME'} contact search")
        case = os.path.join(common.ROOT, "cases", "tensile", "tensile.yaml")
        fdpetsc_cli(["geometry", case, "--out", os.path.join(d, "o2")])
        with open(os.path.join(d, "o2", "run.json")) as f:
            terms = json.load(f)["terms"]
        out["tensile_case_terms"] = terms
        surface = [t for t in terms if "surface" in t or "tube" in t]
        print(f"cases/tensile/tensile.yaml (fdpetsc geometry): terms {terms} -> "
              f"{'no surface' if not surface else 'SURFACE ' + str(surface)}")
    for name in names:
        opp = results["newton"][f"{name}, contact"]
        allc = run("bench_newton.py", [name, "--contact", "--candidates", "all", "--no-linear"])[0]
        out[f"{name} candidates"] = {"opposite_families": opp, "all": allc}
        print(f"{name} candidates: opposite_families {opp['candidates']} (search "
              f"{ms(opp['contact_search_s'])} ms, evaluation {ms(opp['contact_evaluation_s'])} ms, "
              f"pattern {opp['pattern_pairs']}) vs all {allc['candidates']} (search "
              f"{ms(allc['contact_search_s'])} ms, evaluation {ms(allc['contact_evaluation_s'])} ms, "
              f"pattern {allc['pattern_pairs']}): {allc['candidates'] / opp['candidates']:.2f}× "
              f"the pairs, {allc['contact_evaluation_s'] / opp['contact_evaluation_s']:.2f}× the "
              "evaluation time")


# 7 -------------------------------------------------------------------------------------------
def kernel_section(results):
    title("7. Kernels and set-up")
    b = run("bench_beam_kernel.py", [])[0]
    c = run("bench_contact_kernels.py", [])[0]
    s = run("bench_setup.py", ["--repeat", "2"])[0]
    results["kernels"] = {"beam": b, "contact": c, "setup": s}
    print(f"beam element f + K: {b['us_per_element']:.1f} µs per element (CPU "
          f"{b['cpu_us_per_element']:.1f}), {b['elements']} elements")
    print(f"contact on a 2×24×625 helix braid: broad phase {ms(c['search_s'])} ms for "
          f"{c['candidates']} candidates, distance bounds {ms(c['bounds_s'])} ms, narrow phase "
          f"{c['us_per_pair']:.2f} µs per pair")
    for name, v in s.items():
        if isinstance(v, dict):
            print(f"set-up {name}: {v['total_s']:.3f} s (parse {v['parse_s']:.3f}, model "
                  f"{v['model_s']:.3f}, clearance {v['clearance_s']:.3f}); {v['dofs']} DOFs")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="tensile braid only (a few minutes)")
    ap.add_argument("--save", metavar="FILE", help="write every result as JSON")
    args = ap.parse_args()
    t0 = time.perf_counter()
    load0 = os.getloadavg()
    print(f"fdpetsc benchmark suite ({'quick' if args.quick else 'full'}), {time.ctime()}, "
          f"{os.cpu_count()} cores, load average {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}, "
          f"OPENBLAS_NUM_THREADS={environment()['OPENBLAS_NUM_THREADS']}")
    names = ["tensile"] if args.quick else ["tensile", "ped"]
    results = {"quick": args.quick, "load_average_start": load0}
    newton_section(names, results)
    mumps_section(names, results, OPTION_SETS if not args.quick else
                  {k: OPTION_SETS[k] for k in QUICK_OPTION_SETS})
    if not args.quick:
        mumps_section(["tensile"], results, PARALLEL_OPTION_SETS, ranks=2)
    solve_section(0.005, 1, results) if args.quick else solve_section(0.1, 2, results)
    size_section([("tensile", 80), ("tensile", 160), ("ped", 300)] if args.quick else
                 [("tensile", 80), ("ped", 300), ("2x32", 600)], results)
    ranks_section(names, results)
    scene_section(names, results)
    kernel_section(results)
    load1 = os.getloadavg()
    results["load_average_end"] = load1
    print(f"\nsuite done in {time.perf_counter() - t0:.0f} s; load average now {load1[0]:.2f} "
          f"{load1[1]:.2f} {load1[2]:.2f}")
    if args.save:
        with open(args.save, "w") as f:
            json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
