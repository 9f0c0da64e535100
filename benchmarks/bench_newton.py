"""One Newton iteration of a braid, split into its parts, and the linear solver's options.

The braids of ``common.BRAIDS`` (tensile 2×12×80, 23,256 DOFs; PED 2×24×299, 172,656 DOFs):
one end clamped, the other displaced axially by 1e-4 mm; the state timed is the first Newton
iterate of that increment (prescribed values imposed at λ = 1). With ``--contact`` the
scene has beam-to-beam contact (``common.contact_settings``). Each part is repeated and the
median taken:

- element assembly   residual then Jacobian at the same X, as SNES asks for them (beam kernel,
                     VecSetValues/MatSetValues, Dirichlet rows), Timers phase ``assembly``
- contact evaluation the contact kernels inside those calls (phase ``contact_evaluation``)
- contact search     the per-step broad phase with its distance bounds (``_search``)
- factor, solve      MUMPS LU of that Jacobian (a fresh numeric factorization) and the solve
- iteration          residual, Jacobian, factor and solve in one sequence: a whole Newton
                     iteration; ``iteration / (factor + solve)`` is the ratio to keep ≤ 1.3

``--full-pattern`` puts every box candidate into the Jacobian pattern (the pattern before the
restriction to pairs near contact); ``--options "icntl_7=0;icntl_7=2"`` also times the
factorization under each ``;``-separated set of ``,``-separated PETSc options (``mat_mumps_``
is prefixed to names starting with ``icntl``/``cntl``).

Run:  .venv/bin/python benchmarks/bench_newton.py [tensile|ped ...] [--contact] [--json]
      .venv/bin/fdpetsc's mpirun (``fdpetsc.cli.mpirun_command``) for 2 ranks: run_all.py
"""
import argparse
import time

import numpy as np

import common
from common import PETSc, timed

from fdpetsc.solver import factorization

REPEAT = {"tensile": 7, "ped": 3, "2x32": 2}
ORDERINGS = {0: "AMD", 2: "AMF", 3: "SCOTCH", 4: "PORD", 5: "METIS", 6: "QAMD"}


def _option_sets(text):
    """'icntl_7=0,icntl_14=50;icntl_7=2' → [{'mat_mumps_icntl_7': '0', …}, …]."""
    out = []
    for group in filter(None, (text or "").split(";")):
        opts = {}
        for item in filter(None, group.split(",")):
            key, _, value = item.partition("=")
            key = key.strip().lstrip("-")
            opts["mat_mumps_" + key if key.startswith(("icntl", "cntl")) else key] = value.strip()
        out.append(opts)
    return out


class LinearSolver:
    """KSP preonly + the factorization a run of this problem uses (LDLᵀ for a symmetric
    tangent, else LU; MUMPS), unless the options say otherwise, of one Jacobian."""

    def __init__(self, J, pc_type, options=None):
        self.J = J
        db = PETSc.Options()
        options = dict(options or {})
        for k, v in options.items():
            db.setValue(k, v)
        self.ksp = PETSc.KSP().create(comm=J.getComm())
        self.ksp.setType("preonly")
        pc = self.ksp.getPC()
        pc.setType(pc_type)
        pc.setFactorSolverType("mumps")
        self.ksp.setFromOptions()
        t = time.perf_counter()
        self.factor()  # analysis + numeric factorization; MUMPS reads its options here
        self.first = time.perf_counter() - t
        for k in options:
            db.delValue(k)

    def factor(self):
        self.ksp.setOperators(self.J, self.J)
        self.ksp.setUp()

    def refactor(self):
        # A new numeric factorization, as every Newton iteration needs: mark J as changed.
        self.J.assemble()
        self.J.shift(0.0)
        self.factor()

    def solve(self, b, x):
        self.ksp.solve(b, x)

    def info(self):
        """MUMPS's ordering used (INFOG(7)), entries of the factors (INFOG(29), negative:
        millions) and the factorization's memory on the largest rank (INFOG(18), MB), or its
        error code (INFOG(1), INFOG(2)); the solver's name for other solvers."""
        pc = self.ksp.getPC()
        if pc.getFactorSolverType() != "mumps":
            return {"solver": pc.getFactorSolverType()}
        F = pc.getFactorMatrix()
        if F.getMumpsInfog(1) < 0:  # MUMPS failed; PETSc records it and does not raise
            return {"mumps_error": int(F.getMumpsInfog(1)), "mumps_error_detail": int(F.getMumpsInfog(2))}
        entries = int(F.getMumpsInfog(29))
        return {"ordering": ORDERINGS.get(int(F.getMumpsInfog(7)), "?"),
                "factor_entries": entries if entries >= 0 else -entries * 10**6,
                "factor_memory_mb": int(F.getMumpsInfog(18))}

    def destroy(self):
        self.ksp.destroy()


def measure(name, contact=False, full_pattern=False, option_sets=(), repeat=None,
            candidates="opposite_families", elements=None, linear=True):
    """Figures of one Newton iteration of braid ``name`` (seconds: ``*_s`` wall, ``*_cpu``
    CPU; counts); see the module docstring. ``linear=False`` skips the factorization."""
    from fdpetsc.driver import prepare

    comm = PETSc.COMM_WORLD
    mpi = comm.tompi4py()
    n = repeat or REPEAT.get(name, 3)
    path = common.write_scene(common.braid_scene(
        name, "out", common.contact_settings(candidates) if contact else None, elements))
    t0 = time.perf_counter()
    _, model, problem, _, _ = prepare(path)
    t_prep = time.perf_counter() - t0
    asm = problem.assembler
    U, F = asm.U, asm.F
    term = problem.terms[-1] if contact else None
    if full_pattern:
        term.pattern_reach = np.inf
    asm.impose_dirichlet(U, 1.0)
    problem.begin_step(U, 1.0)  # contact: candidates, pattern, ghosts
    J = asm.J
    asm.residual(U, F, 1.0)  # warm-up (kernel compilation / caches)
    asm.jacobian(U, J, 1.0)

    def assemble():
        # The Assembler keeps the Term blocks of the last X: forget them, every call is fresh.
        asm.invalidate()
        asm.residual(U, F, 1.0)
        asm.jacobian(U, J, 1.0)

    t = timed(assemble, n, problem.timers)
    lay = model.layout
    out = {"name": name, "ranks": comm.getSize(), "wires": model.n_wires,
           "elements": lay.n_elements, "dofs": lay.n_dofs, "contact": contact,
           "full_pattern": full_pattern, "candidates_mode": candidates, "prepare_s": t_prep,
           "assembly_s": t["assembly"], "contact_evaluation_s": t["contact_evaluation"],
           "residual_and_jacobian_s": t["wall"], "residual_and_jacobian_cpu": t["cpu"],
           "nnz": int(J.getInfo(PETSc.Mat.InfoType.GLOBAL_SUM)["nz_used"]),
           "mallocs": mpi.allreduce(asm.mallocs())}
    if contact:
        view = asm.view(U)
        t = timed(lambda: term._search(view, term.s.search_margin), n)
        term.evaluate(view, 1.0, False, every_candidate=True)  # the counts cover every pair
        res = term._last
        out.update(contact_search_s=t["wall"], contact_search_cpu=t["cpu"],
                   candidates=mpi.allreduce(int(term.pairs.shape[0])),
                   pattern_pairs=mpi.allreduce(int(term.pattern_pairs.shape[0])),
                   closest_points=mpi.allreduce(int((res.status <= 1).sum())),
                   active_pairs=mpi.allreduce(int(res.active.size)))
    if linear:
        dx = U.duplicate()

        def linear_figures(solver):
            fac, sol = timed(solver.refactor, n), timed(lambda: solver.solve(F, dx), n)
            return {"factor_first_s": solver.first, "factor_s": fac["wall"],
                    "factor_cpu": fac["cpu"], "solve_s": sol["wall"], "solve_cpu": sol["cpu"],
                    **solver.info()}

        pc_type = factorization(problem.symmetric_tangent)
        out["pc_type"] = pc_type
        solver = LinearSolver(J, pc_type)
        out.update(linear_figures(solver))
        r = F.duplicate()
        J.mult(dx, r)
        r.axpy(-1.0, F)
        out["solve_relative_residual"] = r.norm() / max(F.norm(), 1e-300)

        def iteration():
            assemble()
            solver.refactor()
            solver.solve(F, dx)

        t = timed(iteration, n)
        out.update(iteration_s=t["wall"], iteration_cpu=t["cpu"],
                   iteration_over_linear=t["wall"] / (out["factor_s"] + out["solve_s"]),
                   iteration_over_linear_cpu=t["cpu"] / (out["factor_cpu"] + out["solve_cpu"]))
        solver.destroy()
        out["options"] = []
        for opts in option_sets:
            s = LinearSolver(J, pc_type, opts)
            out["options"].append({"options": opts, **linear_figures(s)})
            s.destroy()
    out["peak_memory_mb"] = common.peak_memory_mb()
    return out


def _linear_line(label, f):
    info = {k: f[k] for k in ("ordering", "factor_entries", "factor_memory_mb", "solver",
                              "mumps_error", "mumps_error_detail") if k in f}
    return (f"  {label:<20s}factor {1e3 * f['factor_s']:8.1f} ms (CPU {1e3 * f['factor_cpu']:.1f}, "
            f"first with analysis {1e3 * f['factor_first_s']:.1f}), solve {1e3 * f['solve_s']:.1f} ms"
            f"  {info}")


def report(r):
    """The figures of ``measure`` as text lines."""
    ms = lambda key: f"{1e3 * r[key]:9.2f} ms"  # noqa: E731
    lines = [f"{r['name']}: {r['wires']} wires, {r['elements']} elements, {r['dofs']} DOFs, "
             f"{r['ranks']} rank(s), nnz(J) {r['nnz']}, mallocs {r['mallocs']}"
             + (", full candidate pattern" if r["full_pattern"] else ""),
             f"  prepare             {r['prepare_s']:9.3f} s",
             f"  element assembly    {ms('assembly_s')}   (R then J at the same X; R + J in all "
             f"{1e3 * r['residual_and_jacobian_s']:.1f} ms)"]
    if r["contact"]:
        lines += [f"  contact evaluation  {ms('contact_evaluation_s')}",
                  f"  contact search      {ms('contact_search_s')}   (once per step)",
                  f"  contact pairs: {r['candidates']} candidates, {r['pattern_pairs']} in the "
                  f"pattern, {r['closest_points']} with a closest point, {r['active_pairs']} active"]
    if "factor_s" in r:
        lines += [_linear_line("MUMPS", r),
                  f"  |J dx - F| / |F| = {r['solve_relative_residual']:.1e}",
                  f"  Newton iteration    {ms('iteration_s')}   = {r['iteration_over_linear']:.2f} × "
                  f"(factor + solve); CPU {r['iteration_over_linear_cpu']:.2f} ×; target ≤ 1.3"]
        for o in r["options"]:
            lines.append(_linear_line(",".join(f"{k}={v}" for k, v in o["options"].items()), o))
    lines.append(f"  peak memory         {r['peak_memory_mb']:9.1f} MB")
    return lines


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("names", nargs="*", default=["tensile", "ped"], choices=sorted(common.BRAIDS))
    ap.add_argument("--contact", action="store_true")
    ap.add_argument("--full-pattern", action="store_true")
    ap.add_argument("--candidates", default="opposite_families", choices=["opposite_families", "all"])
    ap.add_argument("--elements", type=int, help="elements per wire (default: the braid's)")
    ap.add_argument("--no-linear", action="store_true", help="skip the factorization")
    ap.add_argument("--options", default="", help="PETSc option sets for the factorization")
    ap.add_argument("--repeat", type=int)
    ap.add_argument("--json", action="store_true", help="print the results for run_all.py")
    args = ap.parse_args(argv)
    for name in args.names:
        r = measure(name, args.contact, args.full_pattern, _option_sets(args.options), args.repeat,
                    args.candidates, args.elements, not args.no_linear)
        common.output(r, args.json, report)


if __name__ == "__main__":
    main()
