"""The beam-elasticity Term: internal forces f_int = ∂Π_int/∂q of the wires a rank owns.

Π_int = Σ_e ∫ ½ Γᵀ C_F Γ + ½ Kᵀ C_M K ds (see ``element``). Elements of a wire are local to
the rank owning the wire, so this Term never reads ghosts.
"""
import numpy as np

from fdpetsc.assembly import Blocks
from fdpetsc.beam import element
from fdpetsc.beam._hermite import CENTERLINE_DOFS

# Rotation DOFs [ψ_a, ψ_b, ψ_m] inside the 21 element DOFs.
ROTATION_DOFS = np.array([3, 4, 5, 12, 13, 14, 18, 19, 20], dtype=np.int64)


class BeamElasticity:
    name = "beam elasticity"
    timer = "assembly"
    symmetric_tangent = True  # K_e = ∂²Π_e/∂q² in the additive ψ of the step

    def __init__(self, kinematics, elements, CF, CM, rules=None):
        """``elements``: global ids of the elements this rank evaluates; CF, CM (n_el, 3)."""
        self.kin = kinematics
        self.elements = np.asarray(elements, dtype=np.int64)
        self.rules = rules or element.GaussRules()
        layout = kinematics.layout
        self.dofs = layout.elem_dofs[self.elements]
        self.nodes = layout.elements[self.elements]
        self.l_e = kinematics.l_e[self.elements]
        self.CF = np.ascontiguousarray(CF[self.elements])
        self.CM = np.ascontiguousarray(CM[self.elements])
        self.xt_ref = kinematics.reference_centerline(self.elements)
        self.Gamma0, self.K0 = element.reference_strains(self.xt_ref, kinematics.Q0[self.nodes],
                                                          self.l_e, self.rules)
        n = self.elements.size
        self._f = np.empty((n, 21))
        self._K = np.empty((n, 21, 21))

    def pattern(self):
        return [self.dofs]

    def ghost_dofs(self):
        return np.zeros(0, dtype=np.int64)

    def state(self, view):
        """Current (xt, ψ, Λ_n) of the evaluated elements."""
        xt = self.xt_ref + view.values(self.dofs[:, CENTERLINE_DOFS])
        psi = view.values(self.dofs[:, ROTATION_DOFS])
        return xt, psi, self.kin.Qn[self.nodes]

    def evaluate(self, view, lam, want_K):
        xt, psi, qn = self.state(view)
        element.internal_force_and_tangent(xt, psi, qn, self.l_e, self.Gamma0, self.K0,
                                           self.CF, self.CM, self.rules, self._f, self._K)
        # The buffers are reused: the assembler drops its cached blocks before the next call.
        return [Blocks(self.dofs, self._f, self._K if want_K else None)]

    def strains(self, view):
        """Mechanical strains (Γ, K) at the integration points of the evaluated elements."""
        xt, psi, qn = self.state(view)
        return element.strains(xt, psi, qn, self.l_e, self.Gamma0, self.K0, self.rules)

    def checkpoint(self):
        """State between steps for a restart: none (the base triads Λ_n are the Problem's)."""
        return {}

    def restore(self, state):
        """Nothing to restore."""
