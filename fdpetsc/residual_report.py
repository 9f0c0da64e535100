"""Where the unbalanced force of a state sits, for the log of a step that did not converge.

The residual R = Σ_T r_T (every Term's blocks, the Dirichlet rows left out) is gathered per
node, |R_node| over its DOFs (position, rotation, tangent), and the nodes with the largest
|R_node| are named by wire and arc length s along the wire, with each Term's |r_T,node| at
that node. A Newton solve that stalls with its residual at a few crossings, at the wire
ends or at the tube says which effect does not settle.
"""
from dataclasses import dataclass

import numpy as np


@dataclass
class NodeResidual:
    wire: str
    s: float  # arc length along the wire (reference configuration)
    norm: float  # |R_node|
    terms: dict  # Term name → |r_T,node|


def element_starts(layout, l_e):
    """s at which every element starts along its wire (reference arc length)."""
    start = np.cumsum(l_e) - l_e
    return start - start[layout.elem_offset[:-1]][layout.elem_wire]


def node_arc_lengths(layout, l_e):
    """s of every node along its wire: end nodes at the element ends, middle nodes halfway."""
    start = element_starts(layout, l_e)
    s = np.empty(layout.n_nodes)
    s[layout.elements[:, 0]] = start
    s[layout.elements[:, 1]] = start + l_e
    s[layout.elements[:, 2]] = start + 0.5 * l_e
    return s


def largest_residuals(problem, X, lam, count=3):
    """The ``count`` nodes with the largest |R_node| at X (collective; every rank gets them);
    none if a Term's evaluation raised on any rank (the report is for a log line)."""
    asm, model = problem.assembler, problem.model
    layout = model.layout
    mpi = problem.comm.tompi4py()
    view = asm.view(X)
    n = layout.n_dofs
    parts = np.zeros((len(problem.terms), n))
    try:  # a log line must not end the run, nor leave a rank alone in a collective
        for k, term in enumerate(problem.terms):
            for b in term.evaluate(view, lam, False):
                b = asm.frames.to_local(b)  # the Dirichlet rows are in the nodes' frames
                np.add.at(parts[k], b.dofs.ravel(), b.r.ravel())
        failed = 0
    except Exception:  # noqa: BLE001
        failed = 1
    finally:
        asm.invalidate()  # the Terms now hold this evaluation, not the solver's last one
    if mpi.allreduce(failed):
        return []
    parts = mpi.allreduce(parts)
    parts[:, asm.dirichlet.dofs] = 0.0
    node_of_dof = np.repeat(np.arange(layout.n_nodes), np.diff(layout.dof_offset))
    per_node = np.zeros((len(problem.terms) + 1, layout.n_nodes))
    for k, r in enumerate(list(parts) + [parts.sum(axis=0)]):
        np.add.at(per_node[k], node_of_dof, r * r)
    per_node = np.sqrt(per_node)
    s = node_arc_lengths(layout, model.kinematics.l_e)
    # Largest first; nodes equal to 9 digits (symmetric ones) in node order, so that the
    # report does not depend on round-off (e.g. on the number of ranks).
    total = per_node[-1]
    key = np.round(total / max(total.max(), np.finfo(float).tiny), 9)
    top = np.lexsort((np.arange(total.size), -key))[:count]
    return [NodeResidual(model.wire_names[layout.node_wire[i]], float(s[i]), float(per_node[-1, i]),
                         {t.name: float(per_node[k, i]) for k, t in enumerate(problem.terms)})
            for i in top if per_node[-1, i] > 0.0]


def describe(nodes):
    """One line: 'wire at s = … mm: |R| (the Terms' shares, largest first)', …"""
    out = []
    for r in nodes:
        shares = sorted(r.terms.items(), key=lambda kv: -kv[1])
        terms = ", ".join(f"{name} {v:.2g}" for name, v in shares if v >= 0.01 * r.norm)
        out.append(f"{r.wire} at s = {r.s:.4g} mm: {r.norm:.3g} ({terms})")
    return "; ".join(out)
