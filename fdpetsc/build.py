"""From a validated scene and its Model to the checks `fdpetsc check` reports and the Problem."""
import numpy as np

from fdpetsc.model import ModelError
from fdpetsc.problem import Problem
from fdpetsc.timers import Timers


def coupling_pairs(scene, model):
    """Per ``couplings[i]``: (pairs (k, 2) of end nodes, ε_CP, largest pair distance)."""
    from fdpetsc.coupling import coinciding_pairs

    lay, X = model.layout, model.kinematics.X
    out = []
    for i, c in enumerate(scene.couplings):
        where = f"couplings[{i}]"
        if c.between is not None:
            a, b = (model.node_sets[s] for s in c.between)
            a, b = a[lay.is_end[a]], b[lay.is_end[b]]
            if a.size != b.size:
                raise ModelError(f"{where}.between: sets {c.between[0]} and {c.between[1]} have "
                                 f"{a.size} and {b.size} end nodes; node i of one couples with "
                                 "node i of the other, so they must be equal")
            pairs = np.stack([a, b], axis=1)
        else:
            ends = np.concatenate([[lay.node_offset[w], lay.node_offset[w + 1] - 1]
                                   for w in range(model.n_wires)])
            try:
                local = coinciding_pairs(X[ends], None, c.tolerance)
            except ValueError as exc:
                raise ModelError(f"{where}.tolerance: {exc}; use a smaller tolerance") from exc
            if local.size == 0:
                d = np.linalg.norm(X[ends][:, None] - X[ends][None], axis=2)
                d[np.diag_indices_from(d)] = np.inf
                raise ModelError(f"{where}: no wire ends coincide within tolerance = "
                                 f"{c.tolerance:g} mm (the closest two are {d.min():.4g} mm apart)")
            pairs = ends[local]
        dist = np.linalg.norm(X[pairs[:, 0]] - X[pairs[:, 1]], axis=1)
        out.append((pairs, c.penalty, float(dist.max()) if dist.size else 0.0))
    return out


def check_model(scene, model):
    """Checks that need the discretized model (GeometryError on an interpenetrating braid)."""
    checks = {}
    if model.braid is not None:
        from fdpetsc.geometry.clearance import check_braid_clearance

        b = scene.braid
        crossings = check_braid_clearance(model.wires, b.wire_radius, amplitude=b.interweave.amplitude,
                                          allowed_overlap=b.interweave.allowed_overlap,
                                          n_if=b.interweave.every)
        checks["crossings"] = len(crossings)
        checks["clearance"] = (f"min {crossings.min_clearance:.4g} mm between crossing wires "
                               f"(d − 2 r_w, at {crossings.describe(crossings.argmin())})"
                               if len(crossings) else
                               "no crossing wires come within the clearance search distance")
    if scene.contact.beam_to_surface is not None:
        check_tube_encloses(scene, model, _tube(scene))
    for i, (pairs, _, dist) in enumerate(coupling_pairs(scene, model)):
        checks[f"couplings[{i}]"] = (f"{len(pairs)} node pairs, initially at most {dist:.4g} mm "
                                     "apart")
    return checks


def _tube(scene):
    """TubeContact of ``contact.beam_to_surface`` (ModelError naming a bad motion)."""
    from fdpetsc.surface.term import tube_from_scene

    bs = scene.contact.beam_to_surface
    try:
        return tube_from_scene(bs.surface, scene.surfaces[bs.surface], bs)
    except ValueError as exc:
        raise ModelError(str(exc)) from exc


def check_tube_encloses(scene, model, tube):
    """The tube holds the wires at λ = 0: the contact gap g (docs/surface.md) is ≥ 0 at every
    Gauss point within the tube's axial span, and at least one Gauss point is in it."""
    name = scene.contact.beam_to_surface.surface
    lay, kin = model.layout, model.kinematics
    elements = np.arange(lay.n_elements)
    _, _, info = tube.evaluate(kin.reference_centerline(elements), kin.l_e,
                               model.wire_radius[lay.elem_wire], 0.0)
    gap = info["gap"]
    where = f"surfaces.{name}"
    if np.isnan(gap).all():
        raise ModelError(f"{where}: no wire lies inside the tube (axis, length), so "
                         "contact.beam_to_surface would never act")
    e, g = np.unravel_index(np.nanargmin(gap), gap.shape)
    # Round-off allowance: a wire built exactly touching the wall may compute g = -1e-16.
    if gap[e, g] < -1e-9 * tube.inner_radius:
        w = lay.elem_wire[e]
        owner = "braid" if model.wire_family[w] else f"beams[{w}]"
        raise ModelError(f"{where}: does not enclose wire {model.wire_names[w]} ({owner}) "
                         f"at λ = 0: it reaches {-gap[e, g]:.4g} mm beyond the inner surface "
                         f"(inner_radius {tube.inner_radius:g} mm) at ξ = {info['X'][e, g]:.4g} "
                         f"mm along the axis ({int(np.sum(gap < 0))} Gauss points outside)")


def build_problem(comm, scene, model):
    """The Problem with exactly the Terms the scene calls for."""
    timers = Timers()
    rank = comm.getRank()
    terms = []
    contact = scene.contact
    if contact.beam_to_beam is not None:
        from fdpetsc.contact.term import BeamToBeamContact

        terms.append(BeamToBeamContact(model, rank, contact.beam_to_beam, comm, timers))
    if contact.beam_to_surface is not None:
        from fdpetsc.surface.term import BeamToSurfaceContact

        terms.append(BeamToSurfaceContact(model, rank, _tube(scene),
                                          contact.beam_to_surface.penalty, comm))
    if scene.couplings:
        from fdpetsc.coupling import PositionalCoupling

        for pairs, eps, _ in coupling_pairs(scene, model):
            terms.append(PositionalCoupling(model, rank, pairs, eps))
    stabilization = None
    if scene.solver.stabilization is not None:
        from fdpetsc.stabilization import ViscousStabilization

        st = scene.solver.stabilization
        stabilization = ViscousStabilization(model, rank, st.damping, comm,
                                             st.max_damping, st.damping_factor,
                                             st.pseudo_time, st.momentum)
    return Problem(comm, model, scene, extra_terms=terms, timers=timers,
                   stabilization=stabilization)
