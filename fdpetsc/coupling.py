"""Positional coupling (penalty spherical joint) between pairs of beam nodes.

Π_CP = Σ_(1,2) ½ ε_CP |r_1 − r_2|² over the coupling set of node pairs; the residual of a
pair on its six position DOFs [r_1, r_2] is ε_CP [(r_1 − r_2), −(r_1 − r_2)] and its tangent
the constant block ε_CP [[I, −I], [−I, I]]. Rotations are not coupled.
"""
import numpy as np
from scipy.spatial import cKDTree

from fdpetsc.assembly import Blocks


def residual(r1, r2, penalty):
    """Residual (npairs, 6) = ∂Π_CP/∂[r_1, r_2]; penalty ε_CP scalar or (npairs,)."""
    r1 = np.asarray(r1, dtype=float).reshape(-1, 3)
    r2 = np.asarray(r2, dtype=float).reshape(-1, 3)
    eps = np.broadcast_to(np.asarray(penalty, dtype=float), (r1.shape[0],))[:, None]
    diff = eps * (r1 - r2)
    return np.concatenate([diff, -diff], axis=1)


def tangent(n_pairs, penalty):
    """Tangent blocks (npairs, 6, 6) = ε_CP [[I, −I], [−I, I]] (independent of the state)."""
    eps = np.broadcast_to(np.asarray(penalty, dtype=float), (n_pairs,))
    block = np.kron(np.array([[1.0, -1.0], [-1.0, 1.0]]), np.eye(3))
    return eps[:, None, None] * block[None]


def energy(r1, r2, penalty):
    """Π_CP of each pair (npairs,)."""
    d = np.asarray(r1, dtype=float).reshape(-1, 3) - np.asarray(r2, dtype=float).reshape(-1, 3)
    return 0.5 * np.asarray(penalty, dtype=float) * np.einsum("ij,ij->i", d, d)


def coinciding_pairs(points_a, points_b=None, tol=1e-8):
    """Pairs (i, j) with |a_i − b_j| ≤ tol, as an int array (npairs, 2) sorted by i.

    With ``points_b`` None the pairs are found within ``points_a`` (i < j). Every point is
    in at most one pair; a point with two partners within ``tol`` is ambiguous and raises
    ValueError (the caller must tighten ``tol`` or say which nodes couple).
    """
    a = np.asarray(points_a, dtype=float).reshape(-1, 3)
    same = points_b is None
    b = a if same else np.asarray(points_b, dtype=float).reshape(-1, 3)
    hits = cKDTree(b).query_ball_point(a, r=tol)
    pairs = []
    for i, js in enumerate(hits):
        js = sorted(j for j in js if not (same and j == i))
        if len(js) > 1:
            raise ValueError(f"point {i} has {len(js)} partners within tol={tol}: {js}")
        if js and (not same or i < js[0]):
            pairs.append((i, js[0]))
    pairs = np.array(pairs, dtype=np.int64).reshape(-1, 2)
    partners = np.bincount(pairs[:, 1], minlength=b.shape[0])
    if not same and np.any(partners > 1):
        j = int(np.argmax(partners))
        raise ValueError(f"point {j} of points_b has {partners[j]} partners within tol={tol}")
    return pairs


class PositionalCoupling:
    """The coupling Term: node pairs (a, b) of end nodes, evaluated by the rank owning a,
    reading b's position DOFs as ghosts when b lies on another rank.

    The penalized gap is r_a − r_b − (X_a − X_b): the pair keeps its reference offset. For
    coinciding nodes (X_a = X_b) this is the paper's ½ ε_CP |r_1 − r_2|². The braid's
    "coinciding" wire ends are not coincident — the radius modulation puts them √2 A_p
    apart radially — and |r_1 − r_2|² would pull them together with ε_CP √2 A_p at λ = 0;
    keeping the offset leaves the reference stress-free (the offset is not rotated with the
    pair, which for offsets of a wire diameter is the only approximation).
    """

    name = "positional coupling"
    timer = "assembly"
    symmetric_tangent = True  # Hessian of ½ ε_CP |gap|²

    def __init__(self, model, rank, pairs, penalty):
        lay = model.layout
        self.X = model.kinematics.X
        pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
        eps = np.broadcast_to(np.asarray(penalty, dtype=float), (pairs.shape[0],))
        lo, hi = lay.owned_range(rank)
        da = lay.position_dofs(pairs[:, 0])
        mine = (da[:, 0] >= lo) & (da[:, 0] < hi)
        self.pairs = pairs[mine]
        self.eps = eps[mine]
        self.dofs = np.concatenate([da[mine], lay.position_dofs(self.pairs[:, 1])], axis=1)
        self.K = tangent(self.pairs.shape[0], self.eps)
        self.offset = self.X[self.pairs[:, 0]] - self.X[self.pairs[:, 1]]

    def pattern(self):
        return [self.dofs]

    def ghost_dofs(self):
        return self.dofs[:, 3:].ravel()

    def positions(self, view):
        u = view.values(self.dofs)
        return self.X[self.pairs[:, 0]] + u[:, :3], self.X[self.pairs[:, 1]] + u[:, 3:]

    def evaluate(self, view, lam, want_K):
        r1, r2 = self.positions(view)
        return [Blocks(self.dofs, residual(r1 - self.offset, r2, self.eps),
                       self.K.copy() if want_K else None)]

    def checkpoint(self):
        """State between steps for a restart: none (pairs and penalties come from the scene)."""
        return {}

    def restore(self, state):
        """Nothing to restore."""
