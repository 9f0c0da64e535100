"""The paper's end treatment of the crimping and stepwise cases on a coarse braid in a
shrinking tube: nodal frames at the front wire ends with local x and z held (the ends move
radially only), coinciding wire ends coupled at both ends, contact between the wires and
with the tube."""
import h5py
import numpy as np
import pytest

from tests.conftest import end_treatment_scene, read_monitors, read_run, run_inprocess, write_scene


def scene(final_radius):
    braid = {"wires_per_family": 6, "radius": 2.0, "length": 6.0, "pitch_angle": 60,
             "wire_radius": 0.05, "interweave": {"amplitude": 0.1, "every": 1},
             "elements_per_wire": 24, "material": {"E": 200000, "G": 80000}}
    sc = end_treatment_scene(
        braid, 8, 2.3, {"type": "uniform", "final_inner_radius": final_radius},
        solver={"steps": 8},
        output={"dir": "out", "vtu": False,
                "monitors": [{"name": "front", "set": "front", "quantity": "displacement"}]})
    sc["node_sets"]["middle"] = {"braid": "all", "axial_window": [2.5, 3.5]}
    return sc


def test_crimped_braid_with_the_paper_end_treatment(tmp_path):
    path = write_scene(tmp_path, scene(1.97))
    assert run_inprocess("run", path) == 0
    info = read_run(tmp_path / "out")
    assert info["status"] == "converged" and info["mallocs"] == 0
    with h5py.File(tmp_path / "out" / "results.h5") as h5:
        ref = h5["reference"]
        X = ref["positions"][()]
        wire_of = ref["node_wire"][()]
        steps = sorted(h5["steps"])
        last = h5["steps"][steps[-1]]
        x = last["positions"][()]
        pressure = [h5["steps"][s].attrs.get("surface_pressure", 0.0) for s in steps[1:]]
    first = np.array([np.flatnonzero(wire_of == w)[0] for w in range(12)])
    final = np.array([np.flatnonzero(wire_of == w)[-1] for w in range(12)])
    # Front ends: only radial motion (local x = tangential and z = axial held).
    radial = X[first, :2] / np.linalg.norm(X[first, :2], axis=1, keepdims=True)
    u = x[first] - X[first]
    tangential = u[:, 0] * -radial[:, 1] + u[:, 1] * radial[:, 0]
    assert np.abs(tangential).max() < 1e-9 and np.abs(u[:, 2]).max() < 1e-9
    assert (np.einsum("ij,ij->i", u[:, :2], radial) < 0).all()  # pushed in by the tube
    # Coupled ends keep their reference offset (coupling gap ≤ force / ε_CP).
    for ends in (first, final):
        pairs = [(i, j) for i in ends for j in ends
                 if i < j and np.linalg.norm(X[i] - X[j]) < 0.2]
        assert len(pairs) == 6
        for i, j in pairs:
            assert np.linalg.norm((x[i] - x[j]) - (X[i] - X[j])) < 1e-3
    # Every wire stays inside the tube (gap ≥ −penetration of the penalty) and the pressure
    # grows with the compression once the wires touch the tube.
    assert np.linalg.norm(x[:, :2], axis=1).max() < 1.97
    p = np.array(pressure)
    assert p[-1] > 0 and np.all(np.diff(p[p > 0]) > 0)
