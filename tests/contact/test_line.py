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
