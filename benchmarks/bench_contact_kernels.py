"""Timing of the beam-to-beam contact kernels: broad phase and pair evaluation.

A braid of two families of 24 helices (radius 8.355, pitch angle 61.73°), 625 elements per
wire (30,000 elements) over an axial length that gives ≈ 4,000 crossings. Prints the time
per call after compilation (best of a few repeats): broad phase, the distance bounds of its
candidates (the Jacobian pattern's filter), narrow phase, displacement bound.

    .venv/bin/python benchmarks/bench_contact_kernels.py [--json]
"""
import sys
import time

import numpy as np

import common  # noqa: F401  (path and environment)
from fdpetsc.contact.pairs import STATUS_NAMES, evaluate_pairs
from fdpetsc.contact.search import (centerline_distance_bounds, find_candidate_pairs,
                                    last_in_wire, max_displacement)


def braid(n_w=24, n_el=625, radius=8.355, alpha=np.radians(61.73), length=98.0,
          offset=0.1):
    k = np.tan(alpha) / radius
    z = np.linspace(0.0, length, n_el + 1)
    xt, l_e, wire, family = [], [], [], []
    for f in (1, -1):
        rho = radius + f * offset
        for i in range(n_w):
            th = 2 * np.pi * i / n_w + (np.pi / n_w if f < 0 else 0.0) + f * k * z
            x = np.stack([rho * np.cos(th), rho * np.sin(th), z], axis=1)
            t = np.stack([-rho * np.sin(th) * f * k, rho * np.cos(th) * f * k,
                          np.ones_like(z)], axis=1)
            t /= np.linalg.norm(t, axis=1)[:, None]
            xt.append(np.concatenate([x[:-1], t[:-1], x[1:], t[1:]], axis=1))
            l_e.append(np.full(n_el, length / n_el * np.sqrt(1 + (rho * k) ** 2)))
            wire.append(np.full(n_el, len(wire)))
            family.append(np.full(n_el, f))
    return (np.concatenate(xt), np.concatenate(l_e), np.concatenate(wire),
            np.concatenate(family))


def best_of(fn, repeats=3):
    fn()  # compile / warm up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def measure():
    R, margin = 0.15, 0.05
    xt, l_e, wire, family = braid()
    last = last_in_wire(wire)
    t_search, pairs = best_of(lambda: find_candidate_pairs(xt, l_e, R, margin, wire,
                                                           family, 1))
    t_bound, _ = best_of(lambda: centerline_distance_bounds(xt, l_e, pairs))
    a, b = pairs[:, 0], pairs[:, 1]
    args = (xt[a], l_e[a], xt[b], l_e[b], R, R)

    def narrow():
        return evaluate_pairs(*args, eps=1.0, closed1=last[a], closed2=last[b])

    t_eval, out = best_of(narrow)
    t_disp, u = best_of(lambda: max_displacement(xt * 1.001, xt, l_e))
    return {"elements": len(xt), "candidates": len(pairs), "search_s": t_search,
            "bounds_s": t_bound, "evaluation_s": t_eval,
            "us_per_pair": t_eval / len(pairs) * 1e6,
            "statuses": {STATUS_NAMES[s]: int((out.status == s).sum()) for s in STATUS_NAMES},
            "mean_newton_iterations": float(out.iterations.mean()),
            "crossings_claimed": int((out.status <= 1).sum()), "max_displacement_s": t_disp,
            "u_max": float(u)}


def report(r):
    return [f"elements: {r['elements']}",
            f"broad phase: {r['candidates']} candidate pairs in {r['search_s'] * 1e3:.1f} ms, "
            f"their distance bounds in {r['bounds_s'] * 1e3:.1f} ms",
            f"narrow phase: {r['candidates']} pairs in {r['evaluation_s'] * 1e3:.1f} ms "
            f"({r['us_per_pair']:.2f} µs/pair), statuses {r['statuses']}, "
            f"mean Newton iterations {r['mean_newton_iterations']:.2f}",
            f"crossings claimed: {r['crossings_claimed']}",
            f"max_displacement: {r['max_displacement_s'] * 1e3:.2f} ms (u_max = {r['u_max']:.3g})"]


def main():
    common.output(measure(), "--json" in sys.argv, report)


if __name__ == "__main__":
    main()
