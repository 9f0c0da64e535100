"""Second-order forward-mode jets over the 9 rotational coordinates of a beam element.

A jet of a scalar u(ψ), ψ ∈ R⁹, is one float64 array of length ``NJ = 91``:

    [u, ∂u/∂ψ_0 … ∂u/∂ψ_8, ∂²u/∂ψ_i∂ψ_j (row-major 9×9)].

Only the upper triangle (j ≥ i) of the Hessian is kept up to date (it is symmetric, and this
halves the cost of every product); read it through ``hess``.

Arithmetic propagates value, gradient and Hessian exactly (up to rounding), so the Hessian of
a composite map is obtained without symbolic differentiation. Kernels write into
preallocated output jets; an output must not alias an input of the same call.

Support: ``axpy``, ``fma``, ``mul`` and ``apply`` take the range lo ≤ k < hi of the variables
their operands depend on (default: all 9) and update only those derivatives (of the Hessian
the upper triangle, like everywhere). A nodal triad depends on its node's 3 coordinates
alone: its jets cost a fifth of full ones. ``mul`` and ``apply`` zero their output first;
``axpy`` and ``fma`` accumulate, so the output's entries outside the range must be zero.

Scalar functions are evaluated as functions of x = φ² (or y = 1 − w²), which are smooth jets
even at ψ = 0 where φ = |ψ| is not differentiable: near the singular point each function
is a truncated power series, elsewhere its closed form.
"""
import numba as nb
import numpy as np

NV = 9
NJ = 1 + NV + NV * NV
_G = 1
_H = 1 + NV


@nb.njit(cache=True, inline="always")
def zero(out):
    out[:] = 0.0


@nb.njit(cache=True, inline="always")
def hess(a, i, j):
    """∂²u/∂ψ_i∂ψ_j from the upper triangle."""
    if i > j:
        i, j = j, i
    return a[_H + NV * i + j]


@nb.njit(cache=True)
def seed(value, k, out):
    """Independent variable ψ_k with value ``value``."""
    out[:] = 0.0
    out[0] = value
    out[_G + k] = 1.0


@nb.njit(cache=True)
def axpy(s, a, out, lo=0, hi=NV):
    """out += s a (s a float)."""
    out[0] += s * a[0]
    for i in range(lo, hi):
        out[_G + i] += s * a[_G + i]
        row = _H + NV * i
        for j in range(i, hi):
            out[row + j] += s * a[row + j]


@nb.njit(cache=True)
def fma(s, a, b, out, lo=0, hi=NV):
    """out += s (a b): product rule for value, gradient and Hessian."""
    a0 = a[0]
    b0 = b[0]
    out[0] += s * a0 * b0
    for i in range(lo, hi):
        out[_G + i] += s * (a0 * b[_G + i] + b0 * a[_G + i])
    for i in range(lo, hi):
        ai = a[_G + i]
        bi = b[_G + i]
        row = _H + NV * i
        for j in range(i, hi):
            out[row + j] += s * (a0 * b[row + j] + b0 * a[row + j]
                                 + ai * b[_G + j] + bi * a[_G + j])


@nb.njit(cache=True)
def mul(a, b, out, lo=0, hi=NV):
    """out = a b."""
    out[:] = 0.0
    fma(1.0, a, b, out, lo, hi)


@nb.njit(cache=True)
def apply(f0, f1, f2, a, out, lo=0, hi=NV):
    """out = f(a) given f(a0), f'(a0), f''(a0): chain rule to second order."""
    out[:] = 0.0
    out[0] = f0
    for i in range(lo, hi):
        out[_G + i] = f1 * a[_G + i]
    for i in range(lo, hi):
        ai = f2 * a[_G + i]
        row = _H + NV * i
        for j in range(i, hi):
            out[row + j] = f1 * a[row + j] + ai * a[_G + j]


# ---------------------------------------------------------------------------------------------
# Scalar functions of x = φ² with first and second x-derivatives.
# For f(x) = g(u), u = √x:  f' = g'/(2u),  f'' = (g'' − g'/u)/(4u²); used for x ≥ _X_SERIES,
# where the subtraction loses at most a few digits. Below, the alternating power series
# Σ c_n xⁿ converges to machine precision within _N_SERIES terms (|x| < 4 ⇒ term 14 < 1e-17).
_X_SERIES = 4.0
_N_SERIES = 16


def _series(coef):
    return np.array([coef(n) for n in range(_N_SERIES)], dtype=np.float64)


def _fact(n):
    out = 1.0
    for k in range(2, n + 1):
        out *= k
    return out


_C_COS_HALF = _series(lambda n: (-1.0) ** n / (4.0**n * _fact(2 * n)))
_C_SIN_HALF = _series(lambda n: (-1.0) ** n / (2.0 * 4.0**n * _fact(2 * n + 1)))
_C_A = _series(lambda n: (-1.0) ** n / _fact(2 * n + 2))
_C_B = _series(lambda n: (-1.0) ** n / _fact(2 * n + 3))


@nb.njit(cache=True)
def _poly(c, x):
    """Σ c_n xⁿ and its first two derivatives (Horner)."""
    f0 = 0.0
    f1 = 0.0
    f2 = 0.0
    for n in range(c.shape[0] - 1, -1, -1):
        f2 = f2 * x + 2.0 * f1
        f1 = f1 * x + f0
        f0 = f0 * x + c[n]
    return f0, f1, f2


@nb.njit(cache=True, inline="always")
def _from_u(g0, g1, g2, u):
    return g0, g1 / (2.0 * u), (g2 - g1 / u) / (4.0 * u * u)


@nb.njit(cache=True)
def cos_half(x):
    """C(x) = cos(√x/2): scalar part of the quaternion of exp(ψ), x = |ψ|²."""
    if x < _X_SERIES:
        return _poly(_C_COS_HALF, x)
    u = np.sqrt(x)
    c = np.cos(0.5 * u)
    s = np.sin(0.5 * u)
    return _from_u(c, -0.5 * s, -0.25 * c, u)


@nb.njit(cache=True)
def sin_half(x):
    """S(x) = sin(√x/2)/√x: the quaternion of exp(ψ) is (C, S ψ)."""
    if x < _X_SERIES:
        return _poly(_C_SIN_HALF, x)
    u = np.sqrt(x)
    c = np.cos(0.5 * u)
    s = np.sin(0.5 * u)
    return _from_u(s / u, 0.5 * c / u - s / u**2,
                   -0.25 * s / u - c / u**2 + 2.0 * s / u**3, u)


@nb.njit(cache=True)
def coef_a(x):
    """a(x) = (1 − cos φ)/φ², coefficient of ψ̂ in T(ψ)."""
    if x < _X_SERIES:
        return _poly(_C_A, x)
    u = np.sqrt(x)
    c = np.cos(u)
    s = np.sin(u)
    return _from_u((1.0 - c) / u**2, s / u**2 - 2.0 * (1.0 - c) / u**3,
                   c / u**2 - 4.0 * s / u**3 + 6.0 * (1.0 - c) / u**4, u)


@nb.njit(cache=True)
def coef_b(x):
    """b(x) = (φ − sin φ)/φ³, coefficient of ψ̂² in T(ψ)."""
    if x < _X_SERIES:
        return _poly(_C_B, x)
    u = np.sqrt(x)
    c = np.cos(u)
    s = np.sin(u)
    return _from_u((u - s) / u**3, (1.0 - c) / u**3 - 3.0 * (u - s) / u**4,
                   s / u**3 - 6.0 * (1.0 - c) / u**4 + 12.0 * (u - s) / u**5, u)


# ---------------------------------------------------------------------------------------------
# Quaternion log factor h(w) = 2 acos(w)/√(1 − w²), w ∈ [0, 1], so that Ψ = h(w) v.
# Near w = 1 it is 2 asin(√y)/√y with y = 1 − w², the series 2 Σ C(2n,n)/(4ⁿ(2n+1)) yⁿ
# (ratio of terms < y, so y < 0.1 needs 16 terms for 1e-16).
_Y_SERIES = 0.1


def _asin_coef(n):
    return 2.0 * _fact(2 * n) / (4.0**n * _fact(n) ** 2 * (2 * n + 1))


_C_ASIN = np.array([_asin_coef(n) for n in range(18)], dtype=np.float64)


@nb.njit(cache=True)
def log_factor(w):
    """h(w), h'(w), h''(w) for the quaternion log Ψ = h(w) v of a unit q = (w, v), w ≥ 0."""
    y = 1.0 - w * w
    if y < _Y_SERIES:
        g0, g1, g2 = _poly(_C_ASIN, y)
        # chain rule through y = 1 − w²
        return g0, -2.0 * w * g1, 4.0 * w * w * g2 - 2.0 * g1
    s = np.sqrt(y)
    acw = np.arccos(w)
    h0 = 2.0 * acw / s
    h1 = 2.0 * (acw * w / s**3 - 1.0 / s**2)
    h2 = -6.0 * w / s**4 + 2.0 * acw / s**3 + 6.0 * acw * w * w / s**5
    return h0, h1, h2
