"""Radius fields r_i(X, λ) of the tube motions."""
import numpy as np
import pytest

from fdpetsc.surface.motions import MOTIONS, evaluate_many, make_motion

CENTERS = [2.83, 8.50, 14.17, 19.83, 25.50, 31.17]
RADII = [1.00, 1.25, 1.50, 1.75, 2.00, 2.25]
L_STEP, R0_STEP = 34.0, 2.25


def stepwise(**extra):
    spec = {"type": "stepwise", "plateau": 4.78125, "transition": 1.0625,
            "segments": [{"center": c, "radius": r} for c, r in zip(CENTERS, RADII)]}
    spec.update(extra)
    return make_motion(spec, R0_STEP, L_STEP)


def test_none_and_uniform():
    X = np.linspace(-1.0, 11.0, 7)
    assert np.all(make_motion(None, 3.0, 10.0).radius(X, 0.7)[0] == 3.0)
    r, r1, r2 = make_motion({"type": "uniform", "final_inner_radius": 1.0}, 3.0, 10.0).radius(X, 0.25)
    np.testing.assert_allclose(r, 2.5, rtol=0, atol=1e-15)
    assert np.all(r1 == 0.0) and np.all(r2 == 0.0)


def test_stepwise_targets_at_centers_and_initial_radius():
    m = stepwise()
    np.testing.assert_allclose(m.radius(CENTERS, 1.0)[0], RADII, rtol=0, atol=1e-14)
    X = np.linspace(-2.0, 36.0, 501)
    np.testing.assert_allclose(m.radius(X, 0.0)[0], R0_STEP, rtol=0, atol=1e-14)


def test_stepwise_field_shape_at_lambda_one():
    """Plateaus hold R_i, transitions (width ΔX_trans at the midpoints) are linear."""
    m = stepwise()
    mid = 0.5 * (CENTERS[0] + CENTERS[1])
    X = mid + np.array([-0.5 * 1.0625, -0.25, 0.0, 0.25, 0.5 * 1.0625])
    expect = 1.0 + 0.25 * (X - (mid - 0.53125)) / 1.0625
    np.testing.assert_allclose(m.radius(X, 1.0)[0], expect, rtol=0, atol=1e-14)
    np.testing.assert_allclose(m.radius([-5.0, 0.0, 5.0], 1.0)[0], 1.0, atol=1e-14)
    np.testing.assert_allclose(m.radius([31.0, 34.0, 40.0], 1.0)[0], 2.25, atol=1e-14)


def test_stepwise_continuous_in_x_and_lambda():
    m = stepwise()
    # |∂r/∂X| ≤ k_x max|R_I − r0| + max|R_I'| (|∂ŝ/∂X| ≤ k_x, ŝ ≤ 1); a jump would exceed it.
    lip_x = 20.0 / L_STEP * 1.25 + 0.25 / 1.0625
    X = np.linspace(-1.0, 35.0, 72001)
    for lam in (0.0, 0.02, 0.1, 0.5, 1.0):
        r = m.radius(X, lam)[0]
        assert np.max(np.abs(np.diff(r))) <= lip_x * (X[1] - X[0]) * (1 + 1e-9)
    # |∂r/∂λ| ≤ |R_I − r0| (A' + |∂f/∂λ|), A' ≤ k_t/(1 − e^{−k_t}), |∂f/∂λ| ≤ k_t/4 (1 + u_1), u_1 ≤ 1
    lip_lam = 1.25 * (20.0 / (1 - np.exp(-20.0)) + 20.0 / 4 * 2)
    lam = np.linspace(0.0, 1.0, 20001)
    for x in (0.0, 5.665, 17.0, 34.0):
        r = np.array([m.radius(np.array([x]), v)[0][0] for v in lam[::10]])
        assert np.max(np.abs(np.diff(r))) <= lip_lam * (lam[10] - lam[0])


@pytest.mark.parametrize("rounding", [0.0, 0.25])
def test_stepwise_derivatives_match_finite_differences(rounding):
    m = stepwise(k_x=2.0, rounding=rounding)  # steep axial activation: dr/dX, d²r/dX² ≠ 0
    # inside transitions and plateaus; with rounding also inside the rounded corners
    # (transition 1–2 spans 5.134–6.196 mm, 2–3 10.804–11.866 mm)
    X = np.array([5.5, 5.7, 11.2, 12.0, 16.9, 28.4, 5.0, 5.3, 6.1, 6.4, 11.8])
    h = 1e-5
    for lam in (0.05, 0.3, 0.8):
        r, r1, r2 = m.radius(X, lam)
        rp, r1p, _ = m.radius(X + h, lam)
        rm, r1m, _ = m.radius(X - h, lam)
        np.testing.assert_allclose(r1, (rp - rm) / (2 * h), rtol=1e-7, atol=1e-9)
        np.testing.assert_allclose(r2, (r1p - r1m) / (2 * h), rtol=1e-6, atol=1e-8)


def test_stepwise_rounding_is_the_paper_field_convolved_with_a_hat_kernel():
    """At λ = 1 (ŝ = 1) the field is R_I; rounded, it is R_I ∗ K_h, K_h(y) = (h − |y|)/h²,
    computed here by quadrature of the unrounded field: C², and equal to R_I farther than h
    from the transition ends."""
    from scipy.integrate import quad

    h = 0.25
    sharp, rounded = stepwise(), stepwise(rounding=h)
    lo = 0.5 * (CENTERS[0] + CENTERS[1]) - 0.5 * 1.0625  # the front corner of transition 1–2
    X = np.array([lo - 0.3, lo - 0.2, lo - 0.05, lo, lo + 0.1, lo + 0.24, lo + 0.7, lo + 1.0,
                  lo + 1.0625, lo + 1.2, 12.5, 20.0])

    def r_sharp(x):
        return sharp.radius(np.array([x]), 1.0)[0][0]

    def kinks(x):  # of the integrand: the kernel's peak and the corners of R_I
        return [y for y in (0.0, x - lo, x - lo - 1.0625) if -h < y < h]

    expect = [quad(lambda y: r_sharp(x - y) * (h - abs(y)) / h ** 2, -h, h, points=kinks(x),
                   epsabs=1e-13, epsrel=1e-13, limit=200)[0] for x in X]
    np.testing.assert_allclose(rounded.radius(X, 1.0)[0], expect, rtol=0, atol=1e-12)
    far = np.array([lo - 0.3, lo + 0.5, 12.5, 20.0])
    np.testing.assert_array_equal(np.abs(rounded.radius(far, 1.0)[0] - sharp.radius(far, 1.0)[0])
                                  < 1e-14, True)
    # C²: r'' at the ends of the rounded zone and at the corner is continuous
    for x0 in (lo - h, lo, lo + h):
        r2 = rounded.radius(np.array([x0 - 1e-9, x0 + 1e-9]), 1.0)[2]
        assert abs(r2[1] - r2[0]) < 1e-6
    assert rounded.radius(np.array([lo]), 1.0)[2][0] == pytest.approx(0.25 / 1.0625 / h)


def test_stepwise_rejects_inconsistent_plateau():
    with pytest.raises(ValueError, match="plateau"):
        stepwise(plateau=4.5)


def test_crimp_front_end_states_monotone_and_travelling():
    r0, r1, length = 4.5, 2.0, 175.0
    m = make_motion({"type": "crimp_front", "final_inner_radius": r1, "front_width": 8.0},
                    r0, length)
    X = np.linspace(0.0, length, 351)
    np.testing.assert_allclose(m.radius(X, 0.0)[0], r0, rtol=0, atol=1e-14)
    np.testing.assert_allclose(m.radius(X, 1.0)[0], r1, rtol=0, atol=1e-14)
    lam = np.linspace(0.0, 1.0, 201)
    r = np.array([m.radius(X, v)[0] for v in lam])
    assert np.all(np.diff(r, axis=0) <= 1e-14)          # the radius only shrinks with λ
    assert np.all(np.diff(r, axis=1) >= -1e-14)         # compressed behind the front (small X)
    # the half-compressed position moves along +X and sweeps the whole tube
    half = [X[np.argmin(np.abs(row - 0.5 * (r0 + r1)))] for row in r[40:161:40]]
    assert np.all(np.diff(half) > 0) and half[0] < 0.3 * length and half[-1] > 0.7 * length


def test_crimp_front_derivatives_match_finite_differences():
    m = make_motion({"type": "crimp_front", "final_inner_radius": 1.0, "front_width": 0.7},
                    2.0, 10.0)
    X = np.linspace(0.5, 9.5, 13)
    h = 1e-5
    r, r1, r2 = m.radius(X, 0.5)
    rp, r1p, _ = m.radius(X + h, 0.5)
    rm, r1m, _ = m.radius(X - h, 0.5)
    np.testing.assert_allclose(r1, (rp - rm) / (2 * h), rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(r2, (r1p - r1m) / (2 * h), rtol=1e-6, atol=1e-8)


def test_printed_crimping_factor_cannot_reach_target():
    """The paper's printed sigmoid, k_t = 20/225, λ_shift = 175.05, at λ = 1 over the tube."""
    k_t, shift = 20.0 / 225.0, 175.05
    X = np.linspace(0.0, 175.0, 11)
    factor = 0.5 / (1.0 + np.exp(-k_t * (1.0 - shift - X)))   # λ/2 · sigmoid at λ = 1
    assert factor.max() < 1e-6   # displacement ≈ 0 instead of the full (d_final − d_0)


def test_every_registered_motion_dispatches_to_its_function():
    spec = {"final_inner_radius": 1.3, "front_width": 0.9, "transition": 1.0,
            "segments": [{"center": 2.0, "radius": 1.0}, {"center": 6.0, "radius": 1.5}]}
    X = np.linspace(-1.0, 9.0, 23)
    for name, (code, function, _) in MOTIONS.items():
        m = make_motion(dict(spec, type=name), 2.0, 8.0)
        direct = np.array([function(x, 0.4, m.params) for x in X]).T
        np.testing.assert_array_equal(evaluate_many(code, X, 0.4, m.params), direct)
