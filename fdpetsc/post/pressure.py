"""Average radial pressure against diameter for a structure in a tube (pressure.csv/png).

Per converged step, from results.h5's step attributes of the beam-to-surface Term
(fdpetsc/surface/term.py, ``TubeContact.radial_force_summary``): the total radial force
F_r = Σ_nodes |(I − e eᵀ) f| (the paper: "the in-plane radial force magnitude is evaluated at
each node and summed up"), the average pressure p = F_r / (2π r̄_i l_MC) ("divided by the
surface of the MC") and the tube's mean inner radius r̄_i. The diameter is that of the
structure's centrelines: d = 2 ρ̄, ρ̄ the mean distance of the end nodes of the braid (else
of all wires) from the tube axis — the diameter D of the Jedwab & Clerc model, whose radial
pressure p_JC(d) of the run's reference braid is written beside (NaN where d is outside the
model's range d < l_h / (π N)). Step 0 has no contact evaluation and is left out.
"""
import numpy as np

from fdpetsc.post.braid import jedwab_clerc_model
from fdpetsc.post.jedwab_clerc import mpa_to_mmhg
from fdpetsc.post.results import axial_coordinates
from fdpetsc.post.table import figure, write_csv

ATTRS = ("surface_total_radial_force", "surface_pressure", "surface_inner_radius_mean")


def jedwab_clerc_pressure(model, d):
    """p_JC(d) in MPa, NaN outside the model's diameter range."""
    d = np.asarray(d, dtype=float)
    ok = (d > 0) & (np.pi * d * model.turns < model.wire_length)
    out = np.full(d.shape, np.nan)
    out[ok] = model.radial_pressure(d[ok])
    return out


def pressure_response(results):
    """Per-step arrays (steps with the surface attributes), or None without tube contact."""
    if results.contact_surface() is None:
        return None
    start, direction = results.axis()
    nodes = results.braid_end_nodes() if results.has_braid else np.flatnonzero(results.is_end)
    rows = {k: [] for k in ("step", "load_factor", "diameter", "tube_inner_diameter",
                            "total_radial_force", "pressure")}
    for attrs, f in results.steps(("positions",)):
        if not all(k in attrs for k in ATTRS):
            continue
        _, _, rho = axial_coordinates(f["positions"][nodes], start, direction)
        rows["step"].append(int(attrs["step"]))
        rows["load_factor"].append(float(attrs["load_factor"]))
        rows["diameter"].append(2.0 * float(rho.mean()))
        rows["tube_inner_diameter"].append(2.0 * float(attrs["surface_inner_radius_mean"]))
        rows["total_radial_force"].append(float(attrs["surface_total_radial_force"]))
        rows["pressure"].append(float(attrs["surface_pressure"]))
    return {k: np.asarray(v) for k, v in rows.items()}


def write(out_dir, results):
    """pressure.csv and pressure.png; returns (files, summary), or the reason why not."""
    resp = pressure_response(results)
    if resp is None:
        return "no beam-to-surface contact (no tube)"
    if resp["step"].size == 0:
        return "no converged step after step 0 (the tube contact is evaluated from step 1)"
    cols = dict(resp)
    cols["pressure_mmHg"] = mpa_to_mmhg(resp["pressure"])
    model = jedwab_clerc_model(results.run.get("braid"))
    if model is not None:
        cols["pressure_jedwab_clerc"] = jedwab_clerc_pressure(model, resp["diameter"])
        cols["pressure_jedwab_clerc_mmHg"] = mpa_to_mmhg(cols["pressure_jedwab_clerc"])
    write_csv(out_dir, "pressure.csv", cols)
    with figure(out_dir, "pressure.png") as fig:
        ax = fig.add_subplot(1, 1, 1)
        ax.plot(resp["diameter"], cols["pressure_mmHg"], "-o", ms=3, label="fdpetsc")
        if model is not None:
            d = np.linspace(min(resp["diameter"].min(), model.D0), model.D0, 200)
            ax.plot(d, mpa_to_mmhg(jedwab_clerc_pressure(model, d)), "--",
                    label="Jedwab & Clerc (reference braid)")
        ax.set_xlabel("centreline diameter d [mm]")
        ax.set_ylabel("average radial pressure [mmHg]")
        ax.legend()
    summary = {"steps": int(resp["step"].size),
               "pressure_final": float(resp["pressure"][-1]),
               "pressure_final_mmHg": float(cols["pressure_mmHg"][-1]),
               "total_radial_force_final": float(resp["total_radial_force"][-1]),
               "diameter_final": float(resp["diameter"][-1]),
               "tube_inner_diameter_final": float(resp["tube_inner_diameter"][-1])}
    if model is not None:
        summary["pressure_jedwab_clerc_final"] = float(cols["pressure_jedwab_clerc"][-1])
    return ["pressure.csv", "pressure.png"], summary
