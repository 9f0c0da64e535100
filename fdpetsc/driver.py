"""The commands behind the CLI: check, geometry, run, post.

Every input problem is found before anything is written or solved: the scene is validated,
the model is built (node sets, couplings, braid clearance) and only then does output start.
"""
import json
import os
import sys
import time
import traceback

import numpy as np

import fdpetsc  # noqa: F401
from petsc4py import PETSc

from fdpetsc.cli import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK


def _comm():
    return PETSc.COMM_WORLD


def _say(*args):
    if _comm().getRank() == 0:
        print(*args, flush=True)


def _error(message):
    if _comm().getRank() == 0:
        print(f"fdpetsc: error: {message}", file=sys.stderr, flush=True)


class BadInput(Exception):
    pass


def prepare(scene_path, out=None, overrides=None):
    """Scene (with ``overrides``, key path → value) → Model → Problem, raising BadInput for
    anything wrong with the input."""
    from fdpetsc.geometry import GeometryError
    from fdpetsc.model import ModelError, build_model
    from fdpetsc.scene import SceneError, load_scene
    from fdpetsc.scene._check import writable_dir

    comm = _comm()
    try:
        scene = load_scene(scene_path, overrides=overrides)
        out_dir = writable_dir(os.path.abspath(out), "--out") if out else \
            writable_dir(str(scene.output.dir), "output.dir")
        model = build_model(scene, comm.getSize())
        from fdpetsc.build import build_problem, check_model

        checks = check_model(scene, model)
        problem = build_problem(comm, scene, model)
    except (SceneError, ModelError, GeometryError) as exc:
        message, file = str(exc), getattr(exc, "file", None)
        if file and not exc.path and file not in message:  # about the file as a whole
            message = f"{file}: {message}"
        raise BadInput(message) from exc
    return scene, model, problem, checks, out_dir


def _prepare_or_report(scene_path, out, overrides=None):
    """prepare(), or None after reporting the bad input (the caller exits with status 2)."""
    try:
        return prepare(scene_path, out, overrides)
    except BadInput as exc:
        _error(exc)
        return None


def _summary_lines(scene, model, problem, checks):
    lay = model.layout
    n_braid = int(np.count_nonzero(model.wire_family))
    lines = [f"wires      {model.n_wires} ({n_braid} braid, {model.n_wires - n_braid} beams)",
             f"elements   {lay.n_elements}",
             f"nodes      {lay.n_nodes}",
             f"dofs       {lay.n_dofs}",
             f"terms      {', '.join(problem.term_names)}"]
    if scene.overrides:
        lines.append("overrides  " + ", ".join(f"{k} = {json.dumps(v)}"
                                               for k, v in scene.overrides))
    st = scene.solver.stabilization
    if st is not None:
        when = "after every step" if st.relax == "every_step" else "at λ = 1"
        if st.relax == "every_step" and st.relaxation_tolerance is not None:
            when += (f" (before λ = 1 down to {st.relaxation_tolerance:g} × the force scale)")
        adaptive = (f" (adaptive up to {st.max_damping:g}, × {st.damping_factor:g} per change)"
                    if st.max_damping is not None else "")
        per = ("per load step" if st.pseudo_time == "step"
               else "per unit of λ (c / Δλ in a step)")
        momentum = f", momentum β = {st.momentum:g}" if st.momentum > 0 else ""
        lines.append(f"stabilized viscous, damping c = {st.damping:g} N/mm² {per}"
                     f"{adaptive}{momentum}, relaxed {when} in at most "
                     f"{st.relaxation_steps} repeats (docs/solver.md)")
    for r in range(lay.rank_dof_range.size - 1):
        wires = np.nonzero(lay.wire_rank == r)[0]
        if wires.size == 0:
            lines.append(f"rank {r:<5d} no wires (more ranks than wires: this rank idles)")
            continue
        ne = int(lay.elements_per_wire[wires].sum())
        lines.append(f"rank {r:<5d} wires {wires[0]}–{wires[-1]} ({wires.size}), {ne} elements, "
                     f"dofs {lay.rank_dof_range[r]}–{lay.rank_dof_range[r + 1] - 1}")
    for key, value in checks.items():
        lines.append(f"{key:<10s} {value}")
    return lines


def check(scene_path, out=None, overrides=None):
    prepared = _prepare_or_report(scene_path, out, overrides)
    if prepared is None:
        return EXIT_BAD_INPUT
    scene, model, problem, checks, _ = prepared
    for line in _summary_lines(scene, model, problem, checks):
        _say(line)
    return EXIT_OK


def _make_output(scene, model, problem, out_dir):
    from fdpetsc.output import Output

    return Output(out_dir, _comm().getRank(), model.reference_arrays(),
                  [m.name for m in scene.output.monitors], scene.output.vtu, scene.output.every,
                  scene.output.hdf5)


def geometry(scene_path, out=None, overrides=None):
    prepared = _prepare_or_report(scene_path, out, overrides)
    if prepared is None:
        return EXIT_BAD_INPUT
    scene, model, problem, checks, out_dir = prepared
    output = _make_output(scene, model, problem, out_dir)
    fields = problem.nodal_fields()
    monitors = problem.monitors(fields) if fields is not None else {}
    output.write_step(0, 0.0, 0, 0.0, fields, monitors)
    output.write_summary(_run_summary(scene, model, problem, None, "geometry", checks))
    _say(f"wrote the reference configuration to {out_dir}")
    return EXIT_OK


def _run_summary(scene, model, problem, stepper, status, checks, message=None, last=None):
    lay = model.layout
    wall = problem.timers.summary()
    out = {"dofs": lay.n_dofs, "nodes": lay.n_nodes, "elements": lay.n_elements,
           "wires": model.n_wires, "ranks": _comm().getSize(), "terms": problem.term_names,
           "steps": stepper.steps_done if stepper else 0,
           "cut_steps": stepper.total_cuts if stepper else 0,
           "newton_iterations": stepper.total_iterations if stepper else 0,
           "limited_iterations": stepper.limited_iterations if stepper else 0,
           "load_factor": stepper.lam if stepper else 0.0,
           "wall_s": wall, "status": status, "checks": checks,
           "mallocs": problem.assembler.mallocs()}
    if scene.overrides:
        out["overrides"] = dict(scene.overrides)
    if stepper is not None:
        out["linear_solver"] = stepper.linear_solver()
    out.update(problem.reports())
    if scene.braid is not None:
        b = scene.braid
        out["braid"] = {"wires_per_family": b.wires_per_family, "turns": b.turns,
                        "radius": b.radius, "length": b.length,
                        "pitch_angle_deg": b.pitch_angle_deg, "wire_radius": b.wire_radius,
                        "E": b.material.E, "G": b.material.G}
    if scene.surfaces:
        # What post-processing needs of the tubes (docs/output.md); beam_to_surface marks
        # the tube the wires touch.
        from fdpetsc.surface.term import motion_spec

        bs = scene.contact.beam_to_surface
        out["surfaces"] = {
            name: {"type": s.type, "axis": {"start": list(s.axis.start),
                                            "direction": list(s.axis.direction)},
                   "length": s.length, "inner_radius": s.inner_radius, "thickness": s.thickness,
                   "motion": motion_spec(s.motion),
                   "beam_to_surface": bs is not None and bs.surface == name}
            for name, s in scene.surfaces.items()}
    if message is not None:
        out["message"] = message
        out["last_converged_step"] = last
    return out


def _stepper(scene, problem, out_dir, restart):
    """(LoadStepper, the checkpoint or None): with ``restart`` the Problem and the stepper
    continue from the output directory's checkpoint. None after reporting a checkpoint that
    cannot be used (the caller exits with status 2)."""
    from fdpetsc import checkpoint
    from fdpetsc.solver import LoadStepper

    saved = None
    if restart:
        try:
            saved = checkpoint.load(_comm().tompi4py(), out_dir, scene, problem.term_names)
        except checkpoint.CheckpointError as exc:
            _error(exc)
            return None
        problem.restore(saved["problem"])
    stepper = LoadStepper(problem, scene.solver, log=_say)
    if saved is not None:
        stepper.restore(saved["stepper"])
        saved["notes"] = _continue_with_changes(scene, problem, stepper, saved)
    return stepper, saved


def _continue_with_changes(scene, problem, stepper, saved):
    """Let a restart (or a diagnosis) continue with the scene's changed solver or line
    contact settings; the lines that say so."""
    from fdpetsc import checkpoint

    notes = []
    if "solver" in saved["changed_sections"]:
        stepper.dlam = min(stepper.dlam, scene.solver.max_step)
        notes.append("the solver settings differ from those of the checkpoint's run: "
                     "continuing with this scene's (the next Δλ at most its max_step)")
    if checkpoint.LINE_CONTACT in saved["changed_sections"]:
        problem.line_contact_changed(stepper.steps_done)
        notes.append("the line contact settings differ from those of the checkpoint's run: "
                     f"continuing with this scene's from step {stepper.steps_done}")
    stab = problem.stabilization
    if stab is not None and stab.momentum > 0.0 and stab.last_step is None:
        notes.append("the checkpoint holds no motion of an easy step: the first increment "
                     "has no momentum (solver.stabilization.momentum)")
    return notes


def run(scene_path, out=None, restart=False, overrides=None):
    """Solve the scene (with ``overrides``, key path → value); with ``restart`` continue from
    the output directory's checkpoint."""
    from fdpetsc import checkpoint
    from fdpetsc.output import Output
    from fdpetsc.solver import SolveFailed, StepRecord

    prepared = _prepare_or_report(scene_path, out, overrides)
    if prepared is None:
        return EXIT_BAD_INPUT
    scene, model, problem, checks, out_dir = prepared
    digest = checkpoint.scene_digest(scene)
    started = _stepper(scene, problem, out_dir, restart)
    if started is None:
        return EXIT_BAD_INPUT
    stepper, saved = started
    if saved is not None and stepper.finished:
        _say(f"{out_dir}: the run already converged (step {stepper.steps_done}, "
             f"λ = {stepper.lam:.6g}); nothing to do")
        return EXIT_OK
    for line in _summary_lines(scene, model, problem, checks):
        _say(line)
    if saved is None:
        output = _make_output(scene, model, problem, out_dir)
    else:
        output = Output(out_dir, _comm().getRank(), model.reference_arrays(),
                        [m.name for m in scene.output.monitors], scene.output.vtu,
                        scene.output.every, scene.output.hdf5, resume_step=stepper.steps_done)

    def write(rec):
        with problem.timers.section("output"):
            fields = problem.nodal_fields()
            monitors = problem.monitors(fields) if fields is not None else {}
            output.write_step(rec.step, rec.load_factor, rec.iterations, rec.wall_s, fields, monitors,
                              attrs=stepper.step_attrs() if rec.step else {})
            output.write_summary(_run_summary(scene, model, problem, stepper, "running", checks))
            # After the step's output: the checkpoint never names a step not fully written.
            checkpoint.save(out_dir, digest, problem, stepper)

    stepper.on_step = write
    if saved is None:
        write(StepRecord(0, 0.0, 0.0, 0, 0.0, 0, 0.0, []))
    else:
        for note in saved["notes"]:
            _say(note)
        _say(f"restarted from step {stepper.steps_done} at λ = {stepper.lam:.6f} (checkpoint "
             f"written on {saved['ranks']} rank(s)); next Δλ = {stepper.dlam:.3e}")
        output.write_summary(_run_summary(scene, model, problem, stepper, "running", checks))
    try:
        stepper.run()
    except SolveFailed as exc:
        output.write_summary(_run_summary(scene, model, problem, stepper, "failed", checks,
                                          str(exc), exc.last_converged_step))
        output.close()
        _error(f"{exc} (every converged step is kept in {out_dir})")
        return EXIT_FAILED
    output.write_summary(_run_summary(scene, model, problem, stepper, "converged", checks))
    output.close()
    _say(f"converged: {stepper.steps_done} steps, {stepper.total_iterations} Newton iterations, "
         f"{stepper.total_cuts} cuts; output in {out_dir}")
    return EXIT_OK


def diagnose(scene_path, out=None, dlam=None, near=(), count=3, overrides=None):
    """Solve the next increment again from the output directory's checkpoint (the first
    from λ = 0 without one) and print the per-iterate report of ``fdpetsc.diagnose``;
    writes nothing. Exit status 0 if the increment converged, 1 if not."""
    from fdpetsc import checkpoint
    from fdpetsc import diagnose as report

    prepared = _prepare_or_report(scene_path, out, overrides)
    if prepared is None:
        return EXIT_BAD_INPUT
    scene, model, problem, checks, out_dir = prepared
    try:
        near = report.parse_near(near, list(model.wire_names))
        if dlam is not None and not 0.0 < dlam <= 1.0:
            raise ValueError(f"--dlam {dlam:g}: must be > 0 and <= 1")
    except ValueError as exc:
        _error(exc)
        return EXIT_BAD_INPUT
    started = _stepper(scene, problem, out_dir,
                       os.path.exists(os.path.join(out_dir, checkpoint.CHECKPOINT)))
    if started is None:
        return EXIT_BAD_INPUT
    stepper, saved = started
    if saved is None:
        _say(f"{out_dir} has no checkpoint: the first increment from λ = 0")
    elif stepper.finished:
        _error(f"{out_dir}: the run converged to λ = 1 (step {stepper.steps_done}); there is "
               "no next increment to diagnose")
        return EXIT_BAD_INPUT
    else:
        for note in saved["notes"]:
            _say(note)
        _say(f"from the checkpoint of step {stepper.steps_done} (λ = {stepper.lam:.6f})")
    recorder = report.IterateRecorder(problem, stepper)
    stepper.snes.setMonitor(recorder)
    attempt, target = stepper.solve_increment(stepper.dlam if dlam is None else dlam)
    _say(f"increment λ = {stepper.lam:.6f} → {target:.6f}: "
         f"{'converged' if attempt.accepted else 'not converged'} ({attempt.why()}, "
         f"{attempt.iterations} iterations)")
    for line in report.report(problem, recorder, problem.assembler.U, target, near, count):
        _say(line)
    return EXIT_OK if attempt.accepted else EXIT_FAILED


def post(out_dir):
    """Post-process an output directory (rank 0 writes; docs/postprocessing.md)."""
    from fdpetsc.post import listing, summary

    if not os.path.isdir(out_dir):
        _error(f"{out_dir}: no such output directory")
        return EXIT_BAD_INPUT
    if not os.path.exists(os.path.join(out_dir, "results.h5")):
        _error(f"{out_dir}: not an output directory of fdpetsc (no results.h5)")
        return EXIT_BAD_INPUT
    for line in listing.describe(out_dir):
        _say(line)
    if _comm().getRank() == 0:
        files, skipped, notes = summary.write_all(out_dir)
        for name in files:
            _say(f"wrote      {os.path.join(out_dir, name)}")
        for name, reason in skipped.items():
            _say(f"skipped    {name}: {reason}")
        for note in notes:
            _say(f"note       {note}")
    return EXIT_OK
