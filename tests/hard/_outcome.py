"""Checks shared by the hard cases: every converged step is finite and readable, and a run
either reaches λ = 1 or stops cleanly (exit status 1, ``run.json`` status ``failed`` with a
message, every converged step kept on disk)."""
import math

import h5py
import numpy as np
import pytest

from tests.conftest import read_monitors, read_run


def read_steps(out_dir):
    """Every converged step of results.h5: attributes plus positions and tangents."""
    steps = []
    with h5py.File(out_dir / "results.h5") as h5:
        for name in sorted(h5["steps"]):
            group = h5["steps"][name]
            steps.append({"attrs": dict(group.attrs), "positions": group["positions"][()],
                          "tangents": group["tangents"][()],
                          "quaternions": group["quaternions"][()]})
    return steps


def reference(out_dir, key):
    with h5py.File(out_dir / "results.h5") as h5:
        return h5["reference"][key][()]


def assert_finite(out_dir):
    """Positions, tangents and triads of every step and every monitor value are finite."""
    for s in read_steps(out_dir):
        for key in ("positions", "tangents", "quaternions"):
            assert np.isfinite(s[key]).all(), (s["attrs"]["step"], key)
    for row in read_monitors(out_dir):
        assert all(math.isfinite(v) for v in row.values()), row


def assert_clean_stop(code, out_dir, stderr=""):
    """Exit 1 with the controller's explanation, and every converged step kept."""
    assert code == 1, stderr
    run = read_run(out_dir)
    assert run["status"] == "failed"
    assert "did not converge" in run["message"]
    steps = read_steps(out_dir)
    rows = read_monitors(out_dir)
    assert run["last_converged_step"] == steps[-1]["attrs"]["step"] == rows[-1]["step"]
    assert [s["attrs"]["step"] for s in steps] == list(range(len(steps)))
    lams = [s["attrs"]["load_factor"] for s in steps]
    assert [r["load_factor"] for r in rows] == pytest.approx(lams, rel=1e-11)  # 12 digits
    assert run["load_factor"] == pytest.approx(lams[-1], rel=1e-11) and lams[-1] < 1.0
    assert_finite(out_dir)
    return run


def assert_converged_or_clean_stop(code, out_dir, stderr=""):
    """λ = 1 reached, or a clean stop; returns run.json."""
    if code == 0:
        run = read_run(out_dir)
        assert run["status"] == "converged"
        assert read_monitors(out_dir)[-1]["load_factor"] == 1.0
        assert_finite(out_dir)
        return run
    return assert_clean_stop(code, out_dir, stderr)
