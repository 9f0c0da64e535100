"""Inter-wire distance w(X) per step (spacing.csv, spacing.png): the wire length between
consecutive crossings (``crossings``), binned by the mean axial position of its two
crossings; beside it the parametric braid's Δσ = π r_fd / (n_w sin β_fd) (helical arc
length between crossings of the unmodulated helix, fdpetsc/geometry/braid.py)."""
import numpy as np

from fdpetsc.post import bins


def reference_spacing(braid):
    """Δσ of the run's braid (the ``braid`` entry of run.json), or None."""
    if not braid:
        return None
    return float(np.pi * braid["radius"]
                 / (braid["wires_per_family"] * np.sin(np.radians(braid["pitch_angle_deg"]))))


def write(out_dir, samples, edges, braid=None):
    """Returns the file names and the summary (mean w and crossing count, first/last step)."""
    ref = reference_spacing(braid)
    files = bins.write_binned(out_dir, "spacing", samples, edges, "w",
                              "inter-wire distance w [mm]", (ref, "π r_fd / (n_w sin β_fd)"))
    first, last = samples[0], samples[-1]
    return files, {
        "w_mean_initial": _mean(first["w"]), "w_mean_final": _mean(last["w"]),
        "crossings_initial": first["crossings"], "crossings_final": last["crossings"],
        "w_reference": ref}


def _mean(a):
    return float(np.mean(a)) if a.size else None
