"""Dead nodal loads scaled by the load factor: forces on positions, moments on rotations.

External virtual work λ (F·δx + M·δθ); with δθ = T(ψ) δψ the moment's residual is
−λ T(ψ)ᵀ M, whose ψ-derivative is not zero (``beam.element.moment_load``).
"""
import numpy as np

from fdpetsc.assembly import Blocks
from fdpetsc.beam import element


class NodalLoads:
    name = "nodal loads"
    timer = "assembly"

    def __init__(self, layout, lo, hi):
        self.layout = layout
        self.lo, self.hi = lo, hi
        self.force_dofs = np.zeros((0, 3), dtype=np.int64)
        self.forces = np.zeros((0, 3))
        self.moment_dofs = np.zeros((0, 3), dtype=np.int64)
        self.moments = np.zeros((0, 3))

    def _owned(self, dofs):
        return (dofs[:, 0] >= self.lo) & (dofs[:, 0] < self.hi)

    def add_force(self, nodes, F):
        nodes = nodes[self.layout.is_end[nodes]]
        d = self.layout.position_dofs(nodes)
        d = d[self._owned(d)]
        self.force_dofs = np.concatenate([self.force_dofs, d])
        self.forces = np.concatenate([self.forces, np.tile(np.asarray(F, float), (len(d), 1))])

    def add_moment(self, nodes, M):
        d = self.layout.rotation_dofs(nodes)
        d = d[self._owned(d)]
        self.moment_dofs = np.concatenate([self.moment_dofs, d])
        self.moments = np.concatenate([self.moments, np.tile(np.asarray(M, float), (len(d), 1))])

    def __bool__(self):
        return bool(len(self.force_dofs) or len(self.moment_dofs))

    @property
    def symmetric_tangent(self):
        """Dead forces have no tangent; a dead moment's −λ ∂(T(ψ)ᵀM)/∂ψ is not symmetric."""
        return not len(self.moment_dofs)

    def pattern(self):
        return [self.moment_dofs]

    def ghost_dofs(self):
        return np.zeros(0, dtype=np.int64)

    def applied_force_norm2(self, lam):
        """|λ F|² + |λ M|² over the owned loaded DOFs (scale of the convergence test)."""
        return lam**2 * (float(np.sum(self.forces**2)) + float(np.sum(self.moments**2)))

    def evaluate(self, view, lam, want_K):
        out = [Blocks(self.force_dofs, -lam * self.forces, np.zeros((len(self.force_dofs), 3, 3)))]
        if len(self.moment_dofs):
            r, K = element.moment_load(view.values(self.moment_dofs), lam * self.moments)
            out.append(Blocks(self.moment_dofs, r, K))
        return out

    def checkpoint(self):
        """State between steps for a restart: none (dead loads scaled by λ)."""
        return {}

    def restore(self, state):
        """Nothing to restore."""
