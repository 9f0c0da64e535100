"""Axial bins shared by the pitch angle, inter-wire distance and coverage curves.

One set of edges for every step of a run, so curves of different steps compare bin by bin.
The bins span the braid's axial extent over all steps; their number is the extent over two
axial crossing intervals (each bin holds about two crossing intervals of every wire, so its
mean w and β are cell averages), at most ``MAX_BINS``.
"""
import numpy as np

MAX_BINS = 40


def axial_edges(lo, hi, interval):
    """Edges of n equal bins on [lo, hi], n = round((hi − lo) / (2 interval)) in [1, MAX_BINS]
    (``interval``: typical axial distance of consecutive crossings; NaN/0 gives MAX_BINS)."""
    n = MAX_BINS if not interval > 0 else int(np.clip(round((hi - lo) / (2.0 * interval)), 1,
                                                      MAX_BINS))
    return np.linspace(lo, hi, n + 1)


def centres(edges):
    return 0.5 * (edges[1:] + edges[:-1])


def stats(X, values, edges):
    """Per bin: count, mean, min and max of ``values`` at axial positions X (NaN where a bin
    is empty; values outside the edges are left out)."""
    nb = edges.size - 1
    idx = np.searchsorted(edges, X, side="right") - 1
    idx[X == edges[-1]] = nb - 1  # the last bin is closed
    keep = (idx >= 0) & (idx < nb)
    idx, v = idx[keep], np.asarray(values, dtype=float)[keep]
    count = np.bincount(idx, minlength=nb)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.bincount(idx, weights=v, minlength=nb) / count
    lo = np.full(nb, np.inf)
    hi = np.full(nb, -np.inf)
    np.minimum.at(lo, idx, v)
    np.maximum.at(hi, idx, v)
    empty = count == 0
    lo[empty] = hi[empty] = np.nan
    return {"count": count, "mean": mean, "min": lo, "max": hi}


def shown_steps(samples):
    """First, middle and last step (those that differ)."""
    picks = sorted({0, len(samples) // 2, len(samples) - 1})
    return [samples[i] for i in picks]


def write_binned(out_dir, name, samples, edges, key, ylabel, reference=None):
    """NAME.csv (per step and bin: count, KEY_mean, KEY_min, KEY_max of the samples' ``KEY``
    values located at ``KEY_X``) and NAME.png (mean and min–max band of the shown steps,
    ``reference`` = (value, label) as a dashed line)."""
    from fdpetsc.post.table import figure, write_csv

    rows = {k: [] for k in ("step", "load_factor", "X", "count", f"{key}_mean", f"{key}_min",
                            f"{key}_max")}
    n = edges.size - 1
    for smp in samples:
        st = stats(smp[f"{key}_X"], smp[key], edges)
        rows["step"] += [smp["step"]] * n
        rows["load_factor"] += [smp["load_factor"]] * n
        rows["X"] += list(centres(edges))
        rows["count"] += list(st["count"])
        for k in ("mean", "min", "max"):
            rows[f"{key}_{k}"] += list(st[k])
    write_csv(out_dir, f"{name}.csv", rows)
    with figure(out_dir, f"{name}.png") as fig:
        ax = fig.add_subplot(1, 1, 1)
        for smp in shown_steps(samples):
            st = stats(smp[f"{key}_X"], smp[key], edges)
            line, = ax.plot(centres(edges), st["mean"], "-o", ms=3,
                            label=f"step {smp['step']} (λ = {smp['load_factor']:.3g})")
            ax.fill_between(centres(edges), st["min"], st["max"], alpha=0.2,
                            color=line.get_color())
        if reference is not None and reference[0] is not None:
            ax.axhline(reference[0], ls="--", color="k", lw=0.8, label=reference[1])
        ax.set_xlabel("axial position X [mm]")
        ax.set_ylabel(ylabel)
        ax.legend()
    return [f"{name}.csv", f"{name}.png"]
