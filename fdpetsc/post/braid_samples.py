"""Per-step geometric samples of a braid, shared by the pitch, spacing and coverage curves:
the pitch angle β at every braid end node (``pitch``) and the inter-wire distance w of every
pair of consecutive crossings (``crossings``), each with its axial coordinate X about the
axis of ``Results.axis`` (the contacted tube's, else the braid's z axis)."""
import numpy as np

from fdpetsc.post import bins
from fdpetsc.post.crossings import FoldedWire, step_spacing
from fdpetsc.post.pitch import pitch_angles
from fdpetsc.post.results import axial_coordinates


def collect(results, per_element=16, last_only=False):
    """(samples, notes): one dict per converged step (only the last with ``last_only``) with
    ``step``, ``load_factor``,
    ``beta_X``, ``beta`` (deg), ``rho`` (node distance from the axis), ``w_X``, ``w``,
    ``w_span`` (axial distance of the two crossings) and ``crossings`` (count; w arrays are
    empty and a note says why when a wire folds back along the axis)."""
    start, direction = results.axis()
    nodes = results.braid_end_nodes()
    samples, notes = [], []
    for attrs, f in results.steps(("positions", "tangents"), last_only):
        X, _, rho = axial_coordinates(f["positions"][nodes], start, direction)
        smp = {"step": int(attrs["step"]), "load_factor": float(attrs["load_factor"]),
               "beta_X": X, "beta": pitch_angles(f["tangents"][nodes], direction), "rho": rho,
               "w_X": np.zeros(0), "w": np.zeros(0), "w_span": np.zeros(0), "crossings": 0}
        try:
            c, w = step_spacing(results, f, per_element)
            smp.update(w_X=w["X"], w=w["w"], w_span=w["span"], crossings=int(c["X"].size))
        except FoldedWire as exc:
            notes.append(f"step {smp['step']}: {exc}, no crossings evaluated")
        samples.append(smp)
    return samples, notes


def common_edges(samples):
    """Axial bin edges over the braid's extent in all steps (``bins.axial_edges``), sized by
    the median axial crossing interval of the first step that has crossings."""
    lo = min(float(s["beta_X"].min()) for s in samples)
    hi = max(float(s["beta_X"].max()) for s in samples)
    spans = [s["w_span"] for s in samples if s["w_span"].size]
    return bins.axial_edges(lo, hi, float(np.median(spans[0])) if spans else np.nan)
