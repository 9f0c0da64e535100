"""Narrow phase: projection, gap, penalty force, residual and consistent tangent."""
import numpy as np
import pytest
from scipy.optimize import minimize

from fdpetsc.contact.pairs import (
    STATUS_ACTIVE,
    STATUS_DEGENERATE,
    STATUS_INACTIVE,
    STATUS_OUTSIDE,
    earlier_gaps,
    evaluate_element_pairs,
    evaluate_pairs,
)


def hermite(xt, l_e, xi):
    """r(ξ), r,ξ, r,ξξ written out from docs/architecture.md (independent of the kernels)."""
    xa, ta, xb, tb = xt[0:3], xt[3:6], xt[6:9], xt[9:12]
    h = 0.5 * l_e
    N = [(2 - 3 * xi + xi**3) / 4, h * (1 - xi - xi**2 + xi**3) / 4,
         (2 + 3 * xi - xi**3) / 4, h * (-1 - xi + xi**2 + xi**3) / 4]
    dN = [(-3 + 3 * xi**2) / 4, h * (-1 - 2 * xi + 3 * xi**2) / 4,
          (3 - 3 * xi**2) / 4, h * (-1 + 2 * xi + 3 * xi**2) / 4]
    ddN = [6 * xi / 4, h * (-2 + 6 * xi) / 4, -6 * xi / 4, h * (2 + 6 * xi) / 4]
    r, dr, ddr = (w[0] * xa + w[1] * ta + w[2] * xb + w[3] * tb for w in (N, dN, ddN))
    return r, dr, ddr


def curved_element(rng, centre, direction, l_e=2.0, bend=0.3):
    """Element of length ≈ l_e along ``direction`` with randomly bent end tangents."""
    d = direction / np.linalg.norm(direction)
    xa = centre - 0.5 * l_e * d + bend * rng.normal(size=3) * 0.2
    xb = centre + 0.5 * l_e * d + bend * rng.normal(size=3) * 0.2
    ta = d + bend * rng.normal(size=3)
    tb = d + bend * rng.normal(size=3)
    return np.concatenate([xa, ta / np.linalg.norm(ta), xb, tb / np.linalg.norm(tb)])


def crossing_pair(rng, xi_s, eta_s, dist, l_e=2.0, bend=0.3):
    """Two curved elements whose distance is stationary at (ξ*, η*) with |Δr| = dist.

    Beam 2 is translated so that r2(η*) = r1(ξ*) − dist n with n ⊥ r1,ξ(ξ*), r2,η(η*).
    """
    xt1 = curved_element(rng, np.zeros(3), np.array([1.0, 0.2, 0.0]), l_e, bend)
    xt2 = curved_element(rng, np.zeros(3), np.array([-0.3, 1.0, 0.1]), l_e, bend)
    p1, t1, _ = hermite(xt1, l_e, xi_s)
    p2, t2, _ = hermite(xt2, l_e, eta_s)
    n = np.cross(t1, t2)
    n /= np.linalg.norm(n)
    shift = p1 - dist * n - p2
    xt2[0:3] += shift
    xt2[6:9] += shift
    return xt1, xt2, n


def test_projection_matches_scipy_minimisation():
    rng = np.random.default_rng(1)
    l_e = 2.0
    cases = []
    for _ in range(12):
        xi_s, eta_s = rng.uniform(-0.9, 0.9, 2)
        cases.append(crossing_pair(rng, xi_s, eta_s, rng.uniform(0.05, 0.6), l_e)[:2])
    xt1 = np.array([c[0] for c in cases])
    xt2 = np.array([c[1] for c in cases])
    out = evaluate_pairs(xt1, l_e, xt2, l_e, 0.1, 0.1, eps=1.0)
    for k in range(len(cases)):
        def f(p):
            r1, a1, b1 = hermite(xt1[k], l_e, p[0])
            r2, a2, b2 = hermite(xt2[k], l_e, p[1])
            dr = r1 - r2
            return 0.5 * dr @ dr

        def grad(p):
            r1, a1, b1 = hermite(xt1[k], l_e, p[0])
            r2, a2, b2 = hermite(xt2[k], l_e, p[1])
            dr = r1 - r2
            return np.array([dr @ a1, -dr @ a2])

        def hess(p):
            r1, a1, b1 = hermite(xt1[k], l_e, p[0])
            r2, a2, b2 = hermite(xt2[k], l_e, p[1])
            dr = r1 - r2
            return np.array([[a1 @ a1 + dr @ b1, -a1 @ a2], [-a1 @ a2, a2 @ a2 - dr @ b2]])

        # brute-force global search on a grid, then scipy's trust-region polish
        g = np.linspace(-1, 1, 81)
        r1g = hermite(xt1[k], l_e, g[:, None])[0]
        r2g = hermite(xt2[k], l_e, g[:, None])[0]
        vals = ((r1g[:, None, :] - r2g[None, :, :]) ** 2).sum(axis=2)
        i, j = np.unravel_index(np.argmin(vals), vals.shape)
        ref = minimize(f, [g[i], g[j]], jac=grad, hess=hess, method="trust-exact",
                       options={"gtol": 1e-15}).x
        assert out.status[k] in (STATUS_ACTIVE, STATUS_INACTIVE)
        assert abs(out.xi[k] - ref[0]) < 1e-9 and abs(out.eta[k] - ref[1]) < 1e-9
        dist = np.sqrt(2 * f(ref))
        assert abs(out.gap[k] - (dist - 0.2)) < 1e-12


def test_projection_descends_where_curvature_makes_the_hessian_indefinite():
    """Strongly bent elements 0.05 apart: at the chords' closest points the Hessian of ½|Δr|²
    is indefinite (the Newton step would climb), but the pair has a minimum. The projection
    takes Gauss–Newton steps there and finds it (pure Newton stopped: DEGENERATE)."""
    rng = np.random.default_rng(2363)  # found by searching seeds for this situation
    xi_s, eta_s = rng.uniform(-0.8, 0.8, 2)
    xt1, xt2, _ = crossing_pair(rng, xi_s, eta_s, 0.05, bend=1.0)

    def hessian(xi, eta):
        r1, r1x, r1xx = hermite(xt1, 2.0, xi)
        r2, r2x, r2xx = hermite(xt2, 2.0, eta)
        dr = r1 - r2
        return np.array([[r1x @ r1x + dr @ r1xx, -(r1x @ r2x)],
                         [-(r1x @ r2x), r2x @ r2x - dr @ r2xx]])

    from fdpetsc.contact._kernels import chord_start
    assert np.linalg.eigvalsh(hessian(*chord_start(xt1, xt2)))[0] < 0
    assert np.linalg.eigvalsh(hessian(xi_s, eta_s))[0] > 0
    out = evaluate_pairs(xt1[None], 2.0, xt2[None], 2.0, 0.02, 0.02, eps=1.0)
    assert out.status[0] == STATUS_INACTIVE  # converged, gap 0.05 − 0.04 > 0
    assert out.xi[0] == pytest.approx(xi_s, abs=1e-9)
    assert out.eta[0] == pytest.approx(eta_s, abs=1e-9)
    assert out.gap[0] == pytest.approx(0.01, abs=1e-12)


def test_right_angle_crossing_force_is_eps_delta():
    l_e, R1, R2, eps, delta = 2.0, 0.25, 0.35, 1.0e3, 0.013
    xt1 = np.array([-1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0.0])
    z = R1 + R2 - delta
    xt2 = np.array([0.3, -1, z, 0, 1, 0, 0.3, 1, z, 0, 1, 0.0])
    out = evaluate_pairs(xt1[None], l_e, xt2[None], l_e, R1, R2, eps=eps)
    assert out.status[0] == STATUS_ACTIVE
    assert out.force[0] == pytest.approx(eps * delta, rel=1e-12)
    assert out.gap[0] == pytest.approx(-delta, rel=1e-12)
    np.testing.assert_allclose(out.normal[0], [0, 0, -1], atol=1e-15)
    np.testing.assert_allclose([out.xi[0], out.eta[0]], [0.3, 0.0], atol=1e-14)
    # the force on beam 1 (−r_c over its position blocks, N1 + N3 = 1) is f n, away from 2
    r = out.residual[0]
    np.testing.assert_allclose(-(r[0:3] + r[6:9]), eps * delta * np.array([0, 0, -1]),
                               atol=1e-10)
    np.testing.assert_allclose(-(r[12:15] + r[18:21]), eps * delta * np.array([0, 0, 1]),
                               atol=1e-10)
    # separated by more than R1 + R2: inactive, no force
    xt2[[2, 8]] = R1 + R2 + delta
    out = evaluate_pairs(xt1[None], l_e, xt2[None], l_e, R1, R2, eps=eps)
    assert out.status[0] == STATUS_INACTIVE and out.force[0] == 0.0
    assert out.active.size == 0 and out.residual.shape == (0, 24)


FD_CASES = [(0, 0.1, -0.3, False), (1, 0.95, 0.2, False), (2, -0.95, 0.95, False),
            (3, 0.4, -0.95, True), (4, -0.95, 0.6, True), (5, 0.3, 0.5, True)]


@pytest.mark.parametrize("seed,xi_s,eta_s,flip", FD_CASES)
def test_residual_and_tangent_by_finite_differences(seed, xi_s, eta_s, flip):
    rng = np.random.default_rng(seed)
    l_e, R, eps = 2.0, 0.3, 50.0
    xt1, xt2, n = crossing_pair(rng, xi_s, eta_s, 0.5, l_e)
    q = np.concatenate([xt1, xt2])
    # flipping the history normal gives s = −1 and ḡ = −d − R1 − R2
    n_prev = -n if flip else n
    # warm start at the constructed stationary point: curved pairs may have another one
    base = evaluate_pairs(xt1[None], l_e, xt2[None], l_e, R, R, eps=eps,
                          n_prev=n_prev[None], use_history=True, xi0=[xi_s], eta0=[eta_s])
    assert base.status[0] == STATUS_ACTIVE
    assert base.sign[0] == (-1.0 if flip else 1.0)
    assert abs(base.xi[0] - xi_s) < 1e-9 and abs(base.eta[0] - eta_s) < 1e-9
    h = 1e-6
    Q = np.repeat(q[None], 48, axis=0)
    for i in range(24):
        Q[2 * i, i] += h
        Q[2 * i + 1, i] -= h
    pert = evaluate_pairs(Q[:, :12], l_e, Q[:, 12:], l_e, R, R, eps=eps,
                          n_prev=np.repeat(n_prev[None], 48, axis=0), use_history=True,
                          xi0=np.full(48, base.xi[0]), eta0=np.full(48, base.eta[0]))
    assert (pert.status == STATUS_ACTIVE).all()
    grad_fd = (pert.potential[0::2] - pert.potential[1::2]) / (2 * h)
    res = base.residual[0]
    assert np.abs(grad_fd - res).max() < 1e-6 * np.abs(res).max()
    K_fd = (pert.residual[0::2] - pert.residual[1::2]).T / (2 * h)
    K = base.tangent[0]
    assert np.abs(K_fd - K).max() < 1e-6 * np.abs(K).max()
    np.testing.assert_allclose(K, K.T, atol=1e-12 * np.abs(K).max())


def test_history_normal_pushes_crossed_beams_back():
    l_e, R, eps = 2.0, 0.5, 100.0
    xt1 = np.array([-1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0.0])

    def beam2(z):
        return np.array([0.2, -1, z, 0, 1, 0, 0.2, 1, z, 0, 1, 0.0])

    before = evaluate_pairs(xt1[None], l_e, beam2(1.1)[None], l_e, R, R, eps=eps)
    n_prev = before.normal_next  # beam 1 below beam 2: n = −e_z
    np.testing.assert_allclose(n_prev[0], [0, 0, -1], atol=1e-14)
    # beam 2 moved through beam 1 to z = −1.2: |Δr| = 1.2 > R1 + R2
    crossed = beam2(-1.2)[None]
    plain = evaluate_pairs(xt1[None], l_e, crossed, l_e, R, R, eps=eps)
    assert plain.gap[0] == pytest.approx(0.2) and plain.status[0] == STATUS_INACTIVE
    assert plain.force[0] == 0.0 and plain.active.size == 0
    hist = evaluate_pairs(xt1[None], l_e, crossed, l_e, R, R, eps=eps, n_prev=n_prev,
                          has_prev=[True], use_history=True)
    assert hist.status[0] == STATUS_ACTIVE and hist.sign[0] == -1.0
    assert hist.gap[0] == pytest.approx(-2.2) and hist.gap[0] < -2 * R
    assert hist.force[0] == pytest.approx(eps * 2.2)
    r = hist.residual[0]
    f1 = -(r[0:3] + r[6:9])  # contact force on beam 1: down, to where it came from
    f2 = -(r[12:15] + r[18:21])  # on beam 2: up, back above beam 1
    np.testing.assert_allclose(f1, [0, 0, -eps * 2.2], atol=1e-9)
    np.testing.assert_allclose(f2, [0, 0, eps * 2.2], atol=1e-9)
    # the oriented normal keeps the original side for the next step
    np.testing.assert_allclose(hist.normal_next[0], n_prev[0], atol=1e-14)
    # has_prev false: the stored normal is ignored
    off = evaluate_pairs(xt1[None], l_e, crossed, l_e, R, R, eps=eps, n_prev=n_prev,
                         has_prev=[False], use_history=True)
    assert off.status[0] == STATUS_INACTIVE


@pytest.mark.parametrize("angle", [0.0, 1e-5])
def test_near_parallel_is_degenerate_and_finite(angle):
    l_e = 2.0
    t = np.array([np.cos(angle), np.sin(angle), 0.0])
    xt1 = np.array([-1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0.0])
    xt2 = np.concatenate([-t + [0, 0, 0.4], t, t + [0, 0, 0.4], t])
    out = evaluate_pairs(xt1[None], l_e, xt2[None], l_e, 0.25, 0.25, eps=10.0)
    assert out.status[0] == STATUS_DEGENERATE
    for a in out:
        assert np.isfinite(a).all()
    assert out.active.size == 0 and out.force[0] == 0.0 and out.potential[0] == 0.0


def _node_wire():
    """Two C¹ elements (e, e+1) of a curved wire sharing the node x_n with tangent t_n."""
    x0, xn, x2 = np.array([-2.0, 0, 0]), np.zeros(3), np.array([1.9, 0.3, 0.1])
    tn = np.array([1.0, 0.1, -0.05])
    tn /= np.linalg.norm(tn)
    t0 = np.array([1.0, -0.2, 0.1])
    t2 = np.array([1.0, 0.3, 0.2])
    t0 /= np.linalg.norm(t0)
    t2 /= np.linalg.norm(t2)
    return np.concatenate([x0, t0, xn, tn]), np.concatenate([xn, tn, x2, t2]), xn, tn


@pytest.mark.parametrize("offset", [0.0, 1e-13, -1e-13, 3e-12])
def test_crossing_at_shared_node_is_claimed_once(offset):
    l_e = 2.0
    ea, eb, xn, tn = _node_wire()
    # crossing beam through a point above the node, perpendicular to the wire there
    u = np.cross(tn, [0.3, 0.2, 1.0])
    u /= np.linalg.norm(u)
    nrm = np.cross(tn, u)
    centre = xn + offset * tn - 0.35 * nrm
    xc = np.concatenate([centre - u, u, centre + u, u])
    xt1 = np.array([ea, eb, xc, xc])
    xt2 = np.array([xc, xc, ea, eb])
    out = evaluate_pairs(xt1, l_e, xt2, l_e, 0.2, 0.2, eps=1.0)
    # (wire e, crosser), (wire e+1, crosser), and the same with the wire as beam 2
    assert (out.status[:2] == STATUS_ACTIVE).sum() == 1
    assert (out.status[2:] == STATUS_ACTIVE).sum() == 1
    assert set(out.status) <= {STATUS_ACTIVE, STATUS_OUTSIDE}
    # the element starting at the node claims it
    assert out.status[1] == STATUS_ACTIVE and out.status[3] == STATUS_ACTIVE
    assert abs(out.xi[1] + 1) < 1e-9 and abs(out.xi[0] - 1) < 1e-9


def _straight_wire_and_crosser(past_node):
    """Elements (e, e+1) of a straight wire along x with their node at the origin, and a
    crosser 0.35 above the wire at x = ``past_node`` (inside e+1), perpendicular to it."""
    t = np.array([1.0, 0, 0])
    ea = np.concatenate([[-2.0, 0, 0], t, [0.0, 0, 0], t])
    eb = np.concatenate([[0.0, 0, 0], t, [2.0, 0, 0], t])
    u = np.array([0, 1.0, 0])
    centre = np.array([past_node, 0, 0.35])
    return ea, eb, np.concatenate([centre - u, u, centre + u, u])


def _handing(*xts):
    """Keyword arguments of ``evaluate_element_pairs`` for elements ``xts``: a wire of two
    elements (0, 1), then single-element wires; l_e = 2, R = 0.2, linear law ε_p = 1."""
    xt = np.array(xts)
    n = len(xt)
    first, last = np.ones(n, bool), np.ones(n, bool)
    first[1] = last[0] = False
    return dict(xt_of=lambda e: xt[e], l_e=np.full(n, 2.0), radius=np.full(n, 0.2),
                first=first, last=last, wire=np.array([0] + list(range(n - 1))),
                params=[1.0])


def test_point_just_past_an_element_is_handed_to_the_neighbour():
    """A converged CPP just past an element's end node belongs to the next element: the pair
    across the node finds it outside (``near``) and hands it to its neighbour, where it is
    counted once (by the neighbour's own row when that found it too); never past a wire's
    end, and not without the neighbouring pair among the rows."""
    ea, eb, xc = _straight_wire_and_crosser(0.1)  # ξ = 1.1 on e, −0.9 on e+1
    alone = evaluate_pairs(ea[None], 2.0, xc[None], 2.0, 0.2, 0.2, eps=1.0)
    assert alone.status[0] == STATUS_OUTSIDE and alone.near[0]
    assert alone.xi[0] == pytest.approx(1.1) and alone.force[0] == 0.0
    both = evaluate_element_pairs([[0, 2], [1, 2]], **_handing(ea, eb, xc))
    assert list(both.result.status) == [STATUS_OUTSIDE, STATUS_ACTIVE]  # e+1's own point
    assert both.geometry.tolist() == [[0, 2], [1, 2]]
    assert both.own[0, 0] == pytest.approx(1.1)  # the history start stays the row's own
    lone = evaluate_element_pairs([[0, 2]], **_handing(ea, eb, xc))  # e+1 not a row
    assert lone.result.status[0] == STATUS_OUTSIDE and lone.result.active.size == 0
    ea, eb, xc = _straight_wire_and_crosser(2.1)  # ξ = 1.1 on e+1, past the wire's end
    end = evaluate_element_pairs([[0, 2], [1, 2]], **_handing(ea, eb, xc))
    assert end.result.active.size == 0
    ea, eb, xc = _straight_wire_and_crosser(-0.1)  # ξ = −1.1 on e+1: handed back to e
    back = evaluate_element_pairs([[0, 2], [1, 2]], **_handing(ea, eb, xc))
    assert list(back.result.status) == [STATUS_ACTIVE, STATUS_OUTSIDE]


def test_earlier_gap_follows_a_point_across_a_node():
    """The crosser 0.35 above the wire at x = −0.1 (on e), then 0.3 above: at x = −0.05 the
    point's earlier gap is its row's, 0.35 − 0.4; at x = 0.1 (on e+1) the point changed
    rows, and its earlier gap is still e's; moved to x = 1.5 instead, farther than
    R1 + R2 = 0.4 on both wires, it is a new point (+inf)."""
    rows = np.array([[0, 2], [1, 2]])

    def state(x, z):
        ea, eb, xc = _straight_wire_and_crosser(x)
        xc[[2, 8]] = z
        kw = _handing(ea, eb, xc)
        return evaluate_element_pairs(rows, **kw), kw

    earlier, kw = state(-0.1, 0.35)
    assert list(earlier.result.status) == [STATUS_ACTIVE, STATUS_OUTSIDE]
    for x, row, expected in ((-0.05, 0, 0.35 - 0.4), (0.1, 1, 0.35 - 0.4), (1.5, 1, np.inf)):
        later, _ = state(x, 0.3)
        assert later.result.status[row] == STATUS_ACTIVE
        assert later.result.status[1 - row] == STATUS_OUTSIDE
        before, after = earlier_gaps(earlier, later, kw["l_e"], kw["radius"], kw["wire"])
        assert after[1 - row] == np.inf  # no point later
        assert before[row] == pytest.approx(expected, abs=1e-12)
        assert after[row] == pytest.approx(0.3 - 0.4, abs=1e-12)


def _double_well_crosser():
    """A straight wire along x (elements [−2, 0], [0, 2]) and a crosser r(η) = (0.5 + η, η,
    0.39 − 2η²) arched over it: the distance has two minima, at η = ±0.2646 (d = 0.364,
    ḡ = −0.036), both over the second element (x = 0.235 and 0.765), a saddle between."""
    t = np.array([1.0, 0, 0])
    ea = np.concatenate([[-2.0, 0, 0], t, [0.0, 0, 0], t])
    eb = np.concatenate([[0.0, 0, 0], t, [2.0, 0, 0], t])
    r = lambda s: np.array([0.5 + s, s, 0.39 - 2 * s * s])  # noqa: E731
    dr = lambda s: np.array([1.0, 1.0, -4 * s])  # noqa: E731  (l_e / 2 = 1)
    xc = np.concatenate([r(-1.0), dr(-1.0), r(1.0), dr(1.0)])
    return ea, eb, xc


def test_second_minimum_across_a_node_is_handed_to_the_neighbour():
    """Two minima on one element pair: its own projection holds one, the pair across the
    node finds the other outside its element. Handed over, the neighbour's cubic gives it
    (gap, residual of a direct projection there) and both count; handed the minimum the
    neighbour holds already, or one within R1 + R2 of it on both wires, it counts once."""
    ea, eb, xc = _double_well_crosser()
    s = np.sqrt(0.56 / 8)
    minima = [evaluate_pairs(eb[None], 2.0, xc[None], 2.0, 0.2, 0.2, eps=1.0,
                             xi0=[0.5 + sg * s - 1.0], eta0=[sg * s]) for sg in (-1, 1)]
    for m in minima:
        assert m.status[0] == STATUS_ACTIVE
        assert m.gap[0] == pytest.approx(np.sqrt(0.56 / 8 + 0.25**2) - 0.4, abs=1e-9)
    kw = _handing(ea, eb, xc)
    # row 0 (e) converges to the minimum at η = +s, outside e; row 1 (e+1) holds −s
    start = np.array([[1.5 + s, s], [-0.5 - s, -s]])
    two = evaluate_element_pairs([[0, 2], [1, 2]], start=start, **kw)
    assert list(two.result.status) == [STATUS_ACTIVE, STATUS_ACTIVE]
    assert two.geometry.tolist() == [[1, 2], [1, 2]]
    assert two.result.eta[0] == pytest.approx(s) and two.result.eta[1] == pytest.approx(-s)
    assert two.own[0, 0] == pytest.approx(1.5 + s)
    np.testing.assert_allclose(two.result.residual, [minima[1].residual[0],
                                                     minima[0].residual[0]], atol=1e-12)
    # both rows at the minimum −s: one point
    one = evaluate_element_pairs([[0, 2], [1, 2]], start=np.array([[1.5 - s, -s], start[1]]),
                                 **kw)
    assert list(one.result.status) == [STATUS_OUTSIDE, STATUS_ACTIVE]
    # the minima 0.53 apart on the wire, 0.75 on the crosser: with R = 0.4 (R1 + R2 = 0.8)
    # the wires' cross-sections around them overlap, one contact
    kw["radius"] = np.full(3, 0.4)
    thick = evaluate_element_pairs([[0, 2], [1, 2]], start=start, **kw)
    assert list(thick.result.status) == [STATUS_OUTSIDE, STATUS_ACTIVE]


def test_crossing_past_a_bent_node_is_the_neighbours_own():
    """Past a node the cubic extrapolates C¹, not C²: where the next element bends, the
    extrapolated crossing lies 0.135 (> SAME_POINT_TOL l_e = 0.1) off the true one. Handed
    over, the row's projection lands on the neighbour's own point: counted once, with the
    neighbour's gap (the PED at λ = 0.147: held extrapolated, counted twice)."""
    t = np.array([1.0, 0, 0])
    ea = np.concatenate([[-2.0, 0, 0], t, [0.0, 0, 0], t])
    tb = np.array([1.0, 1.4, 0]) / np.hypot(1.0, 1.4)
    eb = np.concatenate([[0.0, 0, 0], t, [2.0, 1.4, 0], tb])  # bends away from ea's line
    u = np.array([np.cos(np.radians(30)), np.sin(np.radians(30)), 0])
    centre = np.array([0.24, 0, 0.39])
    xc = np.concatenate([centre - u, u, centre + u, u])
    exact = evaluate_pairs(eb[None], 2.0, xc[None], 2.0, 0.2, 0.2, eps=1.0)
    extrapolated = evaluate_pairs(ea[None], 2.0, xc[None], 2.0, 0.2, 0.2, eps=1.0)
    assert exact.status[0] == STATUS_ACTIVE and extrapolated.near[0]
    assert np.linalg.norm(extrapolated.point2[0] - exact.point2[0]) > 0.1
    out = evaluate_element_pairs([[0, 2], [1, 2]], **_handing(ea, eb, xc))
    assert list(out.result.status) == [STATUS_OUTSIDE, STATUS_ACTIVE]
    assert out.result.gap[1] == pytest.approx(exact.gap[0], abs=1e-12)


def test_last_element_of_wire_is_closed():
    l_e = 2.0
    xt1 = np.array([-1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0.0])
    xt2 = np.array([1.0, -1, 0.3, 0, 1, 0, 1.0, 1, 0.3, 0, 1, 0.0])  # crosses at ξ = 1
    open_ = evaluate_pairs(xt1[None], l_e, xt2[None], l_e, 0.2, 0.2, eps=1.0)
    closed = evaluate_pairs(xt1[None], l_e, xt2[None], l_e, 0.2, 0.2, eps=1.0,
                            closed1=True)
    assert open_.status[0] == STATUS_OUTSIDE and closed.status[0] == STATUS_ACTIVE
    assert closed.force[0] == pytest.approx(0.1)


def test_linear_quadratic_law_values():
    """Force −Φ' = ε g0/2 (1 − g/g0)² on [0, g0), ε (g0/2 − g) below 0: C¹ at 0, zero at g0."""
    from fdpetsc.contact._kernels import LAW_LINEAR_QUADRATIC, penalty_law

    eps, g0 = 40.0, 0.2
    p = np.array([eps, g0])
    force = lambda g: -penalty_law(LAW_LINEAR_QUADRATIC, p, g)[1]
    assert force(g0) == 0.0 and force(0.3) == 0.0
    assert force(g0 / 2) == pytest.approx(eps * g0 / 8)
    assert force(0.0) == pytest.approx(eps * g0 / 2)
    assert force(-0.1) == pytest.approx(eps * (g0 / 2 + 0.1))
    h = 1e-7  # slope continuous at 0 and at g0; potential continuous at 0
    for g in (0.0, g0):
        slope_lo = (force(g) - force(g - h)) / h
        slope_hi = (force(g + h) - force(g)) / h
        assert slope_lo == pytest.approx(slope_hi, abs=1e-4 * eps)
    phi = lambda g: penalty_law(LAW_LINEAR_QUADRATIC, p, g)[0]
    assert phi(-1e-12) == pytest.approx(phi(1e-12), abs=1e-9)  # |Φ′| · 2e-12 apart


@pytest.mark.parametrize("dist", [0.7, 0.5])  # ḡ = +0.1 (regularized zone) and −0.1
def test_linear_quadratic_law_by_finite_differences(dist):
    from fdpetsc.contact.pairs import LAW_LINEAR_QUADRATIC

    rng = np.random.default_rng(7)
    l_e, R, params = 2.0, 0.3, [50.0, 0.25]
    xt1, xt2, n = crossing_pair(rng, 0.2, -0.4, dist, l_e)
    q = np.concatenate([xt1, xt2])
    kw = dict(law=LAW_LINEAR_QUADRATIC, params=params)
    base = evaluate_pairs(xt1[None], l_e, xt2[None], l_e, R, R, xi0=[0.2], eta0=[-0.4], **kw)
    assert base.status[0] == STATUS_ACTIVE
    assert base.gap[0] == pytest.approx(dist - 2 * R)
    h = 1e-6
    Q = np.repeat(q[None], 48, axis=0)
    for i in range(24):
        Q[2 * i, i] += h
        Q[2 * i + 1, i] -= h
    pert = evaluate_pairs(Q[:, :12], l_e, Q[:, 12:], l_e, R, R, xi0=np.full(48, base.xi[0]),
                          eta0=np.full(48, base.eta[0]), **kw)
    grad_fd = (pert.potential[0::2] - pert.potential[1::2]) / (2 * h)
    res = base.residual[0]
    assert np.abs(grad_fd - res).max() < 1e-6 * np.abs(res).max()
    K_fd = (pert.residual[0::2] - pert.residual[1::2]).T / (2 * h)
    assert np.abs(K_fd - base.tangent[0]).max() < 1e-6 * np.abs(base.tangent[0]).max()


def test_projection_prefers_a_minimum_inside_the_elements():
    """The double-well crosser shifted by −0.5 along the wire: over element e+1 (x ∈ [0, 2])
    one minimum lies inside it (ξ = −0.735), the other before it (ξ = −1.265). Warm-started
    at the outside one, the projection goes on to the other starts and returns the inside
    minimum; shifted by −1.2 (both outside), it returns the warm start's point, outside."""
    _, eb, xc = _double_well_crosser()
    s = np.sqrt(0.56 / 8)
    for shift, xi_in in ((-0.5, -0.735), (-1.2, None)):
        shifted = xc.copy()
        shifted[[0, 6]] += shift
        warm = 0.5 - s + shift - 1.0  # ξ on e+1 of the minimum at η = −s
        out = evaluate_pairs(eb[None], 2.0, shifted[None], 2.0, 0.2, 0.2, eps=1.0,
                             xi0=[warm], eta0=[-s])
        if xi_in is None:
            assert out.status[0] == STATUS_OUTSIDE and out.xi[0] == pytest.approx(warm)
        else:
            assert out.status[0] == STATUS_ACTIVE
            assert out.xi[0] == pytest.approx(0.5 + s + shift - 1.0)
            assert out.eta[0] == pytest.approx(s)


def test_history_normal_taken_elsewhere_does_not_cross_separated_wires():
    """Beam 2 moved to 0.2 below beam 1, |Δr| = 1.2 > R1 + R2 = 1: with the history normal
    taken at this closest point (ξ, η) = (0.2, 0) it has passed through (s = −1, the test
    above); taken 0.6 away along beam 1 (beyond HISTORY_REACH = 0.5), the opposite normal
    belongs to another point of the pair and the wires are apart (s = +1, ḡ = 0.2)."""
    l_e, R, eps = 2.0, 0.5, 100.0
    xt1 = np.array([-1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0.0])
    crossed = np.array([0.2, -1, -1.2, 0, 1, 0, 0.2, 1, -1.2, 0, 1, 0.0])
    n_prev = np.array([[0.0, 0.0, -1.0]])
    kw = dict(eps=eps, n_prev=n_prev, has_prev=[True], use_history=True)
    here = evaluate_pairs(xt1[None], l_e, crossed[None], l_e, R, R,
                          history_point=[[0.2, 0.0]], **kw)
    assert here.sign[0] == -1.0 and here.gap[0] == pytest.approx(-2.2)
    elsewhere = evaluate_pairs(xt1[None], l_e, crossed[None], l_e, R, R,
                               history_point=[[0.8, 0.0]], **kw)
    assert elsewhere.sign[0] == 1.0 and elsewhere.gap[0] == pytest.approx(0.2)
    assert elsewhere.status[0] == STATUS_INACTIVE
    # overlapping, the normal taken elsewhere still does not apply: the gap is continuous
    # through d = R1 + R2 (−0.2 here), no jump to −(d + R1 + R2) at first touch
    near = crossed.copy()
    near[[2, 8]] = -0.8
    close = evaluate_pairs(xt1[None], l_e, near[None], l_e, R, R,
                           history_point=[[0.8, 0.0]], **kw)
    assert close.sign[0] == 1.0 and close.gap[0] == pytest.approx(-0.2)
