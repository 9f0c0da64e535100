"""``fdpetsc diagnose``: one increment solved again from a run's checkpoint (or the first one
from λ = 0), with the beam-to-beam contact points near the unbalanced force listed for every
Newton iterate. Writes nothing.

A step that fails at every Δλ usually fails at a few crossings: the log's "largest residuals
of the last iterate" names where, and what happens there iterate by iterate says why (a point
that flickers between two minima of the wires' distance, one found outside its elements, a
minimum that a step creates inside a wire). Per iterate k the report gives |R|, the scale the
step limits applied to the Newton step that led to it (``solver.max_increment``,
``max_gap_change``, ``max_range_entry``: linearized, then after the exact-gap halvings), the
point whose exact gap broke the limits most at the first trial of those halvings, and
for every element pair whose point lies on an element within one element of the watched
nodes: its elements, the elements its point lies on (a neighbour's when handed over), status,
(ξ, η), the enhanced gap ḡ in µm (scene lengths in mm) and the contact force f_c. The watched
nodes are the ``count`` nodes with the largest residual at the last iterate
(``residual_report``), and those named with ``near`` ("wire@s": the node nearest to arc length
s mm along the wire).
"""
import numpy as np

from fdpetsc.contact.pairs import STATUS_NAMES
from fdpetsc.residual_report import describe, element_starts, largest_residuals, node_arc_lengths

# Rows listed: those with ḡ below this multiple of g_act (+ 1 µm), converged or found outside
# their elements: the contact points in or near the force range, and those an iterate may
# move in.
LISTED_GAP_FACTOR = 2.0


class IterateRecorder:
    """SNES monitor that keeps, per iterate, |R|, the step scales and the beam-to-beam contact
    rows of the Term's evaluation at that iterate (this rank's rows)."""

    def __init__(self, problem, stepper):
        self.stepper = stepper
        self.contact = next((t for t in problem.terms if t.name == "beam-to-beam contact"), None)
        self.iterates = []

    def __call__(self, snes, it, norm):
        rows = line_rows = None
        last = None if self.contact is None else self.contact.last_evaluation()
        if last is not None:
            pairs, out, wp, line = last
            res = out.result
            reach = LISTED_GAP_FACTOR * self.contact.g_act + 1e-3
            keep = np.flatnonzero(np.isfinite(res.gap) & (res.gap <= reach))
            rows = dict(pair=pairs[keep], geometry=out.geometry[keep], status=res.status[keep],
                        xi=res.xi[keep], eta=res.eta[keep], gap=res.gap[keep],
                        force=res.force[keep] * wp[keep])
            if line is not None:
                i, j = np.nonzero(line.weighted & (line.gap <= reach))
                line_rows = dict(pair=pairs[i], point=j, xi=self.contact.line.xi[j],
                                 eta=line.eta[i, j], gap=line.gap[i, j],
                                 weight=line.weight[i, j], force=line.line_force[i, j])
        limited = it > 0  # iterate 0 follows the predictor
        self.iterates.append(dict(
            it=it, norm=float(norm), rows=rows, line_rows=line_rows,
            scales=self.stepper.step_scales if limited else (1.0, 1.0),
            violation=self.stepper.gap_violation if limited else None))


def _watched_nodes(model, nodes, near):
    """Node ids of the residual report's nodes (wire, s) and of the "wire@s" specs."""
    layout = model.layout
    s_node = node_arc_lengths(layout, model.kinematics.l_e)
    names = list(model.wire_names)
    picked = []
    for wire, s in [(n.wire, n.s) for n in nodes] + list(near):
        on = np.flatnonzero(layout.node_wire == names.index(wire))
        picked.append(int(on[np.argmin(np.abs(s_node[on] - s))]))
    return np.unique(picked)


def parse_near(specs, wire_names):
    """["wire@s", …] → [(wire, s)], a ValueError naming a bad spec."""
    out = []
    for spec in specs or []:
        wire, _, s = spec.rpartition("@")
        try:
            value = float(s)
        except ValueError:
            value = None
        if not wire or value is None:
            raise ValueError(f"--near {spec!r}: expected WIRE@S, e.g. braid+04@14.5")
        if wire not in wire_names:
            raise ValueError(f"--near {spec!r}: no wire {wire!r} (wires: {wire_names[0]} … "
                             f"{wire_names[-1]})")
        out.append((wire, value))
    return out


def report(problem, recorder, U, lam, near=(), count=3):
    """The report's lines (rank 0; other ranks get []). Collective."""
    model = problem.model
    mpi = problem.comm.tompi4py()
    nodes = largest_residuals(problem, U, lam, count)
    watched = _watched_nodes(model, nodes, near)
    layout = model.layout
    on = np.flatnonzero(np.isin(layout.elements, watched).any(axis=1))
    # the elements holding the watched nodes and one on either side along the same wire
    near_el = np.unique(np.concatenate([on - 1, on, on + 1]))
    near_el = near_el[(near_el >= 0) & (near_el < layout.n_elements)]
    near_el = near_el[np.isin(layout.elem_wire[near_el], layout.elem_wire[on])]
    gathered = mpi.gather([(it["rows"], it["violation"], it["line_rows"])
                           for it in recorder.iterates], root=0)
    if mpi.Get_rank() != 0:
        return []
    l_e = model.kinematics.l_e
    start = element_starts(layout, l_e)
    names = model.wire_names

    def where(e, xi):
        return f"{names[layout.elem_wire[e]]}@{start[e] + 0.5 * (1.0 + xi) * l_e[e]:.3f}"

    lines = [f"largest residuals of the last iterate: {describe(nodes) or 'none'}",
             f"contact points listed: on elements {near_el.tolist()}"]
    for k, it in enumerate(recorder.iterates):
        linear, exact = it["scales"]
        lines.append(f"iterate {it['it']:3d}  |R| = {it['norm']:.4e}  step scale "
                     f"{linear:.4g} (linearized limits), {exact:.4g} (exact gaps)")
        found = [g[k][1] for g in gathered if g[k][1] is not None and g[k][1][1] is not None]
        if found:
            scale, (margin, (e1, e2), before, after) = min(found, key=lambda v: v[1][0])
            lines.append(f"    exact gaps at scale {scale:.4g}: pair ({e1}, {e2}) ḡ "
                         f"{1e3 * before:+.4f} → {1e3 * after:+.4f} µm, {-1e3 * margin:.4f} µm "
                         "past its limit")
        rows = _merged([g[k][0] for g in gathered])
        if rows is not None:
            sel = np.flatnonzero(np.isin(rows["geometry"], near_el).any(axis=1)
                                 | np.isin(rows["pair"], near_el).any(axis=1))
            for i in sel[np.lexsort((rows["pair"][sel, 1], rows["pair"][sel, 0]))]:
                (e1, e2), (g1, g2) = rows["pair"][i], rows["geometry"][i]
                status = STATUS_NAMES.get(int(rows["status"][i]), str(rows["status"][i]))
                lines.append(
                    f"    pair ({e1}, {e2}) point on ({g1}, {g2}) {where(g1, rows['xi'][i])} / "
                    f"{where(g2, rows['eta'][i])}  {status:<13s} ξ {rows['xi'][i]:+.4f}  "
                    f"η {rows['eta'][i]:+.4f}  ḡ {1e3 * rows['gap'][i]:+.4f} µm  "
                    f"f_c {rows['force'][i] + 0.0:.7g} N")
        rows = _merged([g[k][2] for g in gathered])
        if rows is not None:
            sel = np.flatnonzero(np.isin(rows["pair"], near_el).any(axis=1))
            for i in sel[np.lexsort((rows["point"][sel], rows["pair"][sel, 1],
                                     rows["pair"][sel, 0]))]:
                e1, e2 = rows["pair"][i]
                lines.append(
                    f"    line ({e1}, {e2}) Gauss point {rows['point'][i]} "
                    f"{where(e1, rows['xi'][i])} / {where(e2, rows['eta'][i])}  "
                    f"η {rows['eta'][i]:+.4f}  ḡ {1e3 * rows['gap'][i]:+.4f} µm  "
                    f"w_l {rows['weight'][i]:.3f}  q {rows['force'][i] + 0.0:.7g} N/mm")
    return lines


def _merged(parts):
    """The rows of every rank in one dict, None when there are none."""
    parts = [p for p in parts if p is not None and p["pair"].size]
    if not parts:
        return None
    return {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}
