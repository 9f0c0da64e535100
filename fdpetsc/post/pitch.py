"""Pitch angle β(X) of the braid wires from the current tangents.

β = arccos(|t · e| / |t|) is the angle between the wire tangent t and the braid axis e
(degrees, 0° along the axis; the paper's β_fd, "recalculated from the beam tangent vector
relative to the unit vector aligned with the cylindrical axis"). It is taken at the end
nodes of the braid wires, where t is the tangent DOF of the Hermite centerline (at middle
nodes results.h5 holds the reference tangent only), and located at the node's axial
coordinate X. pitch.csv: per step and axial bin the mean, min and max of β.
"""
import numpy as np

from fdpetsc.post import bins


def pitch_angles(tangents, direction):
    """β in degrees of tangents (n, 3) against the unit axis ``direction``."""
    t = np.asarray(tangents, dtype=float)
    c = np.abs(t @ direction) / np.linalg.norm(t, axis=1)
    return np.degrees(np.arccos(np.clip(c, 0.0, 1.0)))


def write(out_dir, samples, edges, beta_fd=None):
    """pitch.csv and pitch.png from the per-step samples (``braid_samples``); returns the
    file names and the summary (mean β of the first and last step)."""
    files = bins.write_binned(out_dir, "pitch", samples, edges, "beta", "pitch angle β [deg]",
                              (beta_fd, "scene β_fd"))
    first, last = samples[0], samples[-1]
    return files, {"beta_mean_initial_deg": float(np.mean(first["beta"])),
                   "beta_mean_final_deg": float(np.mean(last["beta"]))}
