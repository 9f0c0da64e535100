"""Everything ``fdpetsc post DIR`` writes, and post.json with the key numbers.

Each product is written only when it applies to the run; post.json's ``skipped`` says why a
product is missing. Files and keys: docs/postprocessing.md.
"""
import json
import os

import numpy as np

from fdpetsc.post import braid, braid_samples, coverage, pitch, pressure, render, spacing, strain
from fdpetsc.post.results import Results


def write_all(out_dir):
    """Write the products and post.json; returns (files written, {product: reason skipped},
    notes)."""
    results = Results(out_dir)
    files, skipped, notes = [], {}, []
    out = {"steps": len(results.step_names)}
    if not results.step_names:
        skipped["all"] = "results.h5 holds no converged step"
        return _finish(out_dir, out, files, skipped, notes)

    def record(name, produced, reason=""):
        """``produced``: (files, summary), None (skipped for ``reason``) or the writer's own
        reason."""
        if produced is None or isinstance(produced, str):
            skipped[name] = produced or reason
            return
        names, summary = produced
        files.extend(names)
        out[name] = summary

    record("strain", strain.write(out_dir, results))
    record("braid", braid.write(out_dir, results), "no braid in this run")
    record("pressure", pressure.write(out_dir, results))
    if results.has_braid:
        samples, notes = braid_samples.collect(results)
        edges = braid_samples.common_edges(samples)
        b = results.run.get("braid")
        record("pitch", pitch.write(out_dir, samples, edges,
                                    b["pitch_angle_deg"] if b else None))
        record("spacing", spacing.write(out_dir, samples, edges, b))
        r_w = float(np.mean(results.reference["wire_radius"][results.braid_wires]))
        tube = results.contact_surface()
        record("coverage", coverage.write(out_dir, samples, edges, r_w, results.tube(), tube))
        if tube is None or tube["motion"].get("type") != "stepwise":
            skipped["coverage_segments"] = "no tube with a stepwise motion"
    else:
        for name in ("pitch", "spacing", "coverage"):
            skipped[name] = "no braid in this run"
    files.extend(render.write(out_dir))
    return _finish(out_dir, out, files, skipped, notes)


def _finish(out_dir, out, files, skipped, notes):
    out["skipped"] = skipped
    out["notes"] = notes
    out["files"] = files + ["post.json"]
    with open(os.path.join(out_dir, "post.json"), "w") as f:
        json.dump(_finite(out), f, indent=2, sort_keys=True, allow_nan=False)
        f.write("\n")
    return out["files"], skipped, notes


def _finite(v):
    """Plain JSON values: numpy scalars as Python numbers, NaN/inf as null."""
    if isinstance(v, dict):
        return {k: _finite(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_finite(x) for x in v]
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not np.isfinite(v):
        return None
    return v
