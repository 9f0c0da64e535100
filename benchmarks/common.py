"""Pieces the benchmarks share: the paper's braids as scenes, timing, peak memory, and the
one-line JSON protocol through which ``run_all.py`` collects the results of a benchmark run
in a subprocess (its own peak memory, or under mpirun).
"""
import atexit
import json
import os
import resource
import shutil
import statistics
import sys
import tempfile
import time

import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

import fdpetsc  # noqa: E402,F401  (environment for petsc4py)
from petsc4py import PETSc  # noqa: E402

# Braids of the paper and a larger one for the growth with model size. The geometry check
# (crossing clearance) passes for each; elements_per_wire is overridden for the size series.
BRAIDS = {
    "tensile": {"wires_per_family": 12, "radius": 8.355, "length": 87.5, "pitch_angle": 61.73,
                "wire_radius": 0.11, "interweave": {"amplitude": 0.2}, "elements_per_wire": 80,
                "material": {"E": 206000.0, "G": 81500.0}},
    "ped": {"wires_per_family": 24, "radius": 2.125, "length": 20.0, "pitch_angle": 68.8,
            "wire_radius": 0.015, "interweave": {"amplitude": 0.025}, "elements_per_wire": 299,
            "material": {"E": 83000.0, "G": 41500.0}},
    "2x32": {"wires_per_family": 32, "radius": 2.5, "length": 20.0, "pitch_angle": 70.0,
             "wire_radius": 0.015, "interweave": {"amplitude": 0.025}, "elements_per_wire": 600,
             "material": {"E": 83000.0, "G": 41500.0}},
}
JSON_TAG = "BENCH-JSON "


def braid_scene(name, out, contact=None, elements=None, displace=1e-4, steps=1):
    """Scene of braid ``name``: one end clamped, the other displaced axially by ``displace``
    mm in ``steps`` steps; ``contact`` is None or the ``contact.beam_to_beam`` mapping."""
    braid = dict(BRAIDS[name])
    if elements is not None:
        braid["elements_per_wire"] = elements
    scene = {"braid": braid,
             "node_sets": {"front": {"braid": "ends_start"}, "back": {"braid": "ends_end"}},
             "boundary": [{"set": "front", "fix": "all"},
                          {"set": "back", "displace": [None, None, displace]}],
             "solver": {"steps": steps},
             "output": {"dir": out, "vtu": False}}
    if contact is not None:
        scene["contact"] = {"beam_to_beam": contact}
    return scene


def contact_settings(candidates="opposite_families"):
    """Beam-to-beam contact of the benchmarks: the tensile case's penalty and C¹ law, with
    the default regularization g0 = 0.1 r_w (the tensile case sets 0.02 mm ≈ 0.2 r_w)."""
    return {"penalty": 500.0, "candidates": candidates, "law": "linear_quadratic"}


def write_scene(scene, name="scene.yaml"):
    """Write ``scene`` into a fresh temporary directory (made on rank 0, path broadcast,
    removed when the process exits)."""
    mpi = PETSc.COMM_WORLD.tompi4py()
    d = None
    if mpi.Get_rank() == 0:
        d = tempfile.mkdtemp(prefix="fdpetsc-bench-")
        atexit.register(shutil.rmtree, d, True)
    d = mpi.bcast(d)
    path = os.path.join(d, name)
    if mpi.Get_rank() == 0:
        scene = dict(scene, output=dict(scene["output"], dir=os.path.join(d, "out")))
        with open(path, "w") as f:
            yaml.safe_dump(scene, f)
    mpi.Barrier()
    return path


def say(*args):
    if PETSc.COMM_WORLD.getRank() == 0:
        print(*args, flush=True)


def timed(fn, n, timers=None):
    """Medians over n calls of fn: wall seconds (all ranks synchronized around each call),
    CPU seconds of this process, and with ``timers`` (fdpetsc Timers) wall seconds per
    phase; per rank, the largest. On a machine shared with other work the CPU time is the
    steadier figure."""
    mpi = PETSc.COMM_WORLD.tompi4py()
    rows = []
    for _ in range(n):
        before = dict(timers.seconds) if timers else {}
        mpi.Barrier()
        t, c = time.perf_counter(), time.process_time()
        fn()
        c = time.process_time() - c
        mpi.Barrier()
        row = {"wall": time.perf_counter() - t, "cpu": mpi.allreduce(c, op=_max())}
        if timers:
            row.update({k: mpi.allreduce(timers.seconds[k] - before.get(k, 0.0), op=_max())
                        for k in timers.seconds})
        rows.append(row)
    return {k: statistics.median(r[k] for r in rows) for k in rows[0]}


def _max():
    from mpi4py import MPI

    return MPI.MAX


def peak_memory_mb():
    """Peak resident memory of this process (ru_maxrss, kB on Linux), the largest rank's."""
    kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return PETSc.COMM_WORLD.tompi4py().allreduce(kb, op=_max()) / 1024.0


def emit(result):
    """Hand a result to run_all.py: one tagged JSON line on rank 0."""
    if PETSc.COMM_WORLD.getRank() == 0:
        print(JSON_TAG + json.dumps(result), flush=True)


def output(result, as_json, report):
    """Print ``result`` for run_all.py (``as_json``) or as the lines of ``report(result)``."""
    if as_json:
        emit(result)
    else:
        for line in report(result):
            say(line)


def parse(stdout):
    """The results ``emit`` printed into ``stdout``."""
    return [json.loads(line[len(JSON_TAG):]) for line in stdout.splitlines()
            if line.startswith(JSON_TAG)]
