"""A short real solve of a braid with contact: what one Newton iteration costs inside SNES.

The braid of ``common.BRAIDS`` is stretched by ``--displace`` mm in ``--steps`` load steps
from the reference state (the tensile case's contact law, ``solver.max_increment`` 0.05 mm).
The run's own Timers give, per Newton iteration, element assembly, contact evaluation, the
step limits (``max_increment``'s pre-check) and the linear solve (the rest of the solve:
MUMPS factorizations and solves, SNES bookkeeping), and per step the contact search; with the pattern counters of the
contact Term (pairs in the pattern, in-step growths, re-solves) and the Jacobian's mallocs.
``--full-pattern`` puts every box candidate into the pattern, for the comparison;
``--options`` sets PETSc options of the solve (``solver.petsc_options``).

Run: .venv/bin/python benchmarks/bench_solve.py [tensile] [--full-pattern] [--json]
"""
import argparse
import time

import numpy as np

import common
from bench_newton import _option_sets
from common import PETSc


def measure(name, displace=0.1, steps=2, full_pattern=False, petsc_options=None):
    from fdpetsc.driver import prepare
    from fdpetsc.solver import LoadStepper

    scene = common.braid_scene(name, "out", common.contact_settings(), displace=displace,
                               steps=steps)
    scene["solver"].update(max_step=1.0 / steps, max_increment=0.05, max_iterations=60,
                           petsc_options=dict(petsc_options or {}))
    sc, model, problem, _, _ = prepare(common.write_scene(scene))
    term = problem.terms[-1]
    if full_pattern:
        term.pattern_reach = np.inf
    records = []
    stepper = LoadStepper(problem, sc.solver, on_step=records.append, log=lambda *a: None)
    t0 = time.perf_counter()
    stepper.run()
    wall = time.perf_counter() - t0
    w = problem.timers.summary()
    st = term.stats
    # Each attempt of a step (cut or re-solved ones too) starts with the tangent predictor:
    # one residual, Jacobian, factorization and solve more than its Newton iterations.
    evaluations = stepper.total_iterations + stepper.steps_done + stepper.total_cuts + st["re_solves"]
    contact = w["contact_evaluation"] + w["contact_search"]
    # MUMPS, SNES and the load stepper itself
    rest = wall - w["assembly"] - contact - w["step_limits"]
    mpi = PETSc.COMM_WORLD.tompi4py()
    return {"name": name, "ranks": PETSc.COMM_WORLD.getSize(), "dofs": model.layout.n_dofs,
            "full_pattern": full_pattern, "steps": stepper.steps_done, "cuts": stepper.total_cuts,
            "newton_iterations": stepper.total_iterations,
            "iterations_per_step": [r.iterations for r in records],
            "residual_histories": [r.residual_history for r in records], "solve_s": wall,
            "per_iteration_s": {"assembly": w["assembly"] / evaluations,
                                "contact_evaluation": w["contact_evaluation"] / evaluations,
                                "step_limits": w["step_limits"] / evaluations,
                                "linear_solve": rest / evaluations,
                                "whole": wall / evaluations},
            "contact_search_per_step_s": w["contact_search"] / max(st["searches"], 1),
            "searches": st["searches"], "re_solves": st["re_solves"],
            "pattern_pairs": st["pattern_pairs"], "pattern_growths": st["pattern_growths"],
            "candidates": st["candidate_pairs"], "active_pairs": st["active_pairs"],
            "mallocs": mpi.allreduce(problem.assembler.mallocs()),
            "peak_memory_mb": common.peak_memory_mb()}


def report(r):
    p = r["per_iteration_s"]
    ratio = p["whole"] / p["linear_solve"]
    return [f"{r['name']} solve ({r['dofs']} DOFs, {r['ranks']} rank(s)"
            + (", full candidate pattern" if r["full_pattern"] else "") + f"): {r['steps']} steps, "
            f"{r['cuts']} cuts, {r['newton_iterations']} Newton iterations {r['iterations_per_step']}, "
            f"{r['solve_s']:.2f} s",
            f"  per iteration: assembly {1e3 * p['assembly']:.1f} ms, contact evaluation "
            f"{1e3 * p['contact_evaluation']:.1f} ms, step limits {1e3 * p['step_limits']:.1f} ms, "
            f"linear solve and SNES "
            f"{1e3 * p['linear_solve']:.1f} ms, whole (with the search) {1e3 * p['whole']:.1f} ms "
            f"= {ratio:.2f} × linear",
            f"  contact: search {1e3 * r['contact_search_per_step_s']:.1f} ms per search "
            f"({r['searches']}), {r['candidates']} candidates, {r['pattern_pairs']} in the pattern, "
            f"{r['active_pairs']} active, {r['pattern_growths']} in-step pattern growths, "
            f"{r['re_solves']} re-solves, mallocs {r['mallocs']}",
            f"  peak memory {r['peak_memory_mb']:.1f} MB"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("name", nargs="?", default="tensile", choices=sorted(common.BRAIDS))
    ap.add_argument("--displace", type=float, default=0.1)
    ap.add_argument("--steps", type=int, default=2)
    ap.add_argument("--full-pattern", action="store_true")
    ap.add_argument("--options", default="", help="PETSc options of the solve, as in "
                    "bench_newton.py (one set), e.g. pc_type=lu")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    opts = _option_sets(args.options)
    r = measure(args.name, args.displace, args.steps, args.full_pattern, opts[0] if opts else None)
    common.output(r, args.json, report)


if __name__ == "__main__":
    main()
