"""Tests of the Simo–Reissner beam element kernel against independent references:
finite differences, scipy rotations, closed-form strains of simple deformations."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from fdpetsc.beam import _jets, element
from fdpetsc.beam._hermite import CENTERLINE_DOFS

ROT = np.array([3, 4, 5, 12, 13, 14, 18, 19, 20])
RULES = element.GaussRules()
CF = np.array([7.0, 3.0, 4.0])
CM = np.array([1.5, 2.0, 2.5])


def quat_wxyz(rot):
    x, y, z, w = rot.as_quat()
    return np.array([w, x, y, z])


def rot_of(q):
    return Rotation.from_quat([q[1], q[2], q[3], q[0]])


def helix_element(s0=0.3, length=2.0, radius=8.0, pitch=3.0):
    """Helix segment with reference triads whose first director is the unit tangent."""
    c = np.hypot(radius, pitch)
    s = np.array([s0, s0 + length, s0 + 0.5 * length])  # nodes a, b, m
    th = s / c
    pos = np.stack([radius * np.cos(th), radius * np.sin(th), pitch * th], axis=1)
    tan = np.stack([-radius * np.sin(th), radius * np.cos(th), np.full(3, pitch)], axis=1) / c
    nor = np.stack([-np.cos(th), -np.sin(th), np.zeros(3)], axis=1)
    qn = np.array([quat_wxyz(Rotation.from_matrix(np.stack([t, n, np.cross(t, n)], axis=1)))
                   for t, n in zip(tan, nor)])
    xt = np.concatenate([pos[0], tan[0], pos[1], tan[1]])
    return xt, qn, length


def straight_element(length=2.0):
    d = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    g2 = np.cross(d, [0.3, -0.2, 0.9])
    g2 /= np.linalg.norm(g2)
    q = quat_wxyz(Rotation.from_matrix(np.stack([d, g2, np.cross(d, g2)], axis=1)))
    xt = np.concatenate([np.zeros(3), d, length * d, d])
    return xt, np.array([q, q, q]), length


def deformed_state(xt_ref, qn_ref, rng, psi_scale):
    """Random perturbed centerline, base triads rotated far (some with w < 0), random ψ."""
    xt = xt_ref + 0.15 * rng.standard_normal(12)
    qn = np.empty((3, 4))
    for k in range(3):
        chi = rng.standard_normal(3)
        chi *= 2.9 / np.linalg.norm(chi)
        qn[k] = quat_wxyz(Rotation.from_rotvec(0.3 * chi) * rot_of(qn_ref[k]))
        if k != 1:
            qn[k] *= -1.0  # same triad, opposite quaternion sign
    psi = rng.standard_normal(9)
    for k in range(3):
        psi[3 * k:3 * k + 3] *= psi_scale * rng.uniform(0.3, 1.0) / np.linalg.norm(psi[3 * k:3 * k + 3])
    return xt, qn, psi


def evaluate(xt, psi, qn, le, g0, k0, rules=RULES):
    f, K = element.internal_force_and_tangent(xt[None], psi[None], qn[None], np.array([le]),
                                              g0, k0, CF, CM, rules)
    return f[0], K[0]


def pi(xt, psi, qn, le, g0, k0, rules=RULES):
    return element.energy(xt[None], psi[None], qn[None], np.array([le]), g0, k0, CF, CM, rules)[0]


def split(q):
    return q[CENTERLINE_DOFS], q[ROT]


CASES = [("helix", 0.0), ("helix", 2.5), ("helix", 1.0), ("straight", 0.0), ("straight", 2.5)]
# The default rule's points ξ = −1, 0, 1 take the nodal triads directly (and Ψ' at ξ = 0);
# Gauss 4 has no such point, Lobatto 5 both kinds.
RULE_SETS = {"default": RULES,
             "gauss4": element.GaussRules(n_force=4, kind_force="gauss", n_moment=4),
             "lobatto5": element.GaussRules(n_force=5, kind_force="lobatto", n_moment=2)}
STATES = [(g, p, r) for g, p in CASES for r in RULE_SETS]


@pytest.fixture(params=STATES, ids=[f"{g}-psi{p}-{r}" for g, p, r in STATES])
def state(request):
    geom, psi_scale, rules = request.param
    rules = RULE_SETS[rules]
    rng = np.random.default_rng(hash(request.param[:2]) % 2**32)
    xt_ref, qn_ref, le = helix_element() if geom == "helix" else straight_element()
    g0, k0 = element.reference_strains(xt_ref[None], qn_ref[None], np.array([le]), rules)
    xt, qn, psi = deformed_state(xt_ref, qn_ref, rng, psi_scale)
    return xt, psi, qn, le, g0, k0, rules


def t_matrix(p):
    """T(ψ) = I + a ψ̂ + b ψ̂² with the φ → 0 limits a = 1/2, b = 1/6."""
    phi = np.linalg.norm(p)
    hat = np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])
    if phi < 1e-6:
        a, b = 0.5 - phi**2 / 24, 1 / 6 - phi**2 / 120
    else:
        a, b = (1 - np.cos(phi)) / phi**2, (phi - np.sin(phi)) / phi**3
    return np.eye(3) + a * hat + b * hat @ hat


def rel(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)


def test_series_and_closed_forms_agree_at_the_switch():
    for fun, x in [(_jets.cos_half, 4.0), (_jets.sin_half, 4.0), (_jets.coef_a, 4.0),
                   (_jets.coef_b, 4.0)]:
        lo = np.array(fun(x * (1 - 1e-13)))
        hi = np.array(fun(x * (1 + 1e-13)))
        assert np.allclose(lo, hi, rtol=1e-12, atol=0)
    w = np.sqrt(0.9)
    assert np.allclose(_jets.log_factor(w * (1 + 1e-14)), _jets.log_factor(w * (1 - 1e-14)),
                       rtol=1e-11, atol=0)
    # b = 1/6 − x/120 + x²/5040 − …
    assert np.allclose(_jets.coef_b(0.0), (1 / 6, -1 / 120, 2 / 5040), rtol=1e-15)


def test_log_factor_limits():
    # h(w) = 2 asin(s)/s with s² = 1 − w²: h = 2 + y/3 + 3y²/20 + …, y = 1 − w²
    h0, h1, h2 = _jets.log_factor(1.0)
    assert h0 == pytest.approx(2.0, rel=1e-15)
    assert h1 == pytest.approx(-2.0 / 3.0, rel=1e-15)      # −2w·(1/3)
    assert h2 == pytest.approx(4.0 * 3.0 / 10.0 - 2.0 / 3.0, rel=1e-14)


def test_force_is_gradient_of_energy(state):
    xt, psi, qn, le, g0, k0, rules = state
    f, _ = evaluate(xt, psi, qn, le, g0, k0, rules)
    q = np.zeros(21)
    q[CENTERLINE_DOFS] = xt
    q[ROT] = psi
    h = 1e-5
    fd = np.empty(21)
    for i in range(21):
        dq = np.zeros(21)
        dq[i] = h
        fd[i] = (pi(*split(q + dq), qn, le, g0, k0, rules)
                 - pi(*split(q - dq), qn, le, g0, k0, rules)) / (2 * h)
    assert rel(f, fd) < 1e-6


def test_tangent_is_jacobian_of_force(state):
    xt, psi, qn, le, g0, k0, rules = state
    _, K = evaluate(xt, psi, qn, le, g0, k0, rules)
    q = np.zeros(21)
    q[CENTERLINE_DOFS] = xt
    q[ROT] = psi
    h = 1e-6
    fd = np.empty((21, 21))
    for i in range(21):
        dq = np.zeros(21)
        dq[i] = h
        fp, _ = evaluate(*split(q + dq), qn, le, g0, k0, rules)
        fm, _ = evaluate(*split(q - dq), qn, le, g0, k0, rules)
        fd[:, i] = (fp - fm) / (2 * h)
    assert rel(K, fd) < 1e-6
    assert np.abs(K - K.T).max() <= 1e-13 * np.abs(K).max()


def test_strains_match_scipy_rotations(state):
    """Γ and K recomputed with scipy's exp/log and the formulas of the docstring."""
    xt, psi, qn, le, g0, k0, rules = state
    gam, kap = element.strains(xt[None], psi[None], qn[None], np.array([le]), g0, k0, rules)
    lam = [Rotation.from_rotvec(psi[3 * k:3 * k + 3]) * rot_of(qn[k]) for k in range(3)]
    lam_r = lam[2]
    big_psi = [(lam_r.inv() * lam[k]).as_rotvec() for k in range(2)]

    def psi_of(xi):
        la, lb = 0.5 * xi * (xi - 1), 0.5 * xi * (xi + 1)
        return la * big_psi[0] + lb * big_psi[1], ((xi - 0.5) * big_psi[0] + (xi + 0.5) * big_psi[1]) * 2 / le

    for g, xi in enumerate(rules.xi_force):
        p, _ = psi_of(xi)
        n1 = 0.25 * (-3 + 3 * xi**2)
        n2 = 0.25 * (-1 - 2 * xi + 3 * xi**2) * le / 2
        rp = (n1 * xt[0:3] + n2 * xt[3:6] - n1 * xt[6:9]
              + 0.25 * (-1 + 2 * xi + 3 * xi**2) * le / 2 * xt[9:12]) * 2 / le
        lam_g = (lam_r * Rotation.from_rotvec(p)).as_matrix()
        assert np.allclose(gam[0, g], lam_g.T @ rp - g0[0, g], rtol=0, atol=1e-12)
    for g, xi in enumerate(rules.xi_moment):
        p, dp = psi_of(xi)
        assert np.allclose(kap[0, g], t_matrix(p).T @ dp - k0[0, g], rtol=0, atol=1e-12)


def test_reference_is_stress_free():
    xt, qn, le = helix_element()
    g0, k0 = element.reference_strains(xt[None], qn[None], np.array([le]), RULES)
    f, _ = evaluate(xt, np.zeros(9), qn, le, g0, k0)
    assert np.abs(k0).max() > 1e-3  # genuinely curved
    assert np.abs(f).max() <= 1e-12 * np.abs(CF).max()


def test_objectivity(state):
    """Rigid rotation R: x, t → R x, R t; Λ → R Λ, i.e. Λ_n → R Λ_n and ψ → R ψ
    (R exp(ψ) Λ_n = exp(Rψ) R Λ_n)."""
    xt, psi, qn, le, g0, k0, rules = state
    R = Rotation.from_rotvec([1.9, -2.2, 0.7])
    Rm = R.as_matrix()
    xt_r = (xt.reshape(4, 3) @ Rm.T).ravel()
    psi_r = (psi.reshape(3, 3) @ Rm.T).ravel()
    qn_r = np.array([quat_wxyz(R * rot_of(q)) for q in qn])
    args = (np.array([le]), g0, k0, rules)
    s = element.strains(xt[None], psi[None], qn[None], *args)
    s_r = element.strains(xt_r[None], psi_r[None], qn_r[None], *args)
    for a, b in zip(s, s_r):
        assert np.abs(a - b).max() < 1e-12
    assert pi(xt_r, psi_r, qn_r, le, g0, k0, rules) == pytest.approx(
        pi(xt, psi, qn, le, g0, k0, rules), rel=1e-12, abs=1e-14)
    f, _ = evaluate(xt, psi, qn, le, g0, k0, rules)
    f_r, _ = evaluate(xt_r, psi_r, qn_r, le, g0, k0, rules)
    scale = np.abs(f).max() + 1e-30
    assert np.abs(f_r.reshape(7, 3) - f.reshape(7, 3) @ Rm.T).max() < 1e-11 * scale


def straight_x(length):
    xt = np.concatenate([np.zeros(3), [1.0, 0, 0], [length, 0, 0], [1.0, 0, 0]])
    qn = np.tile([1.0, 0, 0, 0], (3, 1))
    g0, k0 = element.reference_strains(xt[None], qn[None], np.array([length]), RULES)
    return xt, qn, g0, k0


def test_uniform_stretch():
    L, d = 2.0, 0.013
    xt, qn, g0, k0 = straight_x(L)
    cur = np.concatenate([np.zeros(3), [1 + d / L, 0, 0], [L + d, 0, 0], [1 + d / L, 0, 0]])
    gam, kap = element.strains(cur[None], np.zeros((1, 9)), qn[None], np.array([L]), g0, k0, RULES)
    assert np.allclose(gam[0, :, 0], d / L, rtol=1e-13)
    assert np.abs(gam[0, :, 1:]).max() < 1e-15 and np.abs(kap).max() < 1e-15
    f, _ = evaluate(cur, np.zeros(9), qn, L, g0, k0)
    expected = np.zeros(21)
    expected[0] = -CF[0] * d / L   # x_a
    expected[9] = CF[0] * d / L    # x_b
    assert np.allclose(f, expected, rtol=1e-12, atol=1e-14)


def test_circular_arc_bending():
    """Straight reference bent into an arc of curvature κ about g3, nodal data exact on the
    arc. K3 = κ exactly (Ψ(ξ) is linear and Ψ ∥ Ψ'); Γ only carries the Hermite error of
    the arc, O((κL)⁴)."""
    L, kappa = 2.0, 0.1
    xt, qn, g0, k0 = straight_x(L)
    s = np.array([0.0, L, 0.5 * L])
    pos = np.stack([np.sin(kappa * s) / kappa, (1 - np.cos(kappa * s)) / kappa, 0 * s], 1)
    tan = np.stack([np.cos(kappa * s), np.sin(kappa * s), 0 * s], 1)
    cur = np.concatenate([pos[0], tan[0], pos[1], tan[1]])
    psi = np.stack([0 * s, 0 * s, kappa * s], 1).ravel()
    gam, kap = element.strains(cur[None], psi[None], qn[None], np.array([L]), g0, k0, RULES)
    assert np.allclose(kap[0, :, 2], kappa, rtol=1e-12)
    assert np.abs(kap[0, :, :2]).max() < 1e-14
    assert np.abs(gam).max() < 1e-3 * (kappa * L) ** 4


def test_pure_twist():
    L, tau = 2.0, 0.7
    xt, qn, g0, k0 = straight_x(L)
    s = np.array([0.0, L, 0.5 * L])
    psi = np.stack([tau * s, 0 * s, 0 * s], 1).ravel()
    gam, kap = element.strains(xt[None], psi[None], qn[None], np.array([L]), g0, k0, RULES)
    assert np.allclose(kap[0, :, 0], tau, rtol=1e-12)
    assert np.abs(kap[0, :, 1:]).max() < 1e-14 and np.abs(gam).max() < 1e-14


def test_moment_load_derivative():
    rng = np.random.default_rng(3)
    psi = rng.standard_normal((4, 3))
    psi[0] = 0.0
    psi[1] *= 2.5 / np.linalg.norm(psi[1])
    M = rng.standard_normal((4, 3))
    r, K = element.moment_load(psi, M)
    assert np.allclose(r[0], -M[0], rtol=1e-15)  # T(0) = I
    for n in range(4):
        assert np.allclose(r[n], -t_matrix(psi[n]).T @ M[n], rtol=1e-13, atol=1e-15)
    h = 1e-6
    for j in range(3):
        dp = np.zeros_like(psi)
        dp[:, j] = h
        fd = (element.moment_load(psi + dp, M)[0] - element.moment_load(psi - dp, M)[0]) / (2 * h)
        assert np.abs(K[:, :, j] - fd).max() < 1e-8


def test_rules_are_selectable():
    xt, qn, le = helix_element()
    full = element.GaussRules(n_force=4, kind_force="gauss", n_moment=4)
    g0, k0 = element.reference_strains(xt[None], qn[None], np.array([le]), full)
    assert g0.shape == (1, 4, 3) and k0.shape == (1, 4, 3)
    f, K = element.internal_force_and_tangent(xt[None], np.zeros((1, 9)), qn[None],
                                              np.array([le]), g0, k0, CF, CM, full)
    assert np.abs(f).max() < 1e-12 and np.allclose(K, K.transpose(0, 2, 1), atol=1e-12)


def test_section_stiffness_circle():
    cf, cm = element.section_stiffness(radius=0.5, E=200.0, G=200.0 / 2.6)
    A, I = np.pi * 0.25, np.pi * 0.0625 / 4
    kappa = 6 * 1.3 / (7 + 1.8)
    assert np.allclose(cf, [200 * A, 200 / 2.6 * kappa * A, 200 / 2.6 * kappa * A], rtol=1e-14)
    assert np.allclose(cm, [200 / 2.6 * 2 * I, 200 * I, 200 * I], rtol=1e-14)


def test_reference_strains_of_another_rule_are_refused():
    """The kernels do not check bounds: Γ0, K0 of fewer points than the rule would be read
    past their end, so the wrappers refuse them."""
    xt, qn, le = helix_element()
    g0, k0 = element.reference_strains(xt[None], qn[None], np.array([le]),
                                       RULE_SETS["lobatto5"])  # 5 force, 2 moment points
    g_ok, _ = element.reference_strains(xt[None], qn[None], np.array([le]), RULES)
    with pytest.raises(ValueError, match=r"Gamma0 has shape \(1, 5, 3\), the rule needs \(1, 3, 3\)"):
        evaluate(xt, np.zeros(9), qn, le, g0, k0)
    with pytest.raises(ValueError, match=r"K0 has shape \(1, 2, 3\), the rule needs \(1, 3, 3\)"):
        evaluate(xt, np.zeros(9), qn, le, g_ok, k0)
