"""Braid response from an output directory: length, diameter envelope, axial force per step.

Read only from ``results.h5`` (post-processing never re-runs a simulation):

- length L = mean axial position of the wire ends at the far end (z = l_fd) minus that at the
  near end (z = 0);
- diameter envelope (the paper's Sec. "Tensile test case"): the nodes initially in the axial
  window [42.75, 43.75] mm (scaled with l_fd / 87.5 for other braids), D = 2 × their distance
  from the axis; min, mean and max over the nodes;
- axial force F = Σ of the axial reaction forces at the far end's wire ends;
- the Jedwab & Clerc helical-spring model at the same lengths (``jedwab_clerc``), built from
  the reference braid (wires per family, turns, D0, L0, wire diameter) and the material E, G
  stored by the run.
"""
import numpy as np

from fdpetsc.post.jedwab_clerc import JedwabClercStent
from fdpetsc.post.table import figure, write_csv

WINDOW = (42.75, 43.75)  # mm, for the paper's l_fd = 87.5
PAPER_LENGTH = 87.5


def braid_response(results):
    """Per-step arrays of the braid (dict of 1D arrays), or None when the run has no braid."""
    if not results.has_braid:
        return None
    X = results.reference["positions"]
    braid_nodes = np.flatnonzero(results.wire_family[results.node_wire] != 0)
    z0 = X[braid_nodes, 2]
    l_fd = z0.max() - z0.min()
    lo, hi = (w * l_fd / PAPER_LENGTH for w in WINDOW)
    window = braid_nodes[(z0 >= lo) & (z0 <= hi)]
    near = braid_nodes[np.isclose(z0, z0.min())]
    far = braid_nodes[np.isclose(z0, z0.max())]
    rows = {k: [] for k in ("step", "load_factor", "length", "d_min", "d_mean", "d_max",
                            "axial_force")}
    for attrs, f in results.steps(("positions", "reaction_force")):
        x = f["positions"]
        d = 2.0 * np.linalg.norm(x[window, :2], axis=1)
        rows["step"].append(int(attrs["step"]))
        rows["load_factor"].append(float(attrs["load_factor"]))
        rows["length"].append(float(x[far, 2].mean() - x[near, 2].mean()))
        rows["d_min"].append(float(d.min()))
        rows["d_mean"].append(float(d.mean()))
        rows["d_max"].append(float(d.max()))
        rows["axial_force"].append(float(f["reaction_force"][far, 2].sum()))
    return {k: np.asarray(v) for k, v in rows.items()}


def jedwab_clerc_model(braid):
    """The J&C model of the run.json ``braid`` entry (the run's reference braid), or None."""
    if not braid:
        return None
    return JedwabClercStent.from_length(
        braid["wires_per_family"], braid["turns"], 2.0 * braid["radius"], braid["length"],
        2.0 * braid["wire_radius"], braid["E"], braid["G"])


def write(out_dir, results):
    """braid.csv and braid.png; returns (files, summary), or None when the run has no braid."""
    resp = braid_response(results)
    if resp is None:
        return None
    model = jedwab_clerc_model(results.run.get("braid"))
    cols = dict(resp)
    if model is not None:
        cols["d_jedwab_clerc"] = model.diameter(resp["length"])
        cols["axial_force_jedwab_clerc"] = model.axial_force(resp["length"])
    write_csv(out_dir, "braid.csv", cols)
    with figure(out_dir, "braid.png", size=(10, 4)) as fig:
        a, b = fig.subplots(1, 2)
        L = resp["length"]
        a.fill_between(L, resp["d_min"], resp["d_max"], alpha=0.3, label="fdpetsc envelope")
        a.plot(L, resp["d_mean"], label="fdpetsc mean")
        b.plot(L, resp["axial_force"], label="fdpetsc")
        if model is not None:
            a.plot(L, cols["d_jedwab_clerc"], "--", label="Jedwab & Clerc")
            b.plot(L, cols["axial_force_jedwab_clerc"], "--", label="Jedwab & Clerc")
        a.set_xlabel("length [mm]")
        a.set_ylabel("diameter [mm]")
        b.set_xlabel("length [mm]")
        b.set_ylabel("axial force [N]")
        for ax in (a, b):
            ax.legend()
    summary = {k: float(resp[k][-1]) for k in ("length", "d_min", "d_mean", "d_max",
                                                "axial_force")}
    return ["braid.csv", "braid.png"], summary
