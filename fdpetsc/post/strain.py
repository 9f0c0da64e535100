"""Strain screening of the wires (the paper's eq. "strain-comparison-measure"):

    ε_max ≈ |Γ_1| + R √(K_2² + K_3²)

Γ_1 the axial strain, K_2, K_3 the bending curvatures of the Simo–Reissner beam, R the wire
radius: the largest outer-fibre axial strain of a circular section, torsion and shear
neglected. Γ = Λᵀ r' − Γ0 and K = Tᵀ(Ψ)Ψ' − K0 are recomputed from results.h5 with the
element's own kernel (``fdpetsc.beam.element.strains``) at the element's integration points:
Γ at the force points, K at the moment points (``element.GaussRules()``, the rules the beam
Term uses). The stored state is the converged one re-based (ψ = 0, base triads = the stored
quaternions), and Γ0, K0 follow from the reference arrays exactly as the solver computes them.

Γ and K live on different points, so per element the screening value is
ε_e = max_force points |Γ_1| + R max_moment points √(K_2² + K_3²) — an upper bound of the
pointwise sum, hence still conservative. ε_max is the maximum over elements and steps, with
where it occurs. R is the wire's radius of results.h5 (``wire_radius``, the section radius
of a circular section).
"""
import numpy as np

from fdpetsc.beam import element
from fdpetsc.post.table import figure, write_csv


class StrainScreening:
    """Γ0, K0 of the reference and the per-step evaluation, all elements at once."""

    def __init__(self, results, rules=None):
        ref = results.reference
        self.results = results
        self.rules = rules or element.GaussRules()
        self.el = results.elements
        self.l_e = ref["element_length"]
        self.R = ref["wire_radius"][results.elem_wire]
        self.Gamma0, self.K0 = element.reference_strains(
            self._xt(ref["positions"], ref["tangents"]), ref["quaternions"][self.el], self.l_e,
            self.rules)
        self.psi = np.zeros((self.el.shape[0], 9))

    def _xt(self, x, t):
        a, b = self.el[:, 0], self.el[:, 1]
        return np.concatenate([x[a], t[a], x[b], t[b]], axis=1)

    def evaluate(self, fields):
        """Per element: ``axial`` max |Γ_1|, ``bending`` R max √(K_2² + K_3²), ``eps`` their
        sum, ``xi`` the moment point of the bending maximum."""
        gam, kap = element.strains(self._xt(fields["positions"], fields["tangents"]), self.psi,
                                   fields["quaternions"][self.el], self.l_e, self.Gamma0,
                                   self.K0, self.rules)
        axial = np.abs(gam[:, :, 0]).max(axis=1)
        curvature = np.hypot(kap[:, :, 1], kap[:, :, 2])
        g = curvature.argmax(axis=1)
        bending = self.R * curvature[np.arange(g.size), g]
        return {"axial": axial, "bending": bending, "eps": axial + bending,
                "xi": self.rules.xi_moment[g]}


def write(out_dir, results):
    """strain.csv, strain.png; returns the file names and the summary (maximum and where)."""
    scr = StrainScreening(results)
    first_elem = np.searchsorted(results.elem_wire, np.arange(len(results.wire_names)))
    keys = ("step", "load_factor", "eps_max", "eps_axial", "eps_bending", "wire",
            "element_in_wire", "element", "xi", "x", "y", "z", "axial_max", "bending_max")
    rows = {k: [] for k in keys}
    for attrs, f in results.steps(("positions", "tangents", "quaternions")):
        ev = scr.evaluate(f)
        e = int(np.argmax(ev["eps"]))
        w = int(results.elem_wire[e])
        where = f["positions"][results.elements[e, 2]]  # middle node: the element's centre
        values = (int(attrs["step"]), float(attrs["load_factor"]), ev["eps"][e], ev["axial"][e],
                  ev["bending"][e], results.wire_names[w], e - int(first_elem[w]), e,
                  ev["xi"][e], *where, ev["axial"].max(), ev["bending"].max())
        for k, v in zip(keys, values):
            rows[k].append(v)
    write_csv(out_dir, "strain.csv", rows)
    with figure(out_dir, "strain.png") as fig:
        ax = fig.add_subplot(1, 1, 1)
        ax.plot(rows["load_factor"], rows["eps_max"], "-o", ms=3, label="ε_max")
        ax.plot(rows["load_factor"], rows["axial_max"], "--", label="max |Γ₁|")
        ax.plot(rows["load_factor"], rows["bending_max"], ":", label="max R √(K₂² + K₃²)")
        ax.set_xlabel("load factor λ")
        ax.set_ylabel("strain")
        ax.legend()
    i = int(np.argmax(rows["eps_max"]))
    summary = {k: rows[k][i] for k in ("eps_max", "eps_axial", "eps_bending", "wire",
                                       "element_in_wire", "element", "step", "load_factor",
                                       "xi")}
    summary["position"] = [float(rows[k][i]) for k in ("x", "y", "z")]
    return ["strain.csv", "strain.png"], _plain(summary)


def _plain(d):
    """numpy scalars → Python numbers (for JSON)."""
    return {k: (v.item() if hasattr(v, "item") else v) for k, v in d.items()}
