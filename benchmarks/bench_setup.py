"""Set-up time before the first Newton iteration: scene parse + braid geometry + crossing
clearance + model (build_model, which includes the DOF layout and node sets).

Run: .venv/bin/python benchmarks/bench_setup.py [--ranks N] [--json]
Target: under 1 s for the PED braid (2 x 24 wires, 299 elements per wire).
The numba kernels are compiled (or loaded from the disk cache) in a warm-up run of the first
case, timed apart;
each case reports the best of three repeats.
"""
import argparse
import os
import tempfile
import time

import yaml

import common
from fdpetsc.build import check_model
from fdpetsc.model import build_model
from fdpetsc.scene import load_scene


def setup_scene(name, elements=None):
    """``common.braid_scene`` with a node set by axial window and a monitor, as a case has."""
    scene = common.braid_scene(name, "out", elements=elements, displace=1.0)
    length = common.BRAIDS[name]["length"]
    scene["node_sets"]["middle"] = {"braid": "all", "axial_window": [0.45 * length, 0.55 * length]}
    scene["output"]["monitors"] = [{"name": "back", "set": "back", "quantity": "position"}]
    return scene


CASES = {"PED 2x24, 299 el/wire": ("ped", None), "2x32, 600 el/wire": ("2x32", None)}


def time_once(path, n_ranks):
    t0 = time.perf_counter()
    scene = load_scene(path)
    t1 = time.perf_counter()
    model = build_model(scene, n_ranks)  # geometry + layout + node sets
    t2 = time.perf_counter()
    checks = check_model(scene, model)  # crossing clearance
    t3 = time.perf_counter()
    return (t1 - t0, t2 - t1, t3 - t2, t3 - t0), model, checks


def measure(n_ranks=4, repeat=3):
    out = {}
    with tempfile.TemporaryDirectory() as d:
        paths = {}
        for name, (braid, elements) in CASES.items():
            paths[name] = os.path.join(d, braid + ".yaml")
            with open(paths[name], "w") as f:
                yaml.safe_dump(setup_scene(braid, elements), f)
        t0 = time.perf_counter()
        time_once(paths[next(iter(CASES))], 1)  # compile / load the numba cache
        out["warm_up_s"] = time.perf_counter() - t0
        for name, path in paths.items():
            best = None
            for _ in range(repeat):
                t, model, checks = time_once(path, n_ranks)
                if best is None or t[3] < best[3]:
                    best = t
            lay = model.layout
            out[name] = {"wires": model.n_wires, "nodes": lay.n_nodes, "dofs": lay.n_dofs,
                         "crossings": checks["crossings"], "parse_s": best[0], "model_s": best[1],
                         "clearance_s": best[2], "total_s": best[3],
                         "clearance": checks["clearance"].split(" between")[0]}
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ranks", type=int, default=4, help="ranks of the partition (default 4)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    r = measure(args.ranks, args.repeat)
    if args.json:
        common.emit(r)
        return
    print(f"warm-up (imports done; numba compile or cache load): {r['warm_up_s']:.2f} s")
    print(f"{'case':24s} {'wires':>5s} {'nodes':>7s} {'dofs':>8s} {'crossings':>9s} {'parse s':>8s} "
          f"{'model s':>8s} {'clearance s':>11s} {'total s':>8s}  min clearance")
    for name in CASES:
        c = r[name]
        print(f"{name:24s} {c['wires']:5d} {c['nodes']:7d} {c['dofs']:8d} {c['crossings']:9d} "
              f"{c['parse_s']:8.3f} {c['model_s']:8.3f} {c['clearance_s']:11.3f} {c['total_s']:8.3f}"
              f"  {c['clearance']}")
        if name.startswith("PED"):
            verdict = "meets" if c["total_s"] < 1.0 else "MISSES"
            print(f"  PED set-up {c['total_s']:.3f} s {verdict} the 1 s target")


if __name__ == "__main__":
    main()
