"""The coarse variants of the paper's three cases (cases/*/*_coarse.yaml), each run once on
two ranks through the CLI and post-processed with ``fdpetsc post``.

Acceptance (issue 6; the tolerances are the ones docs/validation.md states):
- tensile: the braid diameter decreases monotonically with the length and stays within
  JC_DIAMETER_TOL of the Jedwab & Clerc helical-spring model; the axial force grows with the
  elongation;
- crimping: the average radial pressure grows as the diameter shrinks, once the tube holds
  the braid (pressure above 1 % of its final value);
- stepwise: the MCR is computed for every segment at every step, and at λ = 1 the tube holds
  each segment of the braid at its target radius R: the mean centerline radius of its nodes
  lies between R − 4 r_w (inner layer pressed onto the outer one) and R − r_w (outer layer
  at the wall);
- every case: no wire passes through another at any converged step (minimum contact gap
  ≥ −0.1 r_w) and the run reaches λ = 1.
"""
import csv
import json
import os

import h5py
import numpy as np
import pytest

from tests.conftest import ROOT, read_run, run_cli

JC_DIAMETER_TOL = 0.10  # relative, over the whole stretch (docs/validation.md)
CASES = {name: os.path.join(ROOT, "cases", name, f"{name}_coarse.yaml")
         for name in ("tensile", "crimping", "stepwise")}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Output directories of the three coarse cases, run lazily on two ranks."""
    done = {}

    def get(name):
        if name not in done:
            out = tmp_path_factory.mktemp(name) / "out"
            res = run_cli(["run", CASES[name], "--out", str(out)], ranks=2, timeout=1500)
            assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
            post = run_cli(["post", str(out)])
            assert post.returncode == 0, post.stderr
            done[name] = out
        return done[name]

    return get


def _csv(path):
    with open(path) as f:
        return [{k: float(v) if v not in ("", "nan") else np.nan for k, v in r.items()}
                for r in csv.DictReader(f)]


def _min_gaps_over_radius(out):
    """Smallest wire–wire contact gap of each converged step divided by the wire radius."""
    with h5py.File(out / "results.h5") as h5:
        r_w = float(h5["reference"]["wire_radius"][()].min())
        return np.array([h5["steps"][s].attrs["contact_min_gap"] for s in sorted(h5["steps"])
                         if "contact_min_gap" in h5["steps"][s].attrs]) / r_w


@pytest.mark.parametrize("name", sorted(CASES))
def test_case_reaches_the_end_without_wires_passing_each_other(runs, name):
    out = runs(name)
    info = read_run(out)
    assert info["status"] == "converged" and info["load_factor"] == 1.0
    assert info["ranks"] == 2 and info["mallocs"] == 0
    gaps = _min_gaps_over_radius(out)
    assert gaps.size == info["steps"] and np.all(gaps >= -0.1), gaps.min()


def test_tensile_diameter_follows_jedwab_clerc_and_force_grows(runs):
    rows = _csv(runs("tensile") / "braid.csv")
    L = np.array([r["length"] for r in rows])
    d = np.array([r["d_mean"] for r in rows])
    d_jc = np.array([r["d_jedwab_clerc"] for r in rows])
    F = np.array([r["axial_force"] for r in rows])
    assert L[-1] == pytest.approx(150.0, abs=1e-6)
    assert np.all(np.diff(L) > 0) and np.all(np.diff(d) < 0)
    assert np.all(np.abs(d - d_jc) <= JC_DIAMETER_TOL * d_jc), np.abs(d / d_jc - 1).max()
    assert np.all(np.diff(F) > 0) and F[0] == 0.0


def test_crimping_pressure_grows_as_the_diameter_shrinks(runs):
    rows = _csv(runs("crimping") / "pressure.csv")
    p_max = max(r["pressure"] for r in rows)
    # Once the tube holds the braid: while the first wires touch (pressure below 1 % of the
    # final one, ~1e-5 MPa) the contact moves between them and the mean pressure can dip.
    rows = [r for r in rows if r["pressure"] > 0.01 * p_max]
    assert len(rows) >= 20
    D = np.array([r["diameter"] for r in rows])
    p = np.array([r["pressure"] for r in rows])
    order = np.argsort(-D)
    assert np.all(np.diff(D[order]) < 0) and np.all(np.diff(p[order]) > 0)


def test_stepwise_mcr_of_every_segment_and_braid_held_at_the_segment_radii(runs):
    out = runs("stepwise")
    rows = _csv(out / "coverage_segments.csv")
    info = read_run(out)
    segments = sorted({r["segment"] for r in rows})
    assert segments == [1.0, 2.0, 3.0]
    assert len(rows) == 3 * (info["steps"] + 1)
    assert all(0.0 < r["MCR"] < 100.0 for r in rows)
    r_w = json.load(open(out / "post.json"))["coverage"]["r_w"]
    final = [r for r in rows if r["load_factor"] == 1.0]
    assert len(final) == 3
    for r in final:
        R = r["target_radius"]
        assert r["inner_radius"] == pytest.approx(R, abs=1e-12)
        assert R - 4 * r_w <= r["braid_radius"] <= R - r_w, r
