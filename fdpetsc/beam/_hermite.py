"""Cubic Hermite centerline of a beam element (numba kernels shared by beams and contact).

    r(ξ) = N1 x_a + (l_e/2) N2 t_a + N3 x_b + (l_e/2) N4 t_b,   ξ ∈ [-1, 1],

with the centerline DOFs of one element packed as ``xt = [x_a, t_a, x_b, t_b]`` (12 values).
Derivatives are returned with respect to ξ; divide by l_e/2 for d/ds.
"""
import numba as nb
import numpy as np

# Positions of the 12 centerline DOFs inside the element's 21 DOFs [x_a, ψ_a, t_a, x_b, ψ_b, t_b, ψ_m].
CENTERLINE_DOFS = np.array([0, 1, 2, 6, 7, 8, 9, 10, 11, 15, 16, 17], dtype=np.int64)


@nb.njit(cache=True)
def weights_into(xi, l_e, n, d1, d2):
    """n, d1, d2 (4,) ← the weights of [x_a, t_a, x_b, t_b] in r(ξ) and in its first and
    second ξ-derivatives (no allocation)."""
    h = 0.5 * l_e
    n[0] = 0.25 * (2.0 - 3.0 * xi + xi**3)
    n[1] = h * 0.25 * (1.0 - xi - xi**2 + xi**3)
    n[2] = 0.25 * (2.0 + 3.0 * xi - xi**3)
    n[3] = h * 0.25 * (-1.0 - xi + xi**2 + xi**3)
    first_derivative_weights(xi, l_e, d1)
    d2[0] = 1.5 * xi
    d2[1] = h * 0.25 * (-2.0 + 6.0 * xi)
    d2[2] = -1.5 * xi
    d2[3] = h * 0.25 * (2.0 + 6.0 * xi)


@nb.njit(cache=True)
def first_derivative_weights(xi, l_e, d1):
    """d1 (4,) ← the weights of [x_a, t_a, x_b, t_b] in dr/dξ (no allocation: the beam
    kernel calls this at every force point of every element)."""
    h = 0.5 * l_e
    d1[0] = 0.25 * (-3.0 + 3.0 * xi**2)
    d1[1] = h * 0.25 * (-1.0 - 2.0 * xi + 3.0 * xi**2)
    d1[2] = 0.25 * (3.0 - 3.0 * xi**2)
    d1[3] = h * 0.25 * (-1.0 + 2.0 * xi + 3.0 * xi**2)


@nb.njit(cache=True)
def shape(xi, l_e):
    """Weights (4,) of [x_a, t_a, x_b, t_b] in r(ξ) and their first and second ξ-derivatives."""
    n = np.empty(4)
    d1 = np.empty(4)
    d2 = np.empty(4)
    weights_into(xi, l_e, n, d1, d2)
    return n, d1, d2


@nb.njit(cache=True)
def unit_tangents(xt, l_e, xi):
    """(m, 3) unit tangents of m elements ``xt`` (m, 12) at the parameters ``xi`` (m,)."""
    out = np.empty((xt.shape[0], 3))
    for i in range(xt.shape[0]):
        _, r1, _ = evaluate(xt[i], l_e[i], xi[i])
        out[i] = r1 / np.sqrt(r1[0] ** 2 + r1[1] ** 2 + r1[2] ** 2)
    return out


@nb.njit(cache=True)
def points(xt, l_e, xi):
    """(m, 3) centerline points r(ξ) of m elements ``xt`` (m, 12) at ``xi`` (m,). Linear in
    ``xt``: for DOF increments it gives the points' displacement increments."""
    out = np.empty((xt.shape[0], 3))
    for i in range(xt.shape[0]):
        out[i], _, _ = evaluate(xt[i], l_e[i], xi[i])
    return out


@nb.njit(cache=True)
def evaluate_into(xt, l_e, xi, w, r, r1, r2):
    """r, r1, r2 (3,) ← the centerline point r(ξ) and dr/dξ, d²r/dξ² of the element DOFs
    ``xt`` (12,); w (3, 4) is work space for the weights. Without allocation: the
    closest-point projections call it at every Newton iterate, where allocating its arrays
    took 95 % of the time (316 against 16 ns per call)."""
    weights_into(xi, l_e, w[0], w[1], w[2])
    for c in range(3):
        r[c] = 0.0
        r1[c] = 0.0
        r2[c] = 0.0
    for j in range(4):
        for c in range(3):
            v = xt[3 * j + c]
            r[c] += w[0, j] * v
            r1[c] += w[1, j] * v
            r2[c] += w[2, j] * v


@nb.njit(cache=True)
def evaluate(xt, l_e, xi):
    """Centerline point r(ξ) and dr/dξ, d²r/dξ² for the element DOFs ``xt`` (12,)."""
    r = np.empty(3)
    r1 = np.empty(3)
    r2 = np.empty(3)
    evaluate_into(xt, l_e, xi, np.empty((3, 4)), r, r1, r2)
    return r, r1, r2
