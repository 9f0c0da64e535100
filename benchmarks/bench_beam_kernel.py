"""Timing of the beam element kernel: f and K of 10,000 deformed helix elements.

Prints the time per element and elements per second (compilation excluded by a warm-up
call). Run: ``.venv/bin/python benchmarks/bench_beam_kernel.py [--json]``.
"""
import sys
import time

import numpy as np

import common
from fdpetsc.beam import element

NE = 10_000
REPEAT = 3


def helix_elements(ne, radius=8.0, pitch=3.0, length=2.0):
    c = np.hypot(radius, pitch)
    s0 = length * np.arange(ne)
    s = np.stack([s0, s0 + length, s0 + 0.5 * length], axis=1)
    th = s / c
    pos = np.stack([radius * np.cos(th), radius * np.sin(th), pitch * th], axis=-1)
    tan = np.stack([-radius * np.sin(th), radius * np.cos(th), np.full_like(th, pitch)], -1) / c
    nor = np.stack([-np.cos(th), -np.sin(th), np.zeros_like(th)], axis=-1)
    g3 = np.cross(tan, nor)
    lam = np.stack([tan, nor, g3], axis=-1)
    # quaternion (w, x, y, z) of each triad (all traces here are > -1)
    w = 0.5 * np.sqrt(1.0 + np.trace(lam, axis1=-2, axis2=-1))
    v = np.stack([lam[..., 2, 1] - lam[..., 1, 2], lam[..., 0, 2] - lam[..., 2, 0],
                  lam[..., 1, 0] - lam[..., 0, 1]], -1) / (4.0 * w[..., None])
    qn = np.concatenate([w[..., None], v], -1)
    xt = np.concatenate([pos[:, 0], tan[:, 0], pos[:, 1], tan[:, 1]], axis=1)
    return xt, qn, np.full(ne, length)


def measure():
    rules = element.GaussRules()
    cf, cm = element.section_stiffness(radius=0.02, E=2e5, G=2e5 / 2.6)
    xt_ref, qn, l_e = helix_elements(NE)
    g0, k0 = element.reference_strains(xt_ref, qn, l_e, rules)
    rng = np.random.default_rng(0)
    xt = xt_ref + 0.01 * rng.standard_normal(xt_ref.shape)
    psi = 0.3 * rng.standard_normal((NE, 9))
    f = np.empty((NE, 21))
    K = np.empty((NE, 21, 21))
    element.internal_force_and_tangent(xt[:2], psi[:2], qn[:2], l_e[:2], g0[:2], k0[:2],
                                       cf, cm, rules)
    best = cpu = np.inf
    for _ in range(REPEAT):
        t0, c0 = time.perf_counter(), time.process_time()
        element.internal_force_and_tangent(xt, psi, qn, l_e, g0, k0, cf, cm, rules, f, K)
        best = min(best, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    return {"elements": NE, "rules": str(rules), "seconds": best, "cpu": cpu,
            "us_per_element": best / NE * 1e6, "cpu_us_per_element": cpu / NE * 1e6}


def report(r):
    return [f"rules: {r['rules']}",
            f"{NE} elements, f and K: {r['seconds'] * 1e3:.1f} ms (best of {REPEAT}; CPU "
            f"{r['cpu'] * 1e3:.1f} ms)",
            f"time per element: {r['us_per_element']:.2f} us",
            f"elements per second: {NE / r['seconds']:,.0f}"]


def main():
    common.output(measure(), "--json" in sys.argv, report)


if __name__ == "__main__":
    main()
