"""Command line: ``fdpetsc run|check|geometry|diagnose|post|sweep|study``.

Exit status: 0 done; 2 bad input (the message names the key or value, nothing is written);
1 the solve failed (run.json says why, every converged step is kept).

Arguments after the scene that start with ``-`` and are not fdpetsc's own options go to the
PETSc options database (``fdpetsc run scene.yaml -snes_monitor -ksp_type gmres``).
``--np N`` relaunches the command under ``mpirun -n N`` with the settings Open MPI needs on
this kind of machine (run as root, more ranks than cores). ``sweep`` and ``study`` run in one
process and pass ``--np N`` (and PETSc options) on to the ``fdpetsc run`` of every variant.
"""
import argparse
import os
import shutil
import subprocess
import sys

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def _parser():
    p = argparse.ArgumentParser(
        prog="fdpetsc",
        description="Geometrically exact beams with contact for braided flow diverters (PETSc).",
        epilog="PETSc options (-snes_monitor, -ksp_type, …) may follow any command.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def add(name, help_text, out=True):
        sp = sub.add_parser(name, help=help_text, description=help_text)
        sp.add_argument("scene", help="scene file (YAML), see docs/scene.md")
        if out:
            sp.add_argument("--out", metavar="DIR", help="output directory (overrides output.dir)")
        sp.add_argument("--np", type=int, metavar="N", default=None,
                        help="run on N MPI ranks (relaunches under mpirun)")
        sp.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE",
                        help="replace a scene key before the scene is validated: KEY a key "
                             "path as in scene errors (solver.max_step, beams[0].elements), "
                             "VALUE in YAML (0.001, [x, y], {damping: 0.1}); repeatable")
        return sp

    add("run", "solve the scene from λ = 0 to 1, writing output as it goes").add_argument(
        "--restart", action="store_true",
        help="continue from the last converged step in the output directory (checkpoint.h5)")
    add("check", "validate the scene and print the model summary (writes nothing)", out=False)
    add("geometry", "build the model and write its reference configuration (step 0)")
    sp = add("diagnose", "solve the next increment again from the checkpoint (the first one "
             "without) and list, per Newton iteration, the contact points near the largest "
             "residual (writes nothing)")
    sp.add_argument("--dlam", type=float, metavar="D", default=None,
                    help="the increment Δλ (default: the run's next one)")
    sp.add_argument("--near", nargs="+", metavar="WIRE@S", default=[],
                    help="also watch the node nearest to arc length S (mm) of WIRE")
    sp = sub.add_parser("post", help="post-process an output directory",
                        description="post-process an output directory (reads only DIR)")
    sp.add_argument("dir", metavar="DIR", help="output directory of a run")
    _add_variant_commands(sub)
    return p


def _count(text):
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1 (got {text!r})")
    return n


def _add_variant_commands(sub):
    """``sweep`` and ``study`` (docs/sweep.md). Their ``--np`` is stored as ``ranks``: it is
    for the variants' runs, not a relaunch of the command itself."""
    text = ("run a base scene over a grid of scene key values, each point a separate "
            "fdpetsc run; gather OUT/sweep.csv and plots (docs/sweep.md)")
    sp = sub.add_parser("sweep", help="run a base scene over a grid of key values",
                        description=text)
    sp.add_argument("sweep", nargs="?", metavar="SWEEP.yaml", help="sweep file (docs/sweep.md)")
    sp.add_argument("--out", metavar="DIR", help="sweep directory (overrides the file's out)")
    sp.add_argument("--slurm", action="store_true",
                    help="write the points and OUT/sweep.sbatch (a Slurm job array); run nothing")
    sp.add_argument("--np", dest="ranks", type=_count, metavar="N", default=None,
                    help="run every point on N MPI ranks")
    sp.add_argument("--jobs", type=_count, metavar="J", default=1,
                    help="run J points at a time (default 1; with --slurm: at most J array "
                         "tasks at a time)")
    sp.add_argument("--gather", metavar="DIR",
                    help="only gather DIR/sweep.csv and plots from the points that finished")
    text = ("run a case over ladders of settings (one key at a time), measure a quantity's "
            "error against a reference and the wall time, recommend the cheapest setting "
            "within a tolerance (docs/sweep.md)")
    sp = sub.add_parser("study", help="error against cost over ladders of settings",
                        description=text)
    sp.add_argument("study", metavar="STUDY.yaml", help="study file (docs/sweep.md)")
    sp.add_argument("--out", metavar="DIR", help="study directory (overrides the file's out)")
    sp.add_argument("--np", dest="ranks", type=_count, metavar="N", default=None,
                    help="run every run on N MPI ranks")


def _overrides(pairs, parser):
    """``--set KEY=VALUE`` arguments → {key path: value}, VALUE read as YAML like the scene."""
    from fdpetsc.scene import SceneError, read_yaml
    from fdpetsc.variants import key_parts

    out = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        try:
            if not sep:
                raise ValueError("must be KEY=VALUE")
            parts = key_parts(key)
            for other in out:  # one would silently replace (part of) the other
                shorter, longer = sorted((parts, key_parts(other)), key=len)
                if longer[:len(shorter)] == shorter:
                    raise ValueError(f"overlaps --set {other}=…: set each key once")
            out[key] = read_yaml(text, "--set")
        except (ValueError, SceneError) as e:
            parser.error(f"--set {pair}: {e}")
    return out


def mpirun_command(n, argv, module="fdpetsc"):
    """The mpirun invocation that runs ``python -m MODULE argv`` (the CLI by default) on n
    ranks here."""
    mpirun = shutil.which("mpirun") or "mpirun"
    cmd = [mpirun, "-n", str(n)]
    if n > (os.cpu_count() or 1):
        cmd.append("--oversubscribe")
    return cmd + [sys.executable, "-m", module] + argv


def _relaunch(args, argv):
    from fdpetsc._env import configure_environment

    env = configure_environment(dict(os.environ))
    # Each rank owns a core: threaded BLAS in every rank would oversubscribe them.
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    rest = []
    skip = False
    for a in argv:
        if skip:
            skip = False
            continue
        if a == "--np":
            skip = True
            continue
        if a.startswith("--np="):
            continue
        rest.append(a)
    return subprocess.call(mpirun_command(args.np, rest), env=env)


def _abort_all_ranks_on_error():
    """Under MPI an exception on one rank would leave the others waiting in a collective
    call forever: print it and abort the whole job instead."""
    from mpi4py import MPI

    if MPI.COMM_WORLD.Get_size() == 1:
        return
    default = sys.excepthook

    def hook(kind, value, tb):
        default(kind, value, tb)
        sys.stderr.flush()
        MPI.COMM_WORLD.Abort(EXIT_FAILED)

    sys.excepthook = hook


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = _parser()
    args, petsc_args = parser.parse_known_args(argv)
    # A PETSc option may take a value (-snes_max_it 12); anything else unrecognized is an error.
    unknown = [a for i, a in enumerate(petsc_args)
               if not a.startswith("-") and (i == 0 or not petsc_args[i - 1].startswith("-"))]
    if unknown:
        parser.error(f"unrecognized arguments: {' '.join(unknown)}")
    if args.command == "sweep" and (args.sweep is None) == (args.gather is None):
        parser.error("sweep needs a sweep file or --gather DIR (not both)")
    if args.command == "sweep" and args.gather and (args.slurm or args.out or args.ranks):
        parser.error("sweep --gather DIR takes no --out, --slurm or --np")
    if args.command in ("sweep", "study"):
        from mpi4py import MPI

        if MPI.COMM_WORLD.Get_size() > 1:
            parser.error(f"{args.command} runs in one process (not under mpirun); --np N runs "
                         "each variant on N ranks")
    overrides = _overrides(getattr(args, "overrides", []), parser)  # before a relaunch
    if getattr(args, "np", None):
        from mpi4py import MPI

        if MPI.COMM_WORLD.Get_size() == 1 and "OMPI_COMM_WORLD_SIZE" not in os.environ:
            return _relaunch(args, argv)

    import fdpetsc  # noqa: F401  (environment before petsc4py)
    import petsc4py

    _abort_all_ranks_on_error()

    petsc4py.init([sys.argv[0]] + petsc_args)
    from fdpetsc import driver

    if args.command == "post":
        return driver.post(args.dir)
    if args.command == "run":
        return driver.run(args.scene, args.out, restart=args.restart, overrides=overrides)
    if args.command == "diagnose":
        return driver.diagnose(args.scene, args.out, args.dlam, args.near, overrides=overrides)
    if args.command == "sweep":
        from fdpetsc import sweep

        return sweep.command(args.sweep, args.out, args.slurm, args.ranks, args.jobs,
                             args.gather, petsc_args)
    if args.command == "study":
        from fdpetsc import study

        return study.command(args.study, args.out, args.ranks, petsc_args)
    return getattr(driver, args.command)(args.scene, getattr(args, "out", None),
                                         overrides=overrides)


if __name__ == "__main__":
    sys.exit(main())
