"""Rotations beyond π in one load increment.

A cantilever (L = 1, EI = 1, 16 elements) is rolled up either by a prescribed tip rotation
θ about z or by a dead tip moment M about z. The inextensible elastica is then an arc of
uniform curvature κ = θ/L resp. M/EI (tests/references/elastica.py): tip at
(sin κ/κ, (1 − cos κ)/κ), tip tangent at angle κ, support moments ±EI κ.
"""
import math

import numpy as np
import pytest

from tests.beam.test_mechanics import cantilever
from tests.beam.test_prescribed_rotation import rotated_tip_scene
from tests.conftest import read_monitors, read_run, run_cli, run_inprocess, write_scene
from tests.hard._outcome import assert_converged_or_clean_stop, read_steps
from tests.references.elastica import cantilever_end_moment


def arc_tip(kappa):
    return np.array([math.sin(kappa) / kappa, (1.0 - math.cos(kappa)) / kappa])


@pytest.mark.parametrize("theta,steps", [(1.5 * math.pi, 1), (3.0 * math.pi, 2)])
def test_prescribed_rotation_beyond_pi_per_increment(tmp_path, theta, steps):
    path = write_scene(tmp_path, rotated_tip_scene(theta, steps))
    code = run_inprocess("run", path)
    assert_converged_or_clean_stop(code, tmp_path / "out")
    for row in read_monitors(tmp_path / "out")[1:]:
        k = row["load_factor"] * theta
        tip = np.array([1.0 + row["tip.x"], row["tip.y"]])
        assert np.linalg.norm(tip - arc_tip(k)) < 2e-3, (row["load_factor"], tip, arc_tip(k))
        assert row["tip_moment.z"] == pytest.approx(k, rel=1e-3)


def test_prescribed_rotation_beyond_pi_two_ranks(tmp_path):
    """The same 1.5π increment under mpirun -n 2 (the beam on rank 0, rank 1 idle)."""
    theta = 1.5 * math.pi
    path = write_scene(tmp_path, rotated_tip_scene(theta, 1))
    r = run_cli(["run", path], ranks=2)
    info = assert_converged_or_clean_stop(r.returncode, tmp_path / "out", r.stderr)
    assert r.returncode == 0 and info["ranks"] == 2
    rows = read_monitors(tmp_path / "out")
    assert rows[-1]["load_factor"] == 1.0
    for row in rows[1:]:
        k = row["load_factor"] * theta
        tip = np.array([1.0 + row["tip.x"], row["tip.y"]])
        assert np.linalg.norm(tip - arc_tip(k)) < 2e-3, (row["load_factor"], tip, arc_tip(k))


@pytest.mark.parametrize("turns", [1.0, 1.5])
def test_dead_end_moment_beyond_pi_in_one_increment(tmp_path, turns):
    """M = 2π·turns requested in one increment (tip rotation 2π or 3π): Newton cannot take it
    from the straight state; the controller must cut and still land on the circle."""
    M = 2.0 * math.pi * turns
    path = write_scene(tmp_path, cantilever(16, moment=M, steps=1, max_step=1.0))
    code = run_inprocess("run", path)
    run = assert_converged_or_clean_stop(code, tmp_path / "out")
    assert code == 0 and run["cut_steps"] >= 1
    for s in read_steps(tmp_path / "out")[1:]:
        lam = s["attrs"]["load_factor"]
        ref = cantilever_end_moment(M * lam, 1.0, 1.0)
        tip = s["positions"][-1, :2]
        assert np.linalg.norm(tip - np.asarray(ref.position)[:2]) < 2e-3, (lam, tip)
        t = s["tangents"][-1, :2] / np.linalg.norm(s["tangents"][-1, :2])
        assert t == pytest.approx([math.cos(M * lam), math.sin(M * lam)], abs=2e-3)
    assert read_run(tmp_path / "out")["mallocs"] == 0


@pytest.mark.parametrize("dlam", [0.3, 0.5, 2.0 / 3.0, 0.95, -0.6])
def test_prescribed_increment_is_the_rotation_vector_nearest_the_path(dlam):
    """Dirichlet.targets for θ = 3π about a skew axis, from λ_n = 0.1 to λ_n + Δλ: on the
    path (Λ_n = exp(λ_nθ) Λ_0) exactly Δλ θ, up to 2.85π and through |Δλ θ| = 2π; 1e-3 rad
    off it the rotation vector of exp(λθ) Λ_0 Λ_nᵀ nearest Δλ θ, against SciPy's rotation
    vector (|·| ≤ π) shifted by every 2πk along its axis (near |Δλ θ| = 2π that rotation is
    close to the identity and its nearest vector lies along its own axis, not along θ)."""
    from scipy.spatial.transform import Rotation

    from fdpetsc.assembly import Dirichlet

    def wxyz(r):
        return r.as_quat()[[3, 0, 1, 2]]

    axis = np.array([1.0, -2.0, 2.0]) / 3.0
    theta, lam_n = 3.0 * math.pi * axis, 0.1
    lam = lam_n + dlam
    dirichlet = Dirichlet(np.arange(3), np.zeros(3), np.array([0]), np.array([[0, 1, 2]]),
                          theta[None])
    L0 = Rotation.from_rotvec([0.3, 0.2, -0.7])
    on_path = Rotation.from_rotvec(lam_n * theta) * L0
    got = dirichlet.targets(lam, wxyz(L0)[None], wxyz(on_path)[None], lam_n)
    np.testing.assert_array_equal(got, (lam - lam_n) * theta)

    off_path = Rotation.from_rotvec([4e-4, -8e-4, 4e-4]) * on_path
    got = dirichlet.targets(lam, wxyz(L0)[None], wxyz(off_path)[None], lam_n)
    target = Rotation.from_rotvec(lam * theta) * L0 * off_path.inv()
    psi0 = target.as_rotvec()
    candidates = [psi0 + 2.0 * math.pi * k * psi0 / np.linalg.norm(psi0) for k in range(-3, 4)]
    nearest = min(candidates, key=lambda c: np.linalg.norm(c - dlam * theta))
    np.testing.assert_allclose(got, nearest, atol=1e-12)
    assert (Rotation.from_rotvec(got) * target.inv()).magnitude() < 1e-12
