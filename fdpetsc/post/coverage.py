"""Porosity and metal coverage ratio of the braid (the paper's eq. "mcr", after Shapiro et
al. 2014, Jeken-Rico et al. 2024, Bouillot et al. 2016):

    φ(β_fd) = (1 − 2 r_w / (w_fd sin 2β_fd))²,     MCR = 100 (1 − φ)   [%]

from the rhombic unit cell of four crossing wires: sides w_fd (wire length between
crossings), angle 2β_fd between the wires, wires of width 2 r_w. Where 2 r_w ≥ w sin 2β the
wires cover the whole cell, φ = 0 (the formula's square would grow again).

Evaluated from the mean pitch angle β (``pitch``) and mean inter-wire distance w
(``crossings``) of each axial bin (coverage.csv), of the whole braid (post.json), and, for a
tube with a ``stepwise`` motion, of each segment's plateau (coverage_segments.csv).
Shapiro et al.'s measured range for the Pipeline device, MCR ∈ [31, 41] %, is shaded in
coverage.png.
"""
import numpy as np

from fdpetsc.post import bins
from fdpetsc.post.table import figure, write_csv

#: Shapiro et al. (2014), metal coverage ratio of the deployed Pipeline device, %.
SHAPIRO_RANGE = (31.0, 41.0)


def porosity(r_w, w, beta_deg):
    """φ = (1 − 2 r_w / (w sin 2β))², 0 where the wires cover the cell (NaN stays NaN)."""
    a = 2.0 * r_w / (np.asarray(w, dtype=float) * np.sin(2.0 * np.radians(beta_deg)))
    return np.where(a < 1.0, (1.0 - a) ** 2, np.where(np.isnan(a), np.nan, 0.0))


def metal_coverage(phi):
    """MCR = 100 (1 − φ) in %."""
    return 100.0 * (1.0 - np.asarray(phi, dtype=float))


def segment_plateaus(motion, length):
    """Axial plateaus of a ``stepwise`` motion's segments (docs/surface.md): segment i holds
    its target radius between the transitions (width ΔX_trans, centred between adjacent
    centres, widened by the corner ``rounding`` on both sides) next to it, the first from
    X = 0, the last up to the tube length.
    Returns a list of dicts: ``segment`` (1-based), ``center``, ``radius``, ``X_lo``, ``X_hi``."""
    segs = sorted(motion["segments"], key=lambda s: s["center"])
    half = 0.5 * motion["transition"] + motion.get("rounding", 0.0)
    c = [s["center"] for s in segs]
    mids = [0.5 * (a + b) for a, b in zip(c[:-1], c[1:])]
    lo = [0.0] + [m + half for m in mids]
    hi = [m - half for m in mids] + [length]
    return [{"segment": i + 1, "center": s["center"], "radius": s["radius"], "X_lo": lo[i],
             "X_hi": hi[i]} for i, s in enumerate(segs)]


def _cell(r_w, beta, w):
    """Mean β, mean w, φ and MCR of a set of samples (NaN when one is empty)."""
    b = float(np.mean(beta)) if beta.size else np.nan
    ww = float(np.mean(w)) if w.size else np.nan
    phi = float(porosity(r_w, ww, b))
    return b, ww, phi, float(metal_coverage(phi))


def write(out_dir, samples, edges, r_w, tube=None, surface=None):
    """coverage.csv/png and, with a stepwise tube, coverage_segments.csv.

    ``tube`` — the ``TubeContact`` of the run (for r_i at the segment centres), ``surface`` —
    its run.json entry. Returns the file names and the summary."""
    n = edges.size - 1
    X = bins.centres(edges)
    rows = {k: [] for k in ("step", "load_factor", "X", "beta_mean", "w_mean", "porosity",
                            "MCR")}
    per_step = []
    for smp in samples:
        b = bins.stats(smp["beta_X"], smp["beta"], edges)["mean"]
        w = bins.stats(smp["w_X"], smp["w"], edges)["mean"]
        phi = porosity(r_w, w, b)
        rows["step"] += [smp["step"]] * n
        rows["load_factor"] += [smp["load_factor"]] * n
        rows["X"] += list(X)
        rows["beta_mean"] += list(b)
        rows["w_mean"] += list(w)
        rows["porosity"] += list(phi)
        rows["MCR"] += list(metal_coverage(phi))
        per_step.append(metal_coverage(phi))
    write_csv(out_dir, "coverage.csv", rows)
    files = ["coverage.csv", "coverage.png"]
    whole = [_cell(r_w, s["beta"], s["w"]) for s in (samples[0], samples[-1])]
    summary = {"r_w": r_w, "MCR_initial": whole[0][3], "MCR_final": whole[1][3],
               "porosity_initial": whole[0][2], "porosity_final": whole[1][2]}
    plateaus = None
    if surface is not None and surface["motion"].get("type") == "stepwise":
        plateaus = segment_plateaus(surface["motion"], surface["length"])
        summary["segments"] = _write_segments(out_dir, samples, plateaus, r_w, tube)
        files.append("coverage_segments.csv")
    with figure(out_dir, "coverage.png") as fig:
        ax = fig.add_subplot(1, 1, 1)
        ax.axhspan(*SHAPIRO_RANGE, color="tab:green", alpha=0.15,
                   label="Shapiro et al. 2014: [31, 41] %")
        index = {s["step"]: i for i, s in enumerate(samples)}
        for smp in bins.shown_steps(samples):
            ax.plot(X, per_step[index[smp["step"]]], "-o", ms=3,
                    label=f"step {smp['step']} (λ = {smp['load_factor']:.3g})")
        if plateaus:
            for p in summary["segments"]:
                ax.hlines(p["MCR_final"], p["X_lo"], p["X_hi"], colors="k", lw=2)
            for a, b in zip(plateaus[:-1], plateaus[1:]):  # the transitions' middles
                ax.axvline(0.5 * (a["center"] + b["center"]), ls="--", color="gray", lw=0.8)
            ax.plot([], [], "k-", lw=2, label="segment plateaus, last step")
        ax.set_xlabel("axial position X [mm]")
        ax.set_ylabel("metal coverage ratio MCR [%]")
        ax.legend(fontsize=8)
    return files, summary


def segment_rows(samples, plateaus, r_w, tube):
    """Per step and stepwise segment (its plateau [X_lo, X_hi]): r_i at the centre, the mean
    braid radius, β, w, porosity and MCR of the samples inside; returns (rows, per-segment
    values of the first and last step)."""
    keys = ("step", "load_factor", "segment", "center", "target_radius", "X_lo", "X_hi",
            "inner_radius", "braid_radius", "beta_mean", "w_mean", "porosity", "MCR")
    rows = {k: [] for k in keys}
    last = {}
    for smp in samples:
        for p in plateaus:
            inside_b = (smp["beta_X"] >= p["X_lo"]) & (smp["beta_X"] <= p["X_hi"])
            inside_w = (smp["w_X"] >= p["X_lo"]) & (smp["w_X"] <= p["X_hi"])
            b, w, phi, mcr = _cell(r_w, smp["beta"][inside_b], smp["w"][inside_w])
            rho = float(np.mean(smp["rho"][inside_b])) if inside_b.any() else np.nan
            r_i = float(tube.radius(np.array([p["center"]]), smp["load_factor"])[0])
            values = (smp["step"], smp["load_factor"], p["segment"], p["center"], p["radius"],
                      p["X_lo"], p["X_hi"], r_i, rho, b, w, phi, mcr)
            for k, v in zip(keys, values):
                rows[k].append(v)
            entry = last.setdefault(p["segment"], dict(p, MCR_initial=mcr))
            entry.update(MCR_final=mcr, beta_final=b, w_final=w, braid_radius_final=rho,
                         inner_radius_final=r_i)
    return rows, [last[p["segment"]] for p in plateaus]


def segment_mcr(results):
    """MCR [%] of every stepwise segment at the last converged step of ``results`` (segment
    order), the paper's per-segment measure; ValueError without a stepwise tube."""
    from fdpetsc.post import braid_samples

    surface = results.contact_surface()
    if surface is None or surface["motion"].get("type") != "stepwise":
        raise ValueError("the run has no tube with a stepwise motion")
    samples, _ = braid_samples.collect(results, last_only=True)
    r_w = float(np.mean(results.reference["wire_radius"][results.braid_wires]))
    plateaus = segment_plateaus(surface["motion"], surface["length"])
    _, last = segment_rows(samples, plateaus, r_w, results.tube())
    return [p["MCR_final"] for p in last]


def _write_segments(out_dir, samples, plateaus, r_w, tube):
    """coverage_segments.csv; returns the per-segment values of the first and last step."""
    rows, last = segment_rows(samples, plateaus, r_w, tube)
    write_csv(out_dir, "coverage_segments.csv", rows)
    return last
