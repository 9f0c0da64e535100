"""Broad phase: boxes, candidate pairs against brute force and an analytic braid."""
import numpy as np

from fdpetsc.beam._hermite import evaluate
from fdpetsc.contact.pairs import STATUS_ACTIVE, STATUS_INACTIVE, evaluate_element_pairs
from fdpetsc.contact.search import (
    candidate_pairs_from_boxes,
    element_boxes,
    find_candidate_pairs,
    last_in_wire,
    max_displacement,
)


def brute_force(lo, hi, wire, family, k):
    out = []
    n = lo.shape[0]
    for a in range(n):
        for b in range(a + 1, n):
            if (lo[a] <= hi[b]).all() and (lo[b] <= hi[a]).all():
                if wire[a] == wire[b] and b - a <= k:
                    continue
                if family[a] * family[b] > 0:
                    continue
                out.append((a, b))
    return np.array(out, dtype=np.int64).reshape(-1, 2)


def test_grid_equals_brute_force_on_random_boxes():
    rng = np.random.default_rng(7)
    n = 400
    lo = rng.uniform(0, 10, (n, 3))
    hi = lo + rng.uniform(0.01, 1.5, (n, 3)) ** 2
    wire = np.sort(rng.integers(0, 8, n))
    family = rng.integers(-1, 2, n)
    for k in (0, 1, 3):
        for fam in (np.zeros(n, dtype=np.int64), family):
            got = candidate_pairs_from_boxes(lo, hi, wire, fam, k)
            np.testing.assert_array_equal(got, brute_force(lo, hi, wire, fam, k))
    assert len(got) > 100


def test_boxes_bound_the_curve_and_displacement_bound():
    rng = np.random.default_rng(2)
    xt = rng.normal(size=(50, 12))
    l_e = rng.uniform(0.5, 3.0, 50)
    lo, hi = element_boxes(xt, l_e, 0.0)
    xt2 = xt + 0.1 * rng.normal(size=xt.shape)
    u = max_displacement(xt2, xt, l_e)
    worst = 0.0
    for e in range(50):
        for xi in np.linspace(-1, 1, 41):
            r = evaluate(xt[e], l_e[e], xi)[0]
            assert (r >= lo[e] - 1e-12).all() and (r <= hi[e] + 1e-12).all()
            worst = max(worst, np.linalg.norm(evaluate(xt2[e], l_e[e], xi)[0] - r))
    assert worst <= u


def helix_wires(n_w, radius, alpha, length, n_el, offset=0.0):
    """Two families of n_w helices; family −1 is phase-shifted by π/n_w.

    Family f winds with dθ/dz = f tan α / ρ0 on the radius ρ0 + f·offset (both families
    keep the same angular rate, so crossings stay where the phases agree).
    Returns xt (N, 12), l_e (N,), wire (N,), family (N,), θ0 per wire.
    """
    k = np.tan(alpha) / radius
    z = np.linspace(0.0, length, n_el + 1)
    xts, ls, wires, fams, phases = [], [], [], [], []
    w = 0
    for f in (1, -1):
        rho = radius + f * offset
        for i in range(n_w):
            th0 = 2 * np.pi * i / n_w + (np.pi / n_w if f < 0 else 0.0)
            th = th0 + f * k * z
            x = np.stack([rho * np.cos(th), rho * np.sin(th), z], axis=1)
            t = np.stack([-rho * np.sin(th) * f * k, rho * np.cos(th) * f * k,
                          np.ones_like(z)], axis=1)
            t /= np.linalg.norm(t, axis=1)[:, None]
            xts.append(np.concatenate([x[:-1], t[:-1], x[1:], t[1:]], axis=1))
            ls.append(np.full(n_el, (length / n_el) * np.sqrt(1 + (rho * k) ** 2)))
            wires.append(np.full(n_el, w))
            fams.append(np.full(n_el, f))
            phases.append(th0)
            w += 1
    return (np.concatenate(xts), np.concatenate(ls), np.concatenate(wires),
            np.concatenate(fams), np.array(phases), k)


def analytic_crossings(n_w, phases, k, length):
    """(wire +, wire −, z) of every crossing: θ_i + k z = θ_j − k z + 2π m, 0 < z < length."""
    out = []
    for i in range(n_w):
        for j in range(n_w):
            dth = phases[n_w + j] - phases[i]
            m_lo = int(np.ceil((0.0 - dth) / (2 * np.pi)))
            m_hi = int(np.floor((2 * k * length - dth) / (2 * np.pi)))
            for m in range(m_lo, m_hi + 1):
                out.append((i, n_w + j, (dth + 2 * np.pi * m) / (2 * k)))
    return out


def test_braid_candidates_contain_every_analytic_crossing():
    n_w, n_el, length = 12, 80, 87.5
    R_wire, offset = 0.15, 0.1
    xt, l_e, wire, family, phases, k = helix_wires(
        n_w, 8.355, np.radians(61.73), length, n_el, offset)
    pairs = find_candidate_pairs(xt, l_e, R_wire, 0.05, wire, family, 1)
    crossings = analytic_crossings(n_w, phases, k, length)
    # per pair of helices: 2 k L / 2π crossings, rounded to the window
    assert len(crossings) == 888
    dz = length / n_el
    found = set(map(tuple, pairs))
    for i, j, z in crossings:
        e = min(int(z / dz), n_el - 1)
        assert abs(z / dz - round(z / dz)) > 1e-6  # not at a node: one element each
        assert (i * n_el + e, j * n_el + e) in found
    assert (family[pairs[:, 0]] * family[pairs[:, 1]] < 0).all()
    assert (np.diff(pairs[:, 0] * len(xt) + pairs[:, 1]) > 0).all()
    # the narrow phase on the candidates claims every crossing exactly once
    last = last_in_wire(wire)
    out = evaluate_element_pairs(pairs, lambda e: xt[e], l_e, np.full(len(xt), R_wire),
                                 np.roll(last, 1), last, wire, params=[1.0]).result
    owned = np.isin(out.status, (STATUS_ACTIVE, STATUS_INACTIVE))
    assert owned.sum() == len(crossings)
    z_found = np.sort(out.point1[owned, 2])
    z_ref = np.sort([z for _, _, z in crossings])
    assert np.abs(z_found - z_ref).max() < 1e-3
    # helices at radii ρ0 ± 0.1 cross 0.2 apart: ḡ = 0.2 − 2 R_wire
    assert np.abs(out.gap[owned] - (2 * offset - 2 * R_wire)).max() < 1e-3
    assert (out.status[owned] == STATUS_ACTIVE).all()
