"""Prescribed radial motions of an axisymmetric tube: the inner radius field r_i(X, λ).

X is the axial coordinate measured from the tube's axis start, λ ∈ [0, 1] the load factor.
The motion is purely radial, so a material point of the tube keeps its X.

Every motion is an ``@njit`` function ``(X, lam, params) -> (r_i, dr_i/dX, d²r_i/dX²)``
with its parameters packed in one float64 array, selected inside kernels by an integer code
through :func:`radius`. Adding a motion: its function, one line in :data:`MOTIONS`
(name → code, function, parameter builder) and the matching branch of :func:`radius`.
(Passing the functions themselves to the kernels would make the branch unnecessary, but
numba 0.56 then misses its on-disk cache in every new process and recompiles.)
The formulas, and why the paper's printed crimping sigmoid is not used as printed, are in
``docs/surface.md``.
"""
import math
from dataclasses import dataclass

import numba as nb
import numpy as np


@nb.njit(cache=True)
def _softplus(z):
    """log(1 + e^z) without overflow."""
    return max(z, 0.0) + math.log1p(math.exp(-abs(z)))


@nb.njit(cache=True)
def _sigmoid_neg(z):
    """1/(1 + e^z) without overflow."""
    if z > 0.0:
        ez = math.exp(-z)
        return ez / (1.0 + ez)
    return 1.0 / (1.0 + math.exp(z))


@nb.njit(cache=True)
def normalized_activation(X, lam, alpha, beta, q):
    """Logistic activation σ(λ, X) = 1/(1 + u), u = exp(α + β λ + q X), normalized per X.

    ŝ(X, λ) = (σ(λ) − σ(0)) / (σ(1) − σ(0)) is 0 at λ = 0 and 1 at λ = 1 exactly and, for
    β < 0, increases monotonically in λ. Because u ∝ e^{qX}, it factors into the stable form
    ŝ = A(λ) f(X, λ) with A = expm1(βλ)/expm1(β) and f = (1 + u_1)/(1 + u_λ); returns ŝ and
    its first and second X-derivatives.
    """
    z_lam = alpha + beta * lam + q * X
    z_one = alpha + beta + q * X
    a = math.expm1(beta * lam) / math.expm1(beta)
    f = math.exp(_softplus(z_one) - _softplus(z_lam))
    sig = _sigmoid_neg(z_lam)  # 1/(1 + u_λ)
    # df/dX = q (f − 1)/(1 + u_λ),  d²f/dX² = q² (f − 1)/(1 + u_λ) · (2/(1 + u_λ) − 1)
    d1 = q * (f - 1.0) * sig
    d2 = q * d1 * (2.0 * sig - 1.0)
    return a * f, a * d1, a * d2


@nb.njit(cache=True)
def none_radius(X, lam, p):
    """No motion: r_i = r0.  p = [r0]."""
    return p[0], 0.0, 0.0


@nb.njit(cache=True)
def uniform_radius(X, lam, p):
    """Uniform radial motion: r_i = r0 + λ (r_final − r0).  p = [r0, r_final]."""
    return p[0] + lam * (p[1] - p[0]), 0.0, 0.0


@nb.njit(cache=True)
def crimp_front_radius(X, lam, p):
    """Compression front travelling along +X: r_i = r0 + ŝ(X, λ) (r_final − r0).

    ŝ is :func:`normalized_activation` of the logistic front σ = 1/(1 + e^{(X − X_f(λ))/w}),
    X_f(λ) = X_0 + λ (X_1 − X_0).  p = [r0, r_final, α, β, q] with α = −X_0/w,
    β = −(X_1 − X_0)/w, q = 1/w.
    """
    s, s1, s2 = normalized_activation(X, lam, p[2], p[3], p[4])
    dr = p[1] - p[0]
    return p[0] + s * dr, s1 * dr, s2 * dr


@nb.njit(cache=True)
def _ramp(x, h):
    """max(x, 0) convolved with the hat kernel K_h(y) = (h − |y|)/h² on [−h, h]: equal to
    max(x, 0) for |x| ≥ h, a cubic between, C²; h = 0 is max(x, 0) itself. Returns the value
    and its two derivatives (the second taken as 0 at the kink of h = 0)."""
    if x <= -h:
        return 0.0, 0.0, 0.0
    if x >= h:
        return x, 1.0, 0.0
    if x <= 0.0:
        a = x + h
        return a ** 3 / (6.0 * h * h), a * a / (2.0 * h * h), a / (h * h)
    b = h - x
    return x + b ** 3 / (6.0 * h * h), 1.0 - b * b / (2.0 * h * h), b / (h * h)


@nb.njit(cache=True)
def target_radius(X, p, offset):
    """Stepwise target-radius field R_I(X) and its first two X-derivatives from the packed
    segment table.

    ``p[offset:]`` = [ΔX_trans, h, n, X_1..X_n, R_1..R_n]: R_I = R_i within segment i, linear
    across a transition of width ΔX_trans centred at the midpoint between adjacent centres,
    held at R_1 / R_n beyond the first / last transition. As a sum of ramps,
    R_I = R_1 + Σ_i (R_{i+1} − R_i)/ΔX_trans · (⟨X − a_i⟩ − ⟨X − b_i⟩) over the transitions
    [a_i, b_i]; with the corner rounding h > 0 every ⟨·⟩ = max(·, 0) is replaced by its
    convolution with a hat kernel of half-width h (``_ramp``), so the field is R_I convolved
    with that kernel: C², unchanged farther than h from the transition ends.
    """
    w = p[offset]
    h = p[offset + 1]
    n = int(p[offset + 2])
    c = offset + 3
    r, r1, r2 = p[c + n], 0.0, 0.0
    for i in range(n - 1):
        mid = 0.5 * (p[c + i] + p[c + i + 1])
        slope = (p[c + n + i + 1] - p[c + n + i]) / w
        a, a1, a2 = _ramp(X - (mid - 0.5 * w), h)
        b, b1, b2 = _ramp(X - (mid + 0.5 * w), h)
        r += slope * (a - b)
        r1 += slope * (a1 - b1)
        r2 += slope * (a2 - b2)
    return r, r1, r2


@nb.njit(cache=True)
def stepwise_radius(X, lam, p):
    """Stepwise compression: r_i = r0 + ŝ(X, λ) (R_I(X) − r0).

    ŝ is the normalized form of the paper's activation 1/(1 + exp(−k_t(λ − λ_shift)
    − k_x(l_MC − X))).  p = [r0, α, β, q, ΔX_trans, h, n, X_i…, R_i…] with
    α = k_t λ_shift − k_x l_MC, β = −k_t, q = k_x, h the corner rounding. Without rounding
    R_I has kinks at the transition ends, where its second derivative (a Dirac term) is
    taken as 0.
    """
    s, s1, s2 = normalized_activation(X, lam, p[1], p[2], p[3])
    big_r, big_r1, big_r2 = target_radius(X, p, 4)
    dr = big_r - p[0]
    return p[0] + s * dr, s1 * dr + s * big_r1, s2 * dr + 2.0 * s1 * big_r1 + s * big_r2


NONE, UNIFORM, CRIMP_FRONT, STEPWISE = 0, 1, 2, 3


@nb.njit(cache=True)
def radius(code, X, lam, p):
    """r_i, dr_i/dX, d²r_i/dX² of the motion with integer ``code`` (see :data:`MOTIONS`)."""
    if code == UNIFORM:
        return uniform_radius(X, lam, p)
    if code == CRIMP_FRONT:
        return crimp_front_radius(X, lam, p)
    if code == STEPWISE:
        return stepwise_radius(X, lam, p)
    return none_radius(X, lam, p)


@nb.njit(cache=True)
def evaluate_many(code, X, lam, p):
    """r_i, dr_i/dX, d²r_i/dX² of motion ``code`` at the points X (1-D array)."""
    out = np.empty((3, X.shape[0]))
    for k in range(X.shape[0]):
        out[0, k], out[1, k], out[2, k] = radius(code, X[k], lam, p)
    return out


def _none_params(spec, r0, length):
    return [r0]


def _uniform_params(spec, r0, length):
    return [r0, float(spec["final_inner_radius"])]


def _crimp_front_params(spec, r0, length):
    w = float(spec.get("front_width", length / 16.0))
    x0 = float(spec.get("front_start", -4.0 * w))
    x1 = float(spec.get("front_end", length + 4.0 * w))
    if w <= 0.0:
        raise ValueError("crimp_front.front_width: must be > 0")
    if x1 <= x0:
        raise ValueError("crimp_front.front_end: must be > front_start (the front moves along +X)")
    return [r0, float(spec["final_inner_radius"]), -x0 / w, -(x1 - x0) / w, 1.0 / w]


def _stepwise_params(spec, r0, length):
    segs = sorted(spec["segments"], key=lambda s: float(s["center"]))
    centers = np.array([float(s["center"]) for s in segs])
    radii = np.array([float(s["radius"]) for s in segs])
    trans = float(spec["transition"])
    if trans <= 0.0:
        raise ValueError("stepwise.transition: must be > 0")
    if len(centers) > 1 and np.min(np.diff(centers)) < trans:
        raise ValueError("stepwise.transition: wider than the spacing of the segment centres")
    if "plateau" in spec:
        # ΔX_c is the mean plateau length inside [0, l_MC]: n ΔX_c + (n − 1) ΔX_trans = l_MC.
        implied = (length - (len(centers) - 1) * trans) / len(centers)
        if abs(float(spec["plateau"]) - implied) > 1e-6 * length:
            raise ValueError(
                f"stepwise.plateau: {spec['plateau']} is inconsistent with n ΔX_c + (n-1) ΔX_trans"
                f" = length (expected {implied:.6g})")
    k_t = float(spec.get("k_t", 20.0))
    lam_shift = float(spec.get("lambda_shift", 0.01))
    k_x = float(spec.get("k_x", 20.0 / length))
    if k_t <= 0.0:
        raise ValueError("stepwise.k_t: must be > 0")
    rounding = float(spec.get("rounding", 0.0))
    if not 0.0 <= rounding <= 0.5 * trans:
        raise ValueError("stepwise.rounding: must be between 0 and transition / 2")
    return [r0, k_t * lam_shift - k_x * length, -k_t, k_x, trans, rounding, len(centers),
            *centers, *radii]


# name → (code, njit radius function, parameter builder (spec, r0, length) -> list of floats)
MOTIONS = {
    "none": (NONE, none_radius, _none_params),
    "uniform": (UNIFORM, uniform_radius, _uniform_params),
    "crimp_front": (CRIMP_FRONT, crimp_front_radius, _crimp_front_params),
    "stepwise": (STEPWISE, stepwise_radius, _stepwise_params),
}


@dataclass(frozen=True)
class Motion:
    """A motion: its ``code`` for :func:`radius`, njit ``function`` and packed ``params``."""
    name: str
    code: int
    function: object
    params: np.ndarray

    def radius(self, X, lam):
        """Vectorized r_i(X, λ), dr_i/dX, d²r_i/dX² (arrays shaped like X)."""
        X = np.asarray(X, dtype=float)
        out = evaluate_many(self.code, X.ravel(), float(lam), self.params)
        return tuple(o.reshape(X.shape) for o in out)


def make_motion(spec, inner_radius, length):
    """Motion from a scene ``motion:`` mapping (``None`` → no motion).

    ``inner_radius`` is r0 = r_i(X, 0), ``length`` the tube length l_MC (defaults of
    ``crimp_front`` and ``stepwise`` scale with it).
    """
    spec = {"type": "none"} if spec is None else dict(spec)
    kind = spec.get("type")
    if kind not in MOTIONS:
        raise ValueError(f"motion.type: unknown {kind!r}, expected one of {sorted(MOTIONS)}")
    code, function, build = MOTIONS[kind]
    params = np.array(build(spec, float(inner_radius), float(length)), dtype=np.float64)
    return Motion(kind, code, function, params)
