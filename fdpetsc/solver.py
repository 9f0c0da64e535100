"""Load stepping: one PETSc SNES solve per increment of the load factor λ ∈ [0, 1].

SNES (``newtonls`` with a line search; KSP ``preonly`` + a MUMPS factorization by default:
LDLᵀ, ``pc_type cholesky``, when every Term's tangent is symmetric, LU otherwise) solves
R(U; λ) = 0 for each increment. Around it an adaptive controller

- predicts each increment with the tangent at the last converged state, carrying the load
  and prescribed-displacement increments through it (``Assembler.tangent_predictor``),
- cuts the increment by ``cut_factor`` when SNES diverges or needs more than
  ``max_iterations`` iterations, or when a Term finds the converged state inadmissible
  (wires crossed where contact has no force), restoring the last converged state (at most
  ``max_cuts`` consecutive cuts, and never below ``min_step``),
- grows it by ``grow_factor`` (up to ``max_step``) after a step that took at most
  ``easy_iterations`` iterations,
- with an adaptive viscous stabilization (``max_damping``) raises its damping with the cuts
  and lowers it after easy steps (``ViscousStabilization.after_failure``/``after_step``),
- rebases the nodal triads after every converged increment and hands the step to the output.

Every default is set in the PETSc options database only if the user has not set it, so any
``-snes_*``, ``-ksp_*``, ``-pc_*`` option on the command line wins.
"""
import math
import time
from dataclasses import dataclass

import numpy as np

import fdpetsc  # noqa: F401
from petsc4py import PETSc

from fdpetsc import residual_report
from fdpetsc.reductions import global_max, global_min
from fdpetsc.stabilization import RELAXATION_FACTOR

DEFAULT_PETSC_OPTIONS = {
    "snes_type": "newtonls",
    "ksp_type": "preonly",
    "pc_factor_mat_solver_type": "mumps",
}
# l2 and cp accept any secant λ up to snes_linesearch_maxstep (PETSc's default 1e8), so they
# lengthen the Newton step as readily as they shorten it. That undoes max_increment and
# max_gap_change (the PED braid's first tube contact: λ = 20–300 on limited steps, |R| from
# 0.74 to 673 in six iterations); capped at 1 they may only shorten it. (bt reads maxstep as a
# length: not set.)
SECANT_LINE_SEARCHES = ("l2", "cp")
# Halvings of a step whose exact gaps break the limits (``LoadStepper._halve_to_exact_gaps``):
# the full PED's new minimum, 1.2 µm inside a wire, entered the force range at 2.66 µm after 6.
EXACT_GAP_HALVINGS = 6


def factorization(symmetric, solver_type="mumps"):
    """The ``pc_type``: MUMPS LDLᵀ (symmetric indefinite, SYM = 2, with pivoting) halves the
    factor's entries and cuts its time by a third to a half for the braids
    (docs/performance.md); LU when a Term's tangent is not symmetric (a dead moment load) or
    the factorization package is not MUMPS (UMFPACK and SuperLU have no Cholesky, PETSc's own
    does not pivot)."""
    return "cholesky" if symmetric and solver_type == "mumps" else "lu"


def solver_options(settings, symmetric):
    """The options a run puts into the database where the command line did not set them: the
    defaults, the scene's line search and ``petsc_options``, the factorization for the
    package and tangent that will be used, and the cap of a secant line search that will run
    (whichever of the command line, ``petsc_options`` and ``line_search`` chose it)."""
    user, db = _user_options(), PETSc.Options()
    scene = dict(settings.petsc_options or {})

    def effective(key, default):
        return db.getString(key) if key in user else scene.get(key, default)

    opts = {**DEFAULT_PETSC_OPTIONS, "snes_linesearch_type": settings.line_search, **scene}
    if "pc_type" not in scene:
        package = effective("pc_factor_mat_solver_type", opts["pc_factor_mat_solver_type"])
        opts["pc_type"] = factorization(symmetric, package)
    if (effective("snes_linesearch_type", settings.line_search) in SECANT_LINE_SEARCHES
            and "snes_linesearch_maxstep" not in user and "snes_linesearch_maxstep" not in scene):
        opts["snes_linesearch_maxstep"] = 1.0
    return opts


# Factorization errors that mean "workspace too small, increase ICNTL(14)" (MUMPS users'
# guide, INFOG(1)): −8/−9 integer/real workspace, −17/−20 MPI send/receive buffers. (The
# solve's own workspace errors surface from MatSolve as exceptions, not as a failed PC.)
MUMPS_WORKSPACE_ERRORS = (-8, -9, -17, -20)
MAX_WORKSPACE_PERCENT = 1000  # ICNTL(14) is raised by doubling up to this
DIVERGENCE_FACTOR = 1.0e8  # |R| above this multiple of the increment's first residual: diverged
MAX_FAILED_REPEATS = 2  # relaxation repeats in a row that fail end a step's relaxation (λ < 1)
RELAXATION_RECOVERY = 4  # relaxations whose repeats all converged before the factor is squared
MAX_RESOLVES = 5  # re-solves of one step for contact pairs found only at its converged state


class SolveFailed(Exception):
    """The load-step controller gave up; ``last_converged_step`` is kept on disk."""

    def __init__(self, message, last_converged_step, lam):
        super().__init__(message)
        self.last_converged_step = last_converged_step
        self.load_factor = lam


@dataclass
class StepRecord:
    step: int
    load_factor: float
    increment: float
    iterations: int
    residual: float
    cuts: int
    wall_s: float
    residual_history: list


@dataclass
class Attempt:
    """The outcome of solving one increment (``LoadStepper._solve_step``)."""
    reason: int  # SNES converged reason
    iterations: int
    history: list  # |R| of every iteration
    linear_failure: str = ""  # why the linear solver failed, '' if it did not
    inadmissible: str = ""  # why the converged state is no valid state, '' if it is

    @property
    def finite(self):
        return all(math.isfinite(v) for v in self.history)

    @property
    def converged(self):
        return self.reason > 0 and self.finite

    @property
    def accepted(self):
        return self.converged and not self.inadmissible

    def why(self):
        """Why the attempt was not accepted, for the log."""
        if self.inadmissible:
            return self.inadmissible
        if not self.finite:
            return "non-finite residual"
        name = _SNES_REASONS.get(self.reason, str(self.reason))
        return f"{name}: {self.linear_failure}" if self.linear_failure else name


_SNES_REASONS = {getattr(PETSc.SNES.ConvergedReason, n): n
                 for n in dir(PETSc.SNES.ConvergedReason) if not n.startswith("_")}


_USER_OPTIONS = None
_APPLIED = []  # the keys the last LoadStepper put into the database
_USER_VALUES = {}  # user options the last LoadStepper changed, with the user's values


def _user_options():
    """Options present when the first solver is created came from the command line (or
    PETSC_OPTIONS): they win over the scene's."""
    global _USER_OPTIONS
    if _USER_OPTIONS is None:
        _USER_OPTIONS = set(PETSc.Options().getAll())
    return _USER_OPTIONS


def _set_option(key, value):
    """Put ``key`` into the database for the rest of this run: the next LoadStepper removes
    it, or puts back the user's value."""
    db = PETSc.Options()
    if key in _user_options():
        _USER_VALUES.setdefault(key, db.getString(key))
    elif key not in _APPLIED:
        _APPLIED.append(key)
    db.setValue(key, str(value))


def _apply_scene_options(options):
    """Put ``options`` into the database where the user did not give them, after removing
    those of the previous LoadStepper: several runs in one process must not inherit each
    other's options. They stay for the whole run, not only for ``setFromOptions``: MUMPS reads
    its ``mat_mumps_*`` controls at every analysis (the first factorization and each one after
    the Jacobian pattern grew)."""
    db = PETSc.Options()
    for key in _APPLIED:
        db.delValue(key)
    _APPLIED.clear()
    for key, value in _USER_VALUES.items():
        db.setValue(key, value)
    _USER_VALUES.clear()
    user = _user_options()
    for key, value in options.items():
        if key not in user:
            db.setValue(key, "" if value is None else str(value))
            _APPLIED.append(key)


class LoadStepper:
    """Drives the Problem from λ = 0 to λ = 1."""

    def __init__(self, problem, settings, on_step=None, log=print):
        self.problem = problem
        self.assembler = problem.assembler
        self.s = settings
        self.on_step = on_step
        self.log = log if problem.comm.getRank() == 0 else (lambda *a, **k: None)
        self.lam = 0.0
        self._lam_target = 0.0
        _apply_scene_options(solver_options(settings, problem.symmetric_tangent))
        snes = PETSc.SNES().create(comm=problem.comm)
        snes.setFunction(self._residual, self.assembler.F)
        snes.setJacobian(self._jacobian, self.assembler.J)
        snes.setTolerances(rtol=settings.rtol, atol=settings.atol, stol=settings.stol,
                           max_it=settings.max_iterations)
        snes.setConvergenceTest(self._converged)
        self._limited = any(v is not None for v in (settings.max_increment,
                                                    settings.max_gap_change,
                                                    settings.max_range_entry))
        if self._limited:
            kin = problem.model.kinematics
            lo, hi = self.assembler.lo, self.assembler.hi
            pos = kin.pos_dofs.ravel()
            self._position_dofs = pos[(pos >= lo) & (pos < hi)] - lo
            self._prescribed_position_dofs = np.intersect1d(self._position_dofs,
                                                            self.assembler.bc_dofs - lo)
            snes.setLineSearchPreCheck(self._limit_increment)
            self._trial = self.assembler.U.duplicate()
        self.limited_iterations = 0
        # (linearized, final) scale of the last limited step (``_scale_to_limits``), and the
        # scale and this rank's worst exact gap (``Problem.gap_violation``) of its first
        # trial when the exact gaps halved it (None if they did not)
        self.step_scales = (1.0, 1.0)
        self.gap_violation = None
        snes.setFromOptions()
        snes.setConvergenceHistory(length=settings.max_iterations + 1, reset=True)
        self.snes = snes
        self.total_iterations = 0
        self.total_cuts = 0
        # The damping factor of the next relaxation repeat and the relaxations in a row
        # without a failed repeat (``_relax``).
        self.relaxation_factor = RELAXATION_FACTOR
        self.clean_relaxations = 0
        self.steps_done = 0
        self.dlam = 1.0 / settings.steps  # the next increment Δλ
        # Negative pivots of the last converged step's tangent (``_count_negative_pivots``).
        self.negative_pivots = None

    def linear_solver(self):
        """What factors the Jacobian: KSP and PC types and the factorization package; with
        MUMPS LDLᵀ the last converged step's ``negative_pivots``."""
        ksp = self.snes.getKSP()
        pc = ksp.getPC()
        out = {"ksp_type": ksp.getType(), "pc_type": pc.getType()}
        if pc.getType() in ("lu", "cholesky"):
            out["package"] = pc.getFactorSolverType()
        if self.negative_pivots is not None:
            out["negative_pivots"] = self.negative_pivots
        return out

    def _count_negative_pivots(self):
        """The negative pivots of the last factorization if it was MUMPS LDLᵀ (INFOG(12)),
        else None. By Sylvester's law of inertia they are the negative eigenvalues of that
        Jacobian: those of the tangent on the free DOFs (the Dirichlet rows and columns are
        unit rows and columns), with the viscous stabilization's c M where there is one.

        After a converged step the last factorization is the tangent at its last Newton
        iterate before the converged one, or, for a step that the tangent predictor solved
        (no iteration), at the step's start state. On several ranks MUMPS factors its root
        front with ScaLAPACK, whose pivots INFOG(12) does not count, unless
        ``-mat_mumps_icntl_13 1`` (then MUMPS factors it and the count is exact, but a
        singular tangent fails with INFOG(1) = −10 instead of being solved: a scene with an
        unsupported beam stopped so)."""
        pc = self.snes.getKSP().getPC()
        if pc.getType() != "cholesky" or pc.getFactorSolverType() != "mumps":
            return None
        try:
            factor = pc.getFactorMatrix()
        except PETSc.Error:  # reset after a failed factorization (a relaxation repeat's)
            return None
        return int(factor.getMumpsInfog(12))

    def step_attrs(self):
        """The Problem's per-step figures and, with MUMPS LDLᵀ, ``tangent_negative_pivots``
        of the last converged step (log line, results.h5 attributes)."""
        attrs = self.problem.step_attrs()
        if self.negative_pivots is not None:
            attrs["tangent_negative_pivots"] = self.negative_pivots
        return attrs

    # SNES callbacks -------------------------------------------------------------------------
    def _residual(self, snes, X, F):
        try:
            self.assembler.residual(X, F, self._lam_target)
        except FloatingPointError:
            F.set(np.nan)

    @property
    def residual_floor(self):
        """ε_mach ‖Σ_e (|r_e| + |K_e| m_e)‖ at the last residual evaluated (the Assembler's
        round-off scale): 5–17 times the level where Newton stagnates on round-off, measured
        for a 15 µm wire at 0 and 10 mm from the origin and a wall with ε_C = 1e10."""
        return np.finfo(float).eps * self.assembler.roundoff_scale

    def _converged(self, snes, it, norms):
        """|R| ≤ atol, or |R| ≤ rtol · (|reactions| + |applied loads|), or |R| ≤ the
        round-off floor.

        SNES's own relative test compares with the first residual of the increment, which
        after a predictor is dominated by the stiff axial modes of slender wires
        (EA/(EI/l²) ~ (l/R)²) and would accept unconverged states. The residual cannot be
        computed more accurately than ``residual_floor``, the round-off of its own terms and
        of the coordinates they read, so below it the state counts as converged.
        """
        fnorm = norms[2]
        R = PETSc.SNES.ConvergedReason
        if it == 0:
            self._f0 = fnorm
        if not math.isfinite(fnorm):
            return R.DIVERGED_FNORM_NAN
        if fnorm > DIVERGENCE_FACTOR * max(self._f0, self.s.atol):
            return R.DIVERGED_DTOL  # Newton is running away: cut now, not after max_iterations
        if fnorm <= max(self.s.atol, self.residual_floor):
            return R.CONVERGED_FNORM_ABS
        if it > 0 and fnorm <= self._rtol() * self.assembler.force_scale:
            return R.CONVERGED_FNORM_RELATIVE
        if it >= self.s.max_iterations:
            return R.DIVERGED_MAX_IT
        return R.CONVERGED_ITERATING

    def _largest_move(self, Y, dofs):
        y = Y.getArray(readonly=True)
        m = float(np.abs(y[dofs]).max()) if dofs.size else 0.0
        return global_max(self.problem.comm.tompi4py(), m)

    def _scale_to_limits(self, X, Y, move_floor=0.0):
        """Scale the increment Y at X so that no centerline point moves more than
        max(``max_increment``, ``move_floor``), no contact gap within reach of the force
        range changes by more than ``max_gap_change`` and no contact point outside the range
        enters it deeper than ``max_range_entry`` × the range (linearized); counts a limited
        iteration."""
        with self.problem.timers.section("step_limits"):
            self._scale_within_limits(X, Y, move_floor)

    def _scale_within_limits(self, X, Y, move_floor):
        scale = 1.0
        if self.s.max_increment is not None:
            m = self._largest_move(Y, self._position_dofs)
            limit = max(self.s.max_increment, move_floor)
            if m > limit:
                scale = limit / m
        linear = scale
        if self.s.max_gap_change is not None or self.s.max_range_entry is not None:
            linear = scale = min(scale, self.problem.gap_step_scale(
                X, Y, self._lam_target, self.s.max_gap_change, self.s.max_range_entry))
            scale = self._halve_to_exact_gaps(X, Y, scale)
        self.step_scales = (linear, scale)
        if scale < 1.0:
            Y.scale(scale)
            self.limited_iterations += 1

    def _halve_to_exact_gaps(self, X, Y, scale):
        """``scale`` halved until the exact gaps at X + scale Y keep the gap limits
        (``Problem.exceeds_gap_limits``), at most EXACT_GAP_HALVINGS times. The linearized
        limits hold the closest points of X only. At a shallow crossing of two wires bent
        around each other (the full PED at λ = 0.235, 20°) they touch along a flat valley of
        their distance, and a Newton step that turned one wire about its contact point made
        a new minimum 40 µm away on both wires, 1.2 µm inside the other wire, and Newton
        cycled. A point the linearized scale put exactly at its limit may lie nanometres past
        it and halve the step once more; with twice the limits that step cycled again."""
        self.gap_violation = None
        for k in range(EXACT_GAP_HALVINGS):
            # X + (s Y) rounded as SNES's basic line search forms the iterate from the scaled
            # step (waxpy could fuse it into one rounding): the trial is then bitwise the
            # iterate, whose contact evaluation it serves (docs/solver.md "Exact gaps").
            Y.copy(self._trial)
            self._trial.scale(scale)
            self._trial.axpy(1.0, X)
            if not self.problem.exceeds_gap_limits(X, self._trial, self._lam_target,
                                                   self.s.max_gap_change,
                                                   self.s.max_range_entry):
                break
            if k == 0:
                self.gap_violation = (scale, self.problem.gap_violation)
            scale *= 0.5
        return scale

    def _limit_increment(self, X, Y):
        """Line-search pre-check: a step that carries wires far past each other (or into the
        tube) before their contact is seen cannot be taken back by Newton. PETSc's newtonls
        steps to X − λY: Y is the negative increment, and the gap limits need its sign."""
        Y.scale(-1.0)
        self._scale_to_limits(X, Y)
        Y.scale(-1.0)
        return True

    def _limit_predictor(self, U_n, dU):
        """The predictor is a Newton step too: a tube closing in on a braid that its tangent
        does not yet hold sends it millimetres away. A point may move as far as the largest
        prescribed displacement increment if that exceeds ``max_increment`` (the Dirichlet
        rows then restore the prescribed values exactly)."""
        self._scale_to_limits(U_n, dU, self._largest_move(dU, self._prescribed_position_dofs))

    def _jacobian(self, snes, X, J, P):
        self.assembler.jacobian(X, P, self._lam_target)
        if J != P:
            J.assemble()

    def _use_new_jacobian(self):
        self.snes.setJacobian(self._jacobian, self.assembler.J)

    def _linear_solve_failure(self, raise_workspace=False):
        """(why the last linear solve failed or '', whether the workspace was raised), after
        making the next factorization start afresh; with ``raise_workspace``, with more
        workspace if MUMPS ran out of it.

        MUMPS keeps the error of a failed factorization (INFOG(1) < 0) in its instance, and
        PETSc 3.18 then reports every later factorization of the same pattern as failed, even
        of a regular matrix: after one Newton iterate with a singular tangent every cut would
        fail at its predictor (non-finite residual at iteration 0). Resetting the PC redoes
        the analysis. Pivots that LDLᵀ delays beyond the analysis' estimate exhaust the
        workspace (INFOG(1) = −8 or −9). A singular tangent delays them all, so at a Newton
        iterate that is no reason for more; at the converged state a step starts from (the
        tangent predictor) it is: a regular tangent may delay more pivots than estimated
        after the Jacobian pattern grew. ICNTL(14), the workspace's margin over the
        estimate in percent, is then doubled for the factorizations that follow."""
        ksp = self.snes.getKSP()
        if ksp.getConvergedReason() != PETSc.KSP.ConvergedReason.DIVERGED_PCSETUP_FAILED:
            return "", False
        pc = ksp.getPC()
        why, raised = "factorization failed", False
        if pc.getType() in ("lu", "cholesky") and pc.getFactorSolverType() == "mumps":
            factor = pc.getFactorMatrix()
            error, percent = factor.getMumpsInfog(1), factor.getMumpsIcntl(14)
            why += f", MUMPS INFOG(1) = {error}"
            if (raise_workspace and error in MUMPS_WORKSPACE_ERRORS
                    and percent < MAX_WORKSPACE_PERCENT):
                margin = min(2 * max(percent, 10), MAX_WORKSPACE_PERCENT)
                _set_option("mat_mumps_icntl_14", margin)
                why += f" (workspace: ICNTL(14) {percent} → {margin} %)"
                raised = True
        pc.reset()
        return why, raised

    def _predict(self, U_n, target):
        """Tangent predictor from U_n into ``_dU``; why it failed or ''. One that ran out of
        workspace is factored again at once with the raised margin."""
        ksp = self.snes.getKSP()
        self.assembler.tangent_predictor(U_n, target, ksp, self._dU)
        failure, raised = self._linear_solve_failure(raise_workspace=True)
        if raised:  # the same matrix, more workspace
            self.log(f"tangent predictor at λ = {target:.6f}: {failure}; factoring again")
            self.assembler.tangent_predictor(U_n, target, ksp, self._dU)
            failure, _ = self._linear_solve_failure()
        return failure

    def _solve_increment(self, U, U_n, target):
        """Tangent predictor from U_n, then SNES; the Attempt (without admissibility)."""
        failure = self._predict(U_n, target)
        if failure:
            return Attempt(PETSc.SNES.ConvergedReason.DIVERGED_LINEAR_SOLVE, 0, [],
                           f"tangent predictor: {failure}")
        if self._limited:
            self._limit_predictor(U_n, self._dU)
        U.axpy(1.0, self._dU)
        self.assembler.impose_dirichlet(U, target)
        self.snes.setConvergenceHistory(length=self.s.max_iterations + 1, reset=True)
        # SNES's time outside the phases timed inside it is the linear solve (and SNES's
        # bookkeeping): the Timers are exclusive.
        with self.problem.timers.section("linear_solve"):
            self.snes.solve(None, U)
        history = [float(v) for v in self.snes.getConvergenceHistory()[0]]
        return Attempt(self.snes.getConvergedReason(), self.snes.getIterationNumber(), history,
                       self._linear_solve_failure()[0])

    def _solve_step(self, U, U_n, target, step):
        """Solve the increment from U_n, again from the start when contact pairs appeared that
        its search had not seen; the last Attempt, with the reason why its converged state
        is inadmissible if it is."""
        for retry in range(MAX_RESOLVES + 1):
            attempt = self._solve_increment(U, U_n, target)
            self.total_iterations += attempt.iterations
            if not attempt.converged or retry == MAX_RESOLVES:
                break
            if self.problem.verify_step(U):
                break
            self.log(f"step {step + 1:4d}  λ = {target:.6f}  new contact pairs at the "
                     "converged state: solving the step again with them")
            U_n.copy(U)
            if self.problem.begin_retry(U):
                self._use_new_jacobian()
        if attempt.converged:
            attempt.inadmissible = self.problem.inadmissible()
        return attempt

    def _rtol(self):
        """The relative tolerance of the increment being solved: ``path_rtol`` before λ = 1
        if set, else ``rtol``."""
        if self.s.path_rtol is not None and self._lam_target < 1.0:
            return self.s.path_rtol
        return self.s.rtol

    def _tolerance(self):
        """The convergence test's bound on |R| at the last residual evaluated."""
        return max(self.s.atol, self.residual_floor, self._rtol() * self.assembler.force_scale)

    def _drag_tolerance(self, target):
        """The stabilization force a relaxed state may keep: the convergence test's bound, or
        before λ = 1 ``relaxation_tolerance`` × the force scale if that is larger."""
        tol, relative = self._tolerance(), self.s.stabilization.relaxation_tolerance
        if target == 1.0 or relative is None:
            return tol
        return max(tol, relative * self.assembler.force_scale)

    def _relaxes(self, target):
        """Whether the step to ``target`` is relaxed (``solver.stabilization.relax``)."""
        st = self.s.stabilization
        return st is not None and (target == 1.0 or st.relax == "every_step")

    def _relax(self, U, U_n, target, step):
        """Remove the viscous stabilization from a converged state (every step's, or only the
        one at λ = 1 with ``relax: final``): repeat the step from it with the damping scaled
        by a factor until the stabilization force c M ΔU of the last repeat passes the
        convergence test (before λ = 1 optionally a looser bound, ``_drag_tolerance``), at
        most ``relaxation_steps`` repeats. The factor starts at ``RELAXATION_FACTOR``. A
        repeat that does not converge is undone and tried again with the square root of the
        factor (a gentler reduction), which then stays, also for the next steps: the braid's
        soft modes change slowly, and a factor that failed once mostly fails again, each time
        at the cost of ``max_iterations`` (the PED: the first repeat of most steps at × 0.1).
        After ``RELAXATION_RECOVERY`` relaxations in a row whose repeats all converged (a step
        whose drag needed no repeat does not count) the factor is squared (down to
        ``RELAXATION_FACTOR``), as a cut increment grows again after easy steps. Before
        λ = 1, ``MAX_FAILED_REPEATS`` repeats in a row that do not converge end the
        relaxation of the step (even a gentler one then seldom does: the repeat must move the
        braid as far as the drag held it back). The state kept is the last converged one,
        whose stabilization force is logged. Returns (iterations, |R| history) of the
        repeats."""
        stab = self.problem.stabilization
        its_all, history_all = 0, []
        factor = self.relaxation_factor
        any_failed = converged_any = False
        force = stab.force()
        tol = self._drag_tolerance(target)
        failed = 0  # consecutive repeats that did not converge
        for k in range(self.s.stabilization.relaxation_steps):
            if force <= tol or (failed >= MAX_FAILED_REPEATS and target < 1.0):
                break
            U.copy(U_n)  # the state to fall back on
            saved = stab.rebase(self.assembler.view(U), factor)
            self.assembler.invalidate()
            attempt = self._solve_step(U, U_n, target, step)
            its_all += attempt.iterations
            if not attempt.accepted:
                U_n.copy(U)
                stab.restore_base(saved)
                self.problem.begin_retry(U)
                self.assembler.residual(U, self.assembler.F, target)
                self.log(f"step {step + 1:4d}  λ = {target:.6f}  relaxation {k + 1} (damping × "
                         f"{factor:.3g}) did not converge ({attempt.why()}): back to the state "
                         f"with stabilization force {force:.3e}")
                factor = math.sqrt(factor)
                failed += 1
                any_failed = True
                continue
            failed = 0
            converged_any = True
            history_all += attempt.history
            new = stab.force()
            tol = self._drag_tolerance(target)
            self.log(f"step {step + 1:4d}  λ = {target:.6f}  relaxation {k + 1}: damping "
                     f"{stab.step_damping:.3e}, {attempt.iterations} iterations, "
                     f"stabilization force {force:.3e} → {new:.3e}")
            force = new
        if force > tol:
            bound = ("the convergence test's" if tol == self._tolerance()
                     else "relaxation_tolerance × the force scale,")
            after = (f"{failed} repeats in a row did not converge" if failed >= MAX_FAILED_REPEATS
                     else "the relaxation steps")
            self.log(f"step {step + 1:4d}  λ = {target:.6f}  warning: the stabilization force "
                     f"{force:.3e} is above {bound} {tol:.3e} after {after}: this state is not "
                     "a static equilibrium to that tolerance "
                     "(solver.stabilization.relaxation_steps, docs/solver.md)")
        if any_failed or converged_any:  # one that repeated nothing says nothing of the factor
            self.clean_relaxations = 0 if any_failed else self.clean_relaxations + 1
        if self.clean_relaxations >= RELAXATION_RECOVERY:
            factor = max(factor * factor, RELAXATION_FACTOR)
            self.clean_relaxations = 0
        self.relaxation_factor = factor
        stab.end_relaxation()
        return its_all, history_all

    def _where_unbalanced(self, U, target, attempt):
        """For the log of an attempt that did not converge to a finite state: the nodes with
        the largest residual at its last iterate U and the Terms it comes from
        (``residual_report``); '' for a converged but inadmissible state or a non-finite one."""
        if attempt.inadmissible or not attempt.finite:
            return ""
        if not global_min(self.problem.comm.tompi4py(),
                          int(np.isfinite(U.getArray(readonly=True)).all())):
            return ""
        return residual_report.describe(residual_report.largest_residuals(self.problem, U, target))

    # stepping ---------------------------------------------------------------------------------
    def _begin_increment(self, U, U_n, dlam):
        """Start the increment λ → λ + Δλ (Δλ ≤ 1 − λ) from the state U, kept in U_n; the
        target λ."""
        target = self.lam + dlam
        if 1.0 - target < 1e-9:
            target = 1.0
        U.copy(U_n)
        self._lam_target = target
        if self.problem.stabilization is not None:
            self.problem.stabilization.set_increment(target - self.lam)
        if self.problem.begin_step(U, target):
            self._use_new_jacobian()
        return target

    def solve_increment(self, dlam):
        """Solve the increment λ → λ + Δλ from the current state as a step would (no
        relaxation repeats), without accepting it (``fdpetsc diagnose``); (the Attempt, the
        target λ), U left at its last iterate."""
        U = self.assembler.U
        U_n = U.duplicate()
        self._dU = U.duplicate()
        target = self._begin_increment(U, U_n, min(dlam, 1.0 - self.lam))
        return self._solve_step(U, U_n, target, self.steps_done), target

    def run(self):
        s = self.s
        U = self.assembler.U
        U_n = U.duplicate()
        self._dU = U.duplicate()
        dlam = self.dlam
        consecutive_cuts = 0
        step = self.steps_done
        while not self.finished:
            dlam = min(dlam, 1.0 - self.lam)
            target = self._begin_increment(U, U_n, dlam)
            t0 = time.perf_counter()
            attempt = self._solve_step(U, U_n, target, step)
            its, history = attempt.iterations, attempt.history
            if attempt.accepted and self._relaxes(target):
                relax_its, relax_history = self._relax(U, U_n, target, step)
                its += relax_its
                history = history + relax_history
            if attempt.accepted:
                dlam_prev = target - self.lam
                self.problem.accept_step(U)
                self.lam = target
                step += 1
                self.steps_done = step
                wall = time.perf_counter() - t0
                rec = StepRecord(step, target, dlam_prev, its, history[-1] if history else 0.0,
                                 consecutive_cuts, wall, history)
                before, self.negative_pivots = self.negative_pivots, self._count_negative_pivots()
                note = "".join(f"  {k} {v:.4g}" for k, v in self.step_attrs().items())
                self.log(f"step {step:4d}  λ = {target:.6f}  Δλ = {dlam_prev:.3e}  "
                         f"iterations {its:2d}  |R| = {rec.residual:.3e}  {wall:.2f} s{note}")
                for warning in self.problem.step_warnings() + self._stability_warnings(before):
                    self.log(f"step {step:4d}  warning: {warning}")
                consecutive_cuts = 0
                # How hard the increment was: the relaxation repeats do not count.
                easy = attempt.iterations <= s.easy_iterations
                if easy:
                    dlam = min(dlam * s.grow_factor, s.max_step)
                if self.problem.stabilization is not None:
                    self._log_damping(self.problem.stabilization.after_step(easy), step, target)
                self.dlam = dlam  # before on_step: a checkpoint written there holds the next Δλ
                if self.on_step is not None:
                    self.on_step(rec)
            else:
                where = self._where_unbalanced(U, target, attempt)
                U_n.copy(U)
                self.problem.reject_step()
                self.total_cuts += 1
                consecutive_cuts += 1
                reason_name = attempt.why()
                new = dlam * s.cut_factor
                status = "rejected" if attempt.inadmissible else "not converged"
                self.log(f"step {step + 1:4d}  λ = {target:.6f}  {status} ({reason_name}, "
                         f"{its} iterations): cutting Δλ {dlam:.3e} → {new:.3e}")
                if where:
                    self.log(f"step {step + 1:4d}  λ = {target:.6f}  largest residuals of the "
                             f"last iterate: {where}")
                if new < s.min_step or consecutive_cuts > s.max_cuts:
                    limit = (f"below min_step = {s.min_step:g}" if new < s.min_step
                             else f"more than max_cuts = {s.max_cuts} consecutive cuts")
                    raise SolveFailed(
                        f"load step from λ = {self.lam:.6g} did not converge ({reason_name}); "
                        f"the increment would be {new:.3e}, {limit}", step, self.lam)
                dlam = new
                if self.problem.stabilization is not None:
                    self._log_damping(self.problem.stabilization.after_failure(consecutive_cuts),
                                      step + 1, target)
        return step

    def _log_damping(self, change, step, target):
        """Log a change (old c, new c) of the adaptive damping, if there was one."""
        if change is None:
            return
        self.assembler.invalidate()  # the residual function changed with c
        verb = "raising" if change[1] > change[0] else "lowering"
        self.log(f"step {step:4d}  λ = {target:.6f}  {verb} the damping c {change[0]:.3g} → "
                 f"{change[1]:.3g} N/mm² (solver.stabilization.max_damping, docs/solver.md)")

    def _stability_warnings(self, before):
        """A warning when the tangent has more negative eigenvalues than at the last step."""
        n = self.negative_pivots
        if n is None or n <= (before or 0):
            return []
        return [f"the tangent has {n} negative eigenvalue(s) (LDLᵀ negative pivots; "
                f"{before or 0} at the step before): this state is no stable equilibrium "
                "(a buckling mode, or contacts held in an unstable configuration), and "
                "Newton may stall from here (docs/solver.md)"]

    @property
    def finished(self):
        return self.lam >= 1.0 - 1e-12

    @property
    def lam(self):
        """λ of the last converged state, the λ_n of the Dirichlet targets' base triads."""
        return self._lam

    @lam.setter
    def lam(self, value):
        self._lam = value
        self.assembler.lam_base = value

    # restart ----------------------------------------------------------------------------------
    def checkpoint(self):
        """The controller's state after a converged step (consecutive cuts are 0 there)."""
        out = {"lam": self.lam, "dlam": self.dlam, "steps_done": self.steps_done,
               "total_cuts": self.total_cuts, "total_iterations": self.total_iterations,
               "limited_iterations": self.limited_iterations}
        if self.problem.stabilization is not None:
            out["stabilization"] = {**self.problem.stabilization.checkpoint(),
                                    "relaxation_factor": self.relaxation_factor,
                                    "clean_relaxations": self.clean_relaxations}
        return out

    def restore(self, state):
        for key in self.checkpoint():
            if key != "stabilization":
                setattr(self, key, state[key])
        # A run restarted with stabilization switched on starts its figures afresh.
        if self.problem.stabilization is not None and "stabilization" in state:
            self.problem.stabilization.restore(state["stabilization"])
            saved = state["stabilization"]
            self.relaxation_factor = saved.get("relaxation_factor", self.relaxation_factor)
            self.clean_relaxations = saved.get("clean_relaxations", 0)
