"""Line contact of element pairs: closed-form loads, quadrature of the gap, finite
differences of potential and residual, history normal, blending weights."""
import math

import numpy as np
import pytest
from scipy.integrate import quad

from fdpetsc.contact._kernels import LAW_LINEAR, STATUS_ACTIVE, STATUS_OUTSIDE
from fdpetsc.contact.line import LineRule, evaluate_line_pairs
from fdpetsc.contact.pairs import STATUS_DEGENERATE, evaluate_pairs
from tests.contact.test_pairs import curved_element

R = 0.3
EPS = 50.0


def straight(start, end):
    start, end = np.asarray(start, float), np.asarray(end, float)
    t = (end - start) / np.linalg.norm(end - start)
    return np.concatenate([start, t, end, t])


def line(xt1, xt2, rule, l1=2.0, l2=2.0, **kw):
    return evaluate_line_pairs(xt1[None], l1, xt2[None], l2, R, R, rule, law=LAW_LINEAR,
                               params=[EPS], **kw)


@pytest.mark.parametrize("factor", [1.0, 0.25])
def test_parallel_overlap_carries_c_times_the_point_force(factor):
    """Parallel wires overlapping by δ along a whole element: point contact has no closest
    point (degenerate); line contact carries the uniform load c ε_p δ / l1, whose resultant
    is c ε_p δ, pushing the wires apart."""
    delta = 0.01
    xt1 = straight([-1, 0, 2 * R - delta], [1, 0, 2 * R - delta])
    xt2 = straight([-1.5, 0, 0], [1.5, 0, 0])
    point = evaluate_pairs(xt1[None], 2.0, xt2[None], 3.0, R, R, eps=EPS)
    assert point.status[0] == STATUS_DEGENERATE
    out = line(xt1, xt2, LineRule.of(4, (10, 20), factor), l2=3.0)
    assert (out.status == STATUS_ACTIVE).all() and out.active.tolist() == [0]
    np.testing.assert_allclose(out.gap, -delta, atol=1e-12)
    np.testing.assert_allclose(out.line_force, factor * EPS * delta / 2.0, rtol=1e-12)
    r = out.residual[0]
    force1 = -(r[0:3] + r[6:9])  # position DOFs x_a, x_b of element 1
    np.testing.assert_allclose(force1, [0, 0, factor * EPS * delta], atol=1e-12)
    np.testing.assert_allclose(-(r[12:15] + r[18:21]), [0, 0, -factor * EPS * delta],
                               atol=1e-12)


def test_shallow_crossing_potential_matches_the_integral_of_the_gap():
    """Straight wires crossing at 8° with the centerlines 0.98 (R1 + R2) apart: Π_l is the
    integral (c/l1) ∫ ½ ε_p ⟨g(s)⟩² ds along wire 1, g(s) = √(d0² + s² sin²α) − R1 − R2
    (SciPy quad), and the Gauss sum approaches it (the overlap ends inside the element,
    where the integrand has a kink)."""
    alpha = math.radians(8.0)
    d0 = 0.98 * 2 * R
    xt1 = straight([-1, 0, d0], [1, 0, d0])
    c, s = math.cos(alpha), math.sin(alpha)
    xt2 = straight([-3 * c, -3 * s, 0], [3 * c, 3 * s, 0])

    def phi(x):
        g = math.sqrt(d0**2 + (x * s) ** 2) - 2 * R
        return 0.5 * EPS * min(g, 0.0) ** 2

    zone = math.sqrt((2 * R) ** 2 - d0**2) / s
    assert zone < 0.9
    exact = quad(phi, -1, 1, points=[-zone, zone])[0] / 2.0
    errors = []
    for n in (8, 32):
        out = line(xt1, xt2, LineRule.of(n, (15, 25), 1.0), l2=6.0)
        errors.append(abs(out.potential[0] - exact) / exact)
    assert errors[1] < 2e-3 and errors[1] < errors[0]


def _fd_case(seed, angle_deg):
    rng = np.random.default_rng(seed)
    d = np.array([1.0, 0.2, 0.0])
    a = math.radians(angle_deg)
    d2 = np.array([math.cos(a) * d[0] - math.sin(a) * d[1],
                   math.sin(a) * d[0] + math.cos(a) * d[1], 0.0])
    xt1 = curved_element(rng, np.zeros(3), d, 2.0, bend=0.05)
    xt2 = curved_element(rng, np.array([0.1, 0.0, -0.5]), d2, 2.6, bend=0.05)
    return xt1, xt2


@pytest.mark.parametrize("seed,angle", [(0, 3.0), (1, 6.0), (2, 0.0)])
def test_residual_and_tangent_by_finite_differences(seed, angle):
    """Below the first shift angle (w_l = 1 at every Gauss point) the residual is ∂Π_l/∂q
    and the tangent ∂r/∂q, including the derivative of each η_j (H_22⁻¹ B_2)."""
    xt1, xt2 = _fd_case(seed, angle)
    rule = LineRule.of(6, (30, 40), 1.0)
    base = line(xt1, xt2, rule, l2=2.6)
    assert (base.status == STATUS_ACTIVE).sum() >= 3 and (base.weight[base.held] == 1.0).all()
    q = np.concatenate([xt1, xt2])
    h = 1e-6
    Q = np.repeat(q[None], 48, axis=0)
    for i in range(24):
        Q[2 * i, i] += h
        Q[2 * i + 1, i] -= h
    pert = evaluate_line_pairs(Q[:, :12], 2.0, Q[:, 12:], 2.6, R, R, rule, law=LAW_LINEAR,
                               params=[EPS], eta0=np.repeat(base.eta, 48, axis=0))
    assert (pert.status == base.status).all()
    grad = (pert.potential[0::2] - pert.potential[1::2]) / (2 * h)
    r = base.residual[0]
    assert np.abs(grad - r).max() < 1e-6 * np.abs(r).max()
    full = np.zeros((48, 24))
    full[pert.active] = pert.residual
    K_fd = (full[0::2] - full[1::2]).T / (2 * h)
    K = base.tangent[0]
    assert np.abs(K_fd - K).max() < 1e-6 * np.abs(K).max()
    np.testing.assert_allclose(K, K.T, atol=1e-12 * np.abs(K).max())


def test_history_normal_keeps_pushing_back_a_wire_pushed_through():
    """Wire 1 moved from above wire 2 to 0.2 R below it: with the Gauss points' history
    normals (pointing up) ḡ = −d − R1 − R2 and the load pushes wire 1 up again; without
    history it would push it further down."""
    xt2 = straight([-1.5, 0, 0], [1.5, 0, 0])
    xt1 = straight([-1, 0, -0.2 * R], [1, 0, -0.2 * R])
    rule = LineRule.of(4, (10, 20), 1.0)
    up = np.tile([0.0, 0.0, 1.0], (1, 4, 1))
    held = line(xt1, xt2, rule, l2=3.0, n_prev=up, use_history=True)
    np.testing.assert_allclose(held.gap, -0.2 * R - 2 * R, rtol=1e-12)
    r = held.residual[0]
    assert -(r[2] + r[8]) == pytest.approx(EPS * 2.2 * R)
    free = line(xt1, xt2, rule, l2=3.0)
    assert -(free.residual[0][2] + free.residual[0][8]) < 0


def test_points_past_element_2_belong_to_its_neighbour():
    """Element 2 covers only x ∈ [−1, 0): the Gauss points of element 1 beyond it project
    outside and carry nothing; those over it carry the load."""
    xt1 = straight([-1, 0, 2 * R - 0.01], [1, 0, 2 * R - 0.01])
    xt2 = straight([-1, 0, 0], [0, 0, 0])
    out = line(xt1, xt2, LineRule.of(6, (10, 20), 1.0), l2=1.0)
    over = LineRule.of(6, (10, 20), 1.0).xi < 0
    assert (out.status[0, over] == STATUS_ACTIVE).all()
    assert (out.status[0, ~over] == STATUS_OUTSIDE).all()


def test_blending_weights():
    """w_l = 1 up to α1, ½ halfway, 0 from α2; point contact gets 1 − w_l."""
    rule = LineRule.of(2, (10, 20), 1.0)
    cos = np.cos(np.radians([0, 5, 10, 15, 20, 60]))
    np.testing.assert_allclose(rule.point_weight(cos), [0, 0, 0, 0.5, 1, 1], atol=1e-12)
    w = rule.point_weight(np.cos(np.radians([12.5, 17.5])))
    np.testing.assert_allclose(w, [0.5 - 0.5 * math.cos(math.pi / 4),
                                   0.5 + 0.5 * math.cos(math.pi / 4)], atol=1e-12)



def _unit_tangents(xt, l_e, s):
    from tests.contact.test_pairs import hermite
    t = np.array([hermite(xt, l_e, x)[1] for x in s])
    return t / np.linalg.norm(t, axis=1)[:, None]


@pytest.mark.parametrize("bend", [0.02, 0.1, 0.3, 0.8])
def test_the_tangent_cones_hold_every_tangent_of_their_piece(bend):
    """Each of the ``tangent_cones`` holds the tangents of its piece of the element (sampled
    at 51 points per piece), and they shrink with the piece."""
    from fdpetsc.contact._line_kernels import tangent_cones
    rng = np.random.default_rng(11)
    for _ in range(20):
        xt = curved_element(rng, np.zeros(3), rng.normal(size=3), 1.3, bend)
        for pieces in (1, 4):
            axes, rho = tangent_cones(xt, 1.3, pieces)
            for p in range(pieces):
                u = np.linspace(p / pieces, (p + 1) / pieces, 51)
                t = _unit_tangents(xt, 1.3, 2.0 * u - 1.0)
                if rho[p] < np.pi:
                    assert np.arccos(np.clip(t @ axes[p], -1, 1)).max() <= rho[p] + 1e-12
        if bend <= 0.1:
            assert tangent_cones(xt, 1.3, 4)[1].max() < tangent_cones(xt, 1.3, 1)[1][0]


def test_straight_element_cones_rule_out_tangents_exactly_from_the_shift_angle():
    from fdpetsc.contact._line_kernels import far_from_cones, tangent_cones
    alpha2 = math.radians(30.0)
    axes, rho = tangent_cones(straight([0, 0, 0], [1, 0, 0]), 1.0, 4)
    assert np.allclose(rho, 0.0, atol=1e-7)
    for angle, far in ((29.9, False), (30.1, True), (150.1, False), (149.9, True), (90, True)):
        a = math.radians(angle)
        t = np.array([math.cos(a), math.sin(a), 0.0]) * 2.5  # the length does not matter
        assert far_from_cones(t, axes, rho, alpha2) == far


@pytest.mark.parametrize("bend,at_least", [(0.02, 0.6), (0.1, 0.3), (0.3, 0.0)])
def test_gauss_points_skipped_would_carry_no_weight(bend, at_least):
    """The Gauss points ``line_states_kernel`` skips (FAR_ANGLE, ḡ = +∞, not held) are
    points whose tangent is at least α2 from every sampled tangent of element 2, and that
    projected one by one without the cones get w_l = 0; the others get the state of that
    projection. Crossings at 0–90°: at the bend of a PED element (≈ 0.02 here) most points
    of the crossings steeper than α2 are skipped."""
    from fdpetsc.contact import _line_kernels as lk
    rng = np.random.default_rng(3)
    rule = LineRule.of(8, (20, 30), 1.0)
    c1, c2 = np.cos(rule.shift_angles)
    angles = np.linspace(0.0, 90.0, 31)
    xt1, xt2 = [], []
    for angle in angles:
        a = math.radians(angle)
        xt1.append(curved_element(rng, np.zeros(3), np.array([1.0, 0.0, 0.0]), 2.0, bend))
        xt2.append(curved_element(rng, np.array([0.0, 0.0, 0.55]),
                                  np.array([math.cos(a), math.sin(a), 0.0]), 2.0, bend))
    xt1, xt2 = np.array(xt1), np.array(xt2)
    res = evaluate_line_pairs(xt1, 2.0, xt2, 2.0, R, R, rule, law=LAW_LINEAR, params=[EPS])
    far = res.status == lk.STATUS_FAR_ANGLE
    assert not res.held[far].any() and np.isinf(res.gap[far]).all()
    no_cones = (np.zeros((1, 3)), np.full(1, np.pi))  # a cone that bounds nothing
    params = np.array([EPS])
    s = np.linspace(-1.0, 1.0, 201)
    for i in range(angles.size):
        t2 = _unit_tangents(xt2[i], 2.0, s)
        for j, xi in enumerate(rule.xi):
            out = np.empty(17)
            lk._gauss_point_state(xt1[i], 2.0, xt2[i], 2.0, xi, R, R, np.zeros(3), False,
                                  np.nan, LAW_LINEAR, params, np.nan, False, c1, c2,
                                  *no_cones, np.empty((10, 4)), out)
            assert out[5] != lk.STATUS_FAR_ANGLE
            if far[i, j]:
                t1 = _unit_tangents(xt1[i], 2.0, [xi])[0]
                assert np.arccos(np.clip(np.abs(t2 @ t1), 0, 1)).min() >= rule.shift_angles[1]
                assert out[6] == 0.0
            else:
                assert out[5] == res.status[i, j] and out[6] == res.weight[i, j]
                assert out[0] == res.gap[i, j] and out[1] == res.eta[i, j]
    steep = angles >= 35.0
    assert far[steep].mean() >= at_least
    assert not far[angles <= 25.0].any() or bend > 0.1
    assert res.weight.max() > 0.0  # some points carry line contact
