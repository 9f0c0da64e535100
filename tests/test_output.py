"""Output of a run (DESIGN.md "Output contract", docs/output.md): monitors.csv, run.json,
results.h5, fields.pvd + VTU.

The run is a cantilever (EI = 1, L = 1, L/R = 100) with a small tip load P in the linear
range, so every written number has a closed form (Timoshenko beam): deflection
λ P (s² (3L − s) / 6EI + s / GA) (exact for cubic Hermite elements), triad rotation
λ P s (2L − s) / 2EI about −z, root reaction λ P along +y. Forces are resolved to about
ε_mach EA √n (the solver's residual floor), ~1e-9 N here, 1e-6 of P.
"""
import csv
import math
import os

import h5py
import numpy as np
import pytest

from tests.conftest import read_monitors, read_run, run_inprocess, write_scene

L, R = 1.0, 1.0e-2
E = 1.0 / (math.pi * R**4 / 4.0)  # EI = 1
GA = E / 2.0 * math.pi * R**2  # ν = 0, shear correction 1
P = 1.0e-3  # P L² / EI = 1e-3: geometric nonlinearity ~1e-7 relative


def deflection(s, lam):
    return -lam * P * (s**2 * (3 * L - s) / 6.0 + s / GA)
N_EL = 4


def cantilever(out="out", vtu=True, every=1, hdf5=None):
    output = {"dir": out, "vtu": vtu, "every": every,
              "monitors": [{"name": "tip", "set": "tip", "quantity": "displacement"},
                           {"name": "root", "set": "root", "quantity": "reaction_force"},
                           {"name": "tiprot", "set": "tip", "quantity": "rotation_vector"},
                           {"name": "tippos", "set": "tip", "quantity": "position"}]}
    if hdf5 is not None:
        output["hdf5"] = hdf5
    return {
        "beams": [{"name": "bar", "curve": {"type": "line", "start": [0, 0, 0], "end": [L, 0, 0]},
                   "elements": N_EL, "section": {"radius": R}, "material": {"E": E, "nu": 0.0}}],
        "node_sets": {"root": {"beam": "bar", "at": "start"}, "tip": {"beam": "bar", "at": "end"}},
        "boundary": [{"set": "root", "fix": "all"}],
        "loads": [{"set": "tip", "force": [0.0, -P, 0.0]}],
        "solver": {"steps": 3, "grow_factor": 1.0},  # λ = 1/3, 2/3, 1
        "output": output,
    }


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("cantilever")
    assert run_inprocess("run", write_scene(d, cantilever())) == 0
    return d / "out"


LAMBDAS = [0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0]
N_NODES = 2 * N_EL + 1


def test_monitors_csv(run_dir):
    with open(run_dir / "monitors.csv") as f:
        header = next(csv.reader(f))
    assert header == ["step", "load_factor", "newton_iterations", "wall_s",
                      "tip.x", "tip.y", "tip.z", "root.x", "root.y", "root.z",
                      "tiprot.x", "tiprot.y", "tiprot.z", "tippos.x", "tippos.y", "tippos.z"]
    rows = read_monitors(run_dir)
    assert [r["step"] for r in rows] == [0, 1, 2, 3]
    assert [r["load_factor"] for r in rows] == pytest.approx(LAMBDAS, abs=1e-12)
    assert rows[0]["newton_iterations"] == 0 and all(r["newton_iterations"] >= 1 for r in rows[1:])
    for lam, r in zip(LAMBDAS, rows):
        assert r["tip.y"] == pytest.approx(deflection(L, lam), rel=1e-5, abs=1e-14)
        assert abs(r["tip.x"]) < 1e-7 and r["tip.z"] == 0.0  # shortening ~ (λP)²/15, planar
        assert r["root.y"] == pytest.approx(lam * P, rel=1e-5, abs=1e-14)  # balances the tip load
        assert abs(r["root.x"]) < 1e-5 * P and r["root.z"] == 0.0
        assert r["tiprot.z"] == pytest.approx(-lam * P * L**2 / 2.0, rel=1e-5, abs=1e-14)
        assert r["tippos.x"] == pytest.approx(L + r["tip.x"], abs=1e-11)  # 12 digits written
        assert r["tippos.y"] == pytest.approx(r["tip.y"], rel=1e-11)


def test_run_json(run_dir):
    run = read_run(run_dir)
    for key in ("dofs", "nodes", "elements", "ranks", "steps", "cut_steps", "newton_iterations",
                "wall_s", "status"):
        assert key in run, key
    assert run["dofs"] == 12 * N_EL + 9 and run["nodes"] == N_NODES and run["elements"] == N_EL
    assert run["ranks"] == 1
    assert run["steps"] == 3 and run["cut_steps"] == 0
    assert run["status"] == "converged"
    assert "message" not in run
    rows = read_monitors(run_dir)
    assert run["newton_iterations"] == sum(r["newton_iterations"] for r in rows)
    wall = run["wall_s"]
    assert {"assembly", "contact_search", "linear_solve", "output", "total"} <= set(wall)
    assert all(v >= 0.0 for v in wall.values())
    assert wall["total"] >= wall["assembly"] and wall["total"] >= wall["output"] > 0.0
    assert wall["contact_search"] == 0.0  # no contact in this scene: no search
    assert wall["step_limits"] == 0.0  # no solver.max_increment or gap limit: no pre-check
    # Exclusive phases: together at most the run's wall time.
    assert sum(v for k, v in wall.items() if k != "total") <= wall["total"]
    assert run["mallocs"] == 0


def test_results_h5(run_dir):
    with h5py.File(run_dir / "results.h5", "r") as h5:
        assert sorted(h5) == ["reference", "steps"]
        assert sorted(h5["steps"]) == ["000000", "000001", "000002", "000003"]
        ref = h5["reference"]
        X = ref["positions"][()]
        assert X.shape == (N_NODES, 3)
        assert np.allclose(X[:, 0], np.linspace(0.0, L, N_NODES)) and np.allclose(X[:, 1:], 0.0)
        assert ref["elements"][()].tolist() == [[0, 2, 1], [2, 4, 3], [4, 6, 5], [6, 8, 7]]
        assert ref["is_end"][()].tolist() == [1, 0] * N_EL + [1]
        assert ref["wire_names"][()].tolist() == [b"bar"]
        assert ref["wire_radius"][()].tolist() == [R]
        assert ref["wire_family"][()].tolist() == [0]
        for i, lam in enumerate(LAMBDAS):
            g = h5["steps"][f"{i:06d}"]
            assert g.attrs["step"] == i
            assert g.attrs["load_factor"] == pytest.approx(lam, abs=1e-12)
            for key in ("positions", "displacement", "quaternions", "tangents", "rotation_vector",
                        "reaction_force"):
                assert key in g, key
            x, q, f = g["positions"][()], g["quaternions"][()], g["reaction_force"][()]
            assert x.shape == (N_NODES, 3) and q.shape == (N_NODES, 4) and f.shape == (N_NODES, 3)
            assert np.allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
            # Timoshenko deflection along the beam, middle nodes too.
            s = X[:, 0]
            assert np.allclose(x[:, 1], deflection(s, lam), rtol=0, atol=1e-5 * P * L**3 / 3)
            assert np.allclose(g["displacement"][()], x - X, atol=1e-15)
            # Reactions: +λP ŷ at the clamped root, zero (equilibrium) at the free interior
            # nodes (the loaded tip: test_reaction_at_the_loaded_free_tip_is_zero).
            assert f[0] == pytest.approx([0.0, lam * P, 0.0], abs=1e-5 * P)
            assert np.allclose(f[1:-1], 0.0, rtol=0, atol=1e-5 * P)
            # Triad rotation relative to the reference: angle λ P s (2L − s) / 2EI about −z.
            q_rel = _qmul(q, _qconj(ref["quaternions"][()]))
            angle = 2.0 * np.arctan2(q_rel[:, 3], q_rel[:, 0])
            assert np.allclose(angle, -lam * P * s * (2 * L - s) / 2.0, rtol=0, atol=1e-6 * P)
            assert np.allclose(q_rel[:, 1:3], 0.0, atol=1e-12)


def test_reaction_at_the_loaded_free_tip_is_zero(run_dir):
    """reaction_force is f_int − λ f_ext at the step's own λ: zero at a loaded free node."""
    with h5py.File(run_dir / "results.h5", "r") as h5:
        for i in range(1, 4):
            f_tip = h5["steps"][f"{i:06d}"]["reaction_force"][N_NODES - 1]
            assert np.allclose(f_tip, 0.0, rtol=0, atol=1e-5 * P), (i, f_tip)


def _qmul(a, b):
    w1, x1, y1, z1 = a.T
    w2, x2, y2, z2 = b.T
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], axis=1)


def _qconj(q):
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def test_h5_agrees_with_monitors(run_dir):
    rows = read_monitors(run_dir)
    with h5py.File(run_dir / "results.h5", "r") as h5:
        for r in rows:
            g = h5["steps"][f"{int(r['step']):06d}"]
            assert g["displacement"][N_NODES - 1] == pytest.approx([r["tip.x"], r["tip.y"], r["tip.z"]], abs=1e-12)
            assert g["reaction_force"][0] == pytest.approx([r["root.x"], r["root.y"], r["root.z"]], abs=1e-12)
            assert g["rotation_vector"][N_NODES - 1] == pytest.approx(
                [r["tiprot.x"], r["tiprot.y"], r["tiprot.z"]], abs=1e-12)


def test_vtu_and_pvd(run_dir):
    import meshio

    vtus = sorted(f for f in os.listdir(run_dir) if f.endswith(".vtu"))
    assert vtus == [f"fields_{i:06d}.vtu" for i in range(4)]
    with open(run_dir / "fields.pvd") as f:
        pvd = f.read()
    for i, lam in enumerate(LAMBDAS):
        assert f'timestep="{lam:.12g}"' in pvd and f'file="fields_{i:06d}.vtu"' in pvd
    mesh = meshio.read(run_dir / "fields_000003.vtu")
    assert mesh.points.shape == (N_NODES, 3)
    assert mesh.cells[0].type == "line" and mesh.cells[0].data.shape == (2 * N_EL, 2)
    # Consecutive wire nodes joined: the segments cover 0-1, 1-2, …, 7-8.
    assert sorted(map(tuple, np.sort(mesh.cells[0].data, axis=1).tolist())) == [(i, i + 1) for i in range(8)]
    assert mesh.points[-1, 1] == pytest.approx(deflection(L, 1.0), rel=1e-5)
    pd = mesh.point_data
    assert np.all(pd["wire"] == 0) and np.all(pd["family"] == 0) and np.allclose(pd["radius"], R)
    for key in ("displacement", "quaternions", "reaction_force"):
        assert key in pd, key


def test_vtu_every_n_steps_and_off(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir(), b.mkdir()
    assert run_inprocess("run", write_scene(a, cantilever(every=2))) == 0
    assert sorted(f for f in os.listdir(a / "out") if f.endswith(".vtu")) == ["fields_000000.vtu",
                                                                               "fields_000002.vtu"]
    with h5py.File(a / "out" / "results.h5", "r") as h5:  # results.h5 keeps every converged step
        assert len(h5["steps"]) == 4
    assert run_inprocess("run", write_scene(b, cantilever(vtu=False))) == 0
    names = set(os.listdir(b / "out"))
    assert not any(n.endswith(".vtu") for n in names) and "fields.pvd" not in names
    assert {"monitors.csv", "run.json", "results.h5"} <= names


def test_hdf5_false_writes_no_results_h5(tmp_path):
    assert run_inprocess("run", write_scene(tmp_path, cantilever(vtu=False, hdf5=False))) == 0
    assert not (tmp_path / "out" / "results.h5").exists()


def test_rerun_replaces_stale_files(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    for name in ("fields_000099.vtu", "monitors.csv", "run.json"):
        (out / name).write_text("stale")
    (out / "notes.txt").write_text("mine")
    assert run_inprocess("run", write_scene(tmp_path, cantilever())) == 0
    names = set(os.listdir(out))
    assert "fields_000099.vtu" not in names
    assert "notes.txt" in names  # files fdpetsc does not write are left alone
    assert len(read_monitors(out)) == 4 and read_run(out)["status"] == "converged"
    assert not any(n.endswith(".tmp") for n in names)


# ---------------------------------------------------------------- the writer on its own
def _reference(n=3):
    return {"positions": np.zeros((n, 3)), "node_wire": np.zeros(n, dtype=np.int64),
            "wire_family": np.array([1]), "wire_radius": np.array([0.5]),
            "segments": np.array([[0, 1], [1, 2]])}


def test_output_is_readable_after_every_step(tmp_path):
    from fdpetsc.output import Output

    out = Output(str(tmp_path / "o"), 0, _reference(), ["m"])
    for step in range(3):
        x = np.full((3, 3), float(step))
        out.write_step(step, 0.5 * step, step, 0.1, {"positions": x}, {"m": np.array([step, 0.0, 1.0])})
        out.write_summary({"status": "running", "steps": step})
        # Everything written so far is complete on disk while the writer lives.
        with h5py.File(tmp_path / "o" / "results.h5", "r") as h5:
            assert len(h5["steps"]) == step + 1
            assert h5["steps"][f"{step:06d}"]["positions"][0, 0] == step
        rows = read_monitors(tmp_path / "o")
        assert len(rows) == step + 1 and rows[-1]["m.x"] == step and rows[-1]["load_factor"] == 0.5 * step
        assert read_run(tmp_path / "o")["steps"] == step


def test_only_rank_0_writes(tmp_path):
    from fdpetsc.output import Output

    out = Output(str(tmp_path / "o"), 1, _reference(), ["m"])
    out.write_step(0, 0.0, 0, 0.0, {"positions": np.zeros((3, 3))}, {"m": np.zeros(3)})
    out.write_summary({"status": "running"})
    assert not (tmp_path / "o").exists()
