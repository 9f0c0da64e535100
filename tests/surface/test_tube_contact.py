"""Penalty beam-to-tube contact: closed-form forces and finite-difference consistency."""
import zlib

import numpy as np
import pytest

from fdpetsc.surface.tube import TubeContact, contact_extent, nodal_forces

EPS_C = 1.0e3


def straight_beam(rho, z0, z1, n_el, angle=0.3):
    """Elements of a straight beam parallel to the z axis at radial offset ρ."""
    radial = np.array([np.cos(angle), np.sin(angle), 0.0])
    z = np.linspace(z0, z1, n_el + 1)
    xt = np.zeros((n_el, 12))
    xt[:, 0:3] = rho * radial + z[:-1, None] * [0, 0, 1]
    xt[:, 3:6] = [0, 0, 1]
    xt[:, 6:9] = rho * radial + z[1:, None] * [0, 0, 1]
    xt[:, 9:12] = [0, 0, 1]
    return xt, np.diff(z), radial


def test_straight_beam_total_and_nodal_radial_force():
    r0, r_final, lam, R = 3.0, 2.0, 0.4, 0.2
    tube = TubeContact([0, 0, 0], [0, 0, 2], 10.0, r0,
                       {"type": "uniform", "final_inner_radius": r_final}, EPS_C)
    r_i = r0 + lam * (r_final - r0)
    delta = 0.03
    rho = r_i - R + delta
    xt, l_e, radial = straight_beam(rho, 1.0, 9.0, 8)
    res, K, info = tube.evaluate(xt, l_e, R, lam)
    np.testing.assert_allclose(info["gap"], -delta, atol=1e-13)
    np.testing.assert_allclose(info["force_density"], EPS_C * delta, rtol=1e-12)
    total = sum(res[:, 0:3] @ radial + res[:, 6:9] @ radial)
    assert total == pytest.approx(EPS_C * delta * 8.0, rel=1e-13)
    # consistent load of a constant line load q = ε_C δ: q l/2 per end, ± q l²/12 on tangents
    q = EPS_C * delta
    np.testing.assert_allclose(res[:, 0:3] @ radial, q * l_e / 2, rtol=1e-13)
    np.testing.assert_allclose(res[:, 3:6] @ radial, q * l_e**2 / 12, rtol=1e-12)
    np.testing.assert_allclose(res[:, 9:12] @ radial, -q * l_e**2 / 12, rtol=1e-12)
    f = nodal_forces(res, np.c_[np.arange(8), np.arange(1, 9)], 9)
    np.testing.assert_allclose(f @ radial, -q * np.r_[0.5, np.ones(7), 0.5], rtol=1e-12)
    pos = np.r_[xt[:, 0:3], xt[-1:, 6:9]]
    summary = tube.radial_force_summary(f, pos, lam, x_range=(1.0, 9.0))
    assert summary["total_radial_force"] == pytest.approx(q * 8.0, rel=1e-12)
    assert summary["total_radial_force_signed"] == pytest.approx(q * 8.0, rel=1e-12)
    assert summary["area"] == pytest.approx(2 * np.pi * r_i * 8.0, rel=1e-12)
    assert summary["pressure"] == pytest.approx(q * 8.0 / (2 * np.pi * r_i * 8.0), rel=1e-12)
    assert contact_extent(info) == pytest.approx((info["X"].min(), info["X"].max()))


def test_no_contact_outside_tube_or_inside_gap():
    tube = TubeContact([0, 0, 0], [0, 0, 1], 10.0, 2.0, None, EPS_C)
    xt, l_e, _ = straight_beam(1.95, 10.5, 12.0, 2)       # beyond X = length
    res, K, info = tube.evaluate(xt, l_e, 0.2, 0.0)
    assert np.all(res == 0) and np.all(K == 0) and np.all(np.isnan(info["gap"]))
    assert np.all(np.isnan(info["min_gap"]))
    xt, l_e, _ = straight_beam(1.0, 2.0, 4.0, 2)          # inside, not touching
    res, K, info = tube.evaluate(xt, l_e, 0.2, 0.0)
    assert np.all(res == 0) and np.allclose(info["min_gap"], 0.8)


def test_ring_radial_force_per_unit_length():
    """Coaxial ring of radius ρ in a tube of radius r_i < ρ + R: q = ε_C (ρ + R − r_i)."""
    rho, R, r_i, n_el = 2.0, 0.1, 2.05, 64
    tube = TubeContact([0, 0, -5], [0, 0, 1], 10.0, r_i, None, EPS_C)
    th = np.linspace(0.0, 2 * np.pi, n_el + 1)
    pts = rho * np.c_[np.cos(th), np.sin(th), np.zeros_like(th)]
    tan = np.c_[-np.sin(th), np.cos(th), np.zeros_like(th)]
    xt = np.c_[pts[:-1], tan[:-1], pts[1:], tan[1:]]
    l_e = np.full(n_el, rho * (th[1] - th[0]))            # arc length of the circle
    res, _, info = tube.evaluate(xt, l_e, R, 0.0)
    q = EPS_C * (rho + R - r_i)
    # The Hermite cubic with tangents scaled by l_e/2 deviates from the circle radially by
    # < 1e-6 ρ for Δθ = 2π/64, so the Gauss-point force densities match to 1e-6 ρ ε_C.
    np.testing.assert_allclose(info["force_density"], q, rtol=0, atol=1e-6 * rho * EPS_C)
    f = nodal_forces(res, np.c_[np.arange(n_el), (np.arange(n_el) + 1) % n_el], n_el)
    s = tube.radial_force_summary(f, pts[:-1], 0.0)
    # Lumping the distributed force to nodes projects it on the nodal radial directions:
    # a cos(θ − θ_node) factor, relative error ≈ Δθ²/12·… < 1e-3 for 64 elements.
    assert s["total_radial_force"] / (2 * np.pi * rho) == pytest.approx(q, rel=1e-3)
    assert s["total_radial_force_signed"] / (2 * np.pi * rho) == pytest.approx(q, rel=1e-3)
    # the resultant of all nodal forces vanishes by symmetry
    np.testing.assert_allclose(f.sum(axis=0), 0.0, atol=1e-9 * q)


def random_elements(tube, lam, X_range, rng, n=4, R=0.15, depth=0.04, length=0.3):
    """Short, randomly oriented, curved elements whose Gauss points all penetrate the tube."""
    e = tube.axis_direction
    b1 = np.cross(e, [1.0, 0.0, 0.0] if abs(e[0]) < 0.9 else [0.0, 1.0, 0.0])
    b1 /= np.linalg.norm(b1)
    b2 = np.cross(e, b1)
    rows, lens = [], []
    for _ in range(n):
        ends = []
        X0 = rng.uniform(*X_range)
        th0 = rng.uniform(0, 2 * np.pi)
        d = rng.normal(size=2)
        d *= length / np.linalg.norm(d)
        for X, th in ((X0, th0), (X0 + d[0], th0 + d[1] / 2.0)):
            r_i = tube.radius(np.array([X]), lam)[0]
            rho = r_i - R + depth * rng.uniform(0.8, 1.2)
            ends.append(tube.axis_start + X * e + rho * (np.cos(th) * b1 + np.sin(th) * b2))
        chord = ends[1] - ends[0]
        l = np.linalg.norm(chord) * rng.uniform(1.0, 1.05)
        ta = chord / np.linalg.norm(chord) + 0.1 * rng.normal(size=3)
        tb = chord / np.linalg.norm(chord) + 0.1 * rng.normal(size=3)
        rows.append(np.r_[ends[0], ta, ends[1], tb])
        lens.append(l)
    return np.array(rows), np.array(lens), R


STEPWISE = {"type": "stepwise", "transition": 1.0625, "plateau": 4.78125, "k_x": 0.6,
            "segments": [{"center": c, "radius": r} for c, r in
                         zip([2.83, 8.50, 14.17, 19.83, 25.50, 31.17],
                             [1.00, 1.25, 1.50, 1.75, 2.00, 2.25])]}

# Steep axial activation (k_x = 2, λ_shift = 0.5): at λ = 0.25, X ≈ 8 the activation varies
# along X, so r_i'' ≈ 0.1 inside the transition and the curvature terms of K matter.
STEEP = {"type": "stepwise", "transition": 1.0, "k_x": 2.0, "lambda_shift": 0.5,
         "segments": [{"center": 7.0, "radius": 1.5}, {"center": 9.0, "radius": 1.0}]}

# name, tube length, r0, motion, λ, axial range of the elements, transitions (midpoint, half width)
CASES = [
    ("none", 10.0, 2.0, None, 0.0, (1.0, 9.0), None),
    ("uniform", 10.0, 2.0, {"type": "uniform", "final_inner_radius": 1.2}, 0.6, (1.0, 9.0), None),
    ("crimp_front", 10.0, 2.0,
     {"type": "crimp_front", "final_inner_radius": 1.0, "front_width": 1.0}, 0.5, (3.5, 6.5),
     None),
    # Gauss points inside the paper's transitions around X = 5.665 and 11.335 (R_I' ≠ 0)
    ("stepwise_1", 34.0, 2.25, STEPWISE, 0.1, (5.35, 5.65), [(5.665, 0.53125)]),
    ("stepwise_2", 34.0, 2.25, STEPWISE, 0.7, (11.0, 11.3), [(11.335, 0.53125)]),
    ("stepwise_steep", 10.0, 2.0, STEEP, 0.25, (7.75, 8.05), [(8.0, 0.5)]),
]


@pytest.mark.parametrize("name,length,r0,motion,lam,X_range,transitions", CASES,
                         ids=[c[0] for c in CASES])
def test_residual_and_tangent_match_finite_differences(name, length, r0, motion, lam, X_range,
                                                       transitions):
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    axis = rng.normal(size=3)
    tube = TubeContact(rng.normal(size=3), axis, length, r0, motion, EPS_C)
    xt, l_e, R = random_elements(tube, lam, X_range, rng, length=0.4 if transitions is None else 0.2)
    res, K, info = tube.evaluate(xt, l_e, R, lam)
    assert np.all(info["gap"] < 0)
    if transitions:
        # the projections stay inside one transition (no kink of R_I between them)
        (mid, half), = transitions
        assert np.all(np.abs(info["zeta"] - mid) < half)
    np.testing.assert_allclose(K, np.transpose(K, (0, 2, 1)), rtol=0, atol=1e-9 * np.abs(K).max())
    h = 1e-6
    for k in range(xt.shape[0]):
        fd_r = np.empty(12)
        fd_K = np.empty((12, 12))
        for j in range(12):
            xp, xm = xt[k:k + 1].copy(), xt[k:k + 1].copy()
            xp[0, j] += h
            xm[0, j] -= h
            rp, _, ip = tube.evaluate(xp, l_e[k:k + 1], R, lam)
            rm, _, im = tube.evaluate(xm, l_e[k:k + 1], R, lam)
            fd_r[j] = (ip["energy"][0] - im["energy"][0]) / (2 * h)
            fd_K[:, j] = (rp[0] - rm[0]) / (2 * h)
        assert np.linalg.norm(fd_r - res[k]) <= 1e-6 * np.linalg.norm(res[k])
        assert np.linalg.norm(fd_K - K[k]) <= 1e-6 * np.linalg.norm(K[k])


def test_curved_surface_projection_is_the_true_normal():
    """On a crimp front, the closest point differs from ζ = X and the gap is the distance."""
    tube = TubeContact([0, 0, 0], [0, 0, 1], 10.0, 2.0,
                       {"type": "crimp_front", "final_inner_radius": 1.0, "front_width": 0.8}, 1.0)
    lam, R = 0.5, 0.0
    xt, l_e, _ = straight_beam(1.2, 4.0, 6.0, 1, angle=0.0)
    _, _, info = tube.evaluate(xt, l_e, R, lam)
    # brute force: minimum distance to the densely sampled meridian, sign from inside/outside
    zeta = np.linspace(0.0, 10.0, 400001)
    r = tube.radius(zeta, lam)
    for X, g, z in zip(info["X"][0], info["gap"][0], info["zeta"][0]):
        dist = np.hypot(zeta - X, r - 1.2)
        i = np.argmin(dist)
        assert z == pytest.approx(zeta[i], abs=1e-4)
        sign = 1.0 if tube.radius(np.array([X]), lam)[0] > 1.2 else -1.0
        assert g == pytest.approx(sign * dist[i], abs=1e-8)
    assert np.max(np.abs(info["zeta"] - info["X"])) > 1e-2


@pytest.mark.parametrize("g", [-0.01, 0.0, 0.004, 0.0099, 0.02])
def test_linear_quadratic_law_force_density_and_line_load(g):
    """The C¹ law ``linear_quadratic`` with g0 = 0.01: force density ε g0/2 (1 − g/g0)² for
    0 ≤ g < g0, ε (g0/2 − g) in penetration, none beyond g0 (closed forms)."""
    r0, R, g0 = 3.0, 0.2, 0.01
    tube = TubeContact([0, 0, 0], [0, 0, 1], 10.0, r0, None, EPS_C, law="linear_quadratic",
                       regularization=g0)
    xt, l_e, radial = straight_beam(r0 - R - g, 1.0, 9.0, 4)
    res, K, info = tube.evaluate(xt, l_e, R, 0.0)
    np.testing.assert_allclose(info["gap"], g, atol=1e-13)
    q = (EPS_C * g0 / 2 * (1 - g / g0) ** 2 if 0 <= g < g0 else
         EPS_C * (g0 / 2 - g) if g < 0 else 0.0)
    # rtol: near g0 the force is ∝ (1 − g/g0)², which amplifies the round-off of g
    np.testing.assert_allclose(info["force_density"], q, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(res[:, 0:3] @ radial, q * l_e / 2, rtol=1e-9, atol=1e-15)


def test_linear_quadratic_law_matches_finite_differences_across_its_branches():
    """Elements whose Gauss points lie in penetration, in the quadratic zone and beyond g0:
    the residual is the gradient of the energy and K the derivative of the residual."""
    rng = np.random.default_rng(7)
    g0 = 0.01
    tube = TubeContact([0, 0, 0], [0, 0, 1], 10.0, 2.0, None, EPS_C, law="linear_quadratic",
                       regularization=g0)
    xt, l_e, R = random_elements(tube, 0.0, (1.0, 9.0), rng, n=6, length=0.4)
    # pull some element ends inwards by up to 3 % of the radius: gaps from −0.04 to +0.05
    xt[:, [0, 1, 6, 7]] *= 1.0 - rng.uniform(0.0, 0.03, size=(xt.shape[0], 1))
    res, K, info = tube.evaluate(xt, l_e, R, 0.0)
    g = info["gap"]
    assert (g < 0).any() and ((g > 0) & (g < g0)).any() and (g > g0).any()
    h = 1e-6
    for k in range(xt.shape[0]):
        fd_r, fd_K = np.empty(12), np.empty((12, 12))
        for j in range(12):
            xp, xm = xt[k:k + 1].copy(), xt[k:k + 1].copy()
            xp[0, j] += h
            xm[0, j] -= h
            rp, _, ip = tube.evaluate(xp, l_e[k:k + 1], R, 0.0)
            rm, _, im = tube.evaluate(xm, l_e[k:k + 1], R, 0.0)
            fd_r[j] = (ip["energy"][0] - im["energy"][0]) / (2 * h)
            fd_K[:, j] = (rp[0] - rm[0]) / (2 * h)
        scale = max(np.linalg.norm(res[k]), 1e-12)
        assert np.linalg.norm(fd_r - res[k]) <= 1e-6 * scale + 1e-12
        assert np.linalg.norm(fd_K - K[k]) <= 1e-5 * max(np.linalg.norm(K[k]), 1e-9) + 1e-9
