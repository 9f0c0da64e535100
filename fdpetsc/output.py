"""Output written as the run goes: monitors.csv, run.json, results.h5, fields.pvd + VTU.

Only rank 0 writes. No file is ever left unreadable, whenever the process dies: a
monitors.csv row is appended with one write call; run.json, fields.pvd, every VTU, the
checkpoint and results.h5 are written under a temporary name, fsynced and renamed over the
old version (``atomic_path``). results.h5 grows by one step group per step through
``ResultsFile``. A restarted run (``resume_step``) keeps the files and drops what came after
the checkpoint's step. Layout and the measured costs: docs/output.md.
"""
import csv
import io
import json
import os
import re
import shutil
import xml.etree.ElementTree as ET
from contextlib import contextmanager

import h5py
import meshio
import numpy as np

MONITOR_AXES = ("x", "y", "z")
# Per-pair tables: HDF5 only, even when their length happens to equal the node count.
NOT_NODAL = ("contact_pairs",)
CHECKPOINT = "checkpoint.h5"
# results.h5 above this size keeps a shadow copy (ResultsFile) instead of being copied whole
# for every step: measured 0.3 s per step for a 180 MB file, against 20 ms with the shadow.
SHADOW_BYTES = 16 * 2**20
_VTU = re.compile(r"fields_(\d{6})\.vtu$")
SHADOW, OLD = ".shadow", ".old"  # results.h5's shadow copy, and its name during the swap


def _fsync(path):
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _remove(path):
    if os.path.exists(path):
        os.remove(path)


@contextmanager
def atomic_path(path):
    """Yield ``path``.tmp to write the new version of ``path`` to; on success it is fsynced
    and renamed over ``path``, so ``path`` is the old or the new version, never a part."""
    tmp = path + ".tmp"
    try:
        yield tmp
        _fsync(tmp)
        os.replace(tmp, path)
    finally:
        _remove(tmp)


def _atomic_write(path, text):
    with atomic_path(path) as tmp, open(tmp, "w") as f:
        f.write(text)


class ResultsFile:
    """results.h5, changed only by renaming a complete new version over it.

    HDF5 rewrites its metadata in place, so a process killed while a group is added can
    leave a file that does not open. Each change is made to a second file instead, the
    shadow, which is then fsynced and renamed over results.h5. For a file above
    ``shadow_bytes`` the old version is kept (hard link, then rename) as the next shadow,
    which lags one step behind and is brought up to date by copying that step's group, so a
    step costs its own data twice instead of a copy of the whole file. Smaller files are
    copied whole and leave no shadow.
    """

    def __init__(self, path, shadow_bytes=SHADOW_BYTES):
        self.path = path
        self.shadow = path + SHADOW
        self.old = path + OLD
        self.shadow_bytes = shadow_bytes
        self._steps = None  # step group names in results.h5 (read when first needed)
        self._shadow_steps = None  # names in the shadow; None: no usable shadow

    def create(self, reference):
        with atomic_path(self.path) as tmp, h5py.File(tmp, "w") as h5:
            g = h5.create_group("reference")
            for key, value in reference.items():
                g.create_dataset(key, data=value)
            h5.create_group("steps")
        self._steps = set()

    def steps(self):
        if self._steps is None:
            with h5py.File(self.path, "r") as h5:
                self._steps = set(h5["steps"])
        return self._steps

    def update(self, edit):
        """Replace results.h5 by its current content changed by ``edit(h5)``."""
        steps = self.steps()
        if self._shadow_steps is None:
            shutil.copyfile(self.path, self.shadow)
            self._shadow_steps = set(steps)
        with h5py.File(self.shadow, "a") as dst:
            for name in self._shadow_steps - steps:
                del dst["steps"][name]
            if steps - self._shadow_steps:
                with h5py.File(self.path, "r") as src:
                    for name in sorted(steps - self._shadow_steps):
                        src.copy(src["steps"][name], dst["steps"], name=name)
            edit(dst)
            new = set(dst["steps"])
        _fsync(self.shadow)
        keep = os.path.getsize(self.shadow) > self.shadow_bytes
        if keep:
            _remove(self.old)
            try:
                os.link(self.path, self.old)
            except OSError:  # no hard links on this file system: copy whole files instead
                keep = False
        os.replace(self.shadow, self.path)
        if keep:
            os.replace(self.old, self.shadow)
        self._shadow_steps = steps if keep else None
        self._steps = new

    def discard_shadow(self):
        for p in (self.shadow, self.old):
            _remove(p)
        self._shadow_steps = None


class Output:
    """Writer for one run directory (call on every rank; only rank 0 touches files).

    ``resume_step``: continue a run from its checkpoint of that step (docs/output.md,
    "checkpoint.h5 and restart") instead of starting the files afresh.
    """

    def __init__(self, out_dir, rank, reference, monitor_names, write_vtu=True, every=1,
                 write_hdf5=True, resume_step=None):
        self.dir = out_dir
        self.rank = rank
        self.write_vtu = write_vtu
        self.write_hdf5 = write_hdf5
        self.every = max(int(every), 1)
        self.monitor_names = list(monitor_names)
        self._pvd_entries = []
        self.reference = reference
        self.results = ResultsFile(self.path("results.h5")) if write_hdf5 else None
        if rank != 0:
            return
        os.makedirs(out_dir, exist_ok=True)
        # Leftovers of a run killed while writing: partial new versions, results.h5's shadow.
        for name in os.listdir(out_dir):
            if name.endswith(".tmp") and _is_output(name[:-4]) or \
                    name in ("results.h5" + SHADOW, "results.h5" + OLD):
                os.remove(self.path(name))
        if resume_step is None:
            self._start()
        else:
            self._resume(resume_step)

    def path(self, name):
        return os.path.join(self.dir, name)

    def _vtu_files(self):
        """{step: file name} of the fields_NNNNNN.vtu in the directory."""
        return {int(m.group(1)): f for f in os.listdir(self.dir) if (m := _VTU.match(f))}

    def _start(self):
        for name in os.listdir(self.dir):
            if _is_output(name):
                os.remove(self.path(name))
        header = ["step", "load_factor", "newton_iterations", "wall_s"]
        for name in self.monitor_names:
            header += [f"{name}.{a}" for a in MONITOR_AXES]
        _atomic_write(self.path("monitors.csv"), _csv_line(header))
        if self.results is not None:
            self.results.create(self.reference)

    def _resume(self, step):
        """Keep what the run wrote up to ``step``; drop the rows, step groups and VTU files of
        later steps (a step in progress when the run stopped may have written part of them)."""
        with open(self.path("monitors.csv"), newline="") as f:
            rows = list(csv.reader(f))
        kept = [rows[0]] + [r for r in rows[1:] if r and r[0].isdigit() and int(r[0]) <= step]
        _atomic_write(self.path("monitors.csv"), "".join(_csv_line(r) for r in kept))
        if self.results is not None:
            later = [n for n in self.results.steps() if int(n) > step]

            def drop_later(h5):
                for n in later:
                    del h5["steps"][n]

            if later:
                self.results.update(drop_later)
        for s, name in self._vtu_files().items():
            if s > step:
                os.remove(self.path(name))
        if os.path.exists(self.path("fields.pvd")):
            for ds in ET.parse(self.path("fields.pvd")).getroot().iter("DataSet"):
                m = _VTU.match(ds.get("file"))
                if m and int(m.group(1)) <= step:
                    self._pvd_entries.append((float(ds.get("timestep")), ds.get("file")))
            self._write_pvd()

    def write_step(self, step, load_factor, iterations, wall_s, fields, monitors, cell_fields=None,
                   attrs=None):
        """One converged step: fields are (n_nodes, …) arrays; monitors name → (3,) values."""
        if self.rank != 0:
            return
        row = [step, f"{load_factor:.12g}", iterations, f"{wall_s:.6g}"]
        for name in self.monitor_names:
            row += [f"{v:.12g}" for v in monitors[name]]
        fd = os.open(self.path("monitors.csv"), os.O_WRONLY | os.O_APPEND)
        try:
            os.write(fd, _csv_line(row).encode())  # one call: a row is all there or absent
        finally:
            os.close(fd)
        if self.results is not None:
            def add_step(h5):
                g = h5["steps"].create_group(f"{step:06d}")
                g.attrs["step"] = step
                g.attrs["load_factor"] = load_factor
                g.attrs["newton_iterations"] = iterations
                for key, value in (attrs or {}).items():
                    g.attrs[key] = value
                for key, value in {**fields, **(cell_fields or {})}.items():
                    g.create_dataset(key, data=value)

            self.results.update(add_step)
        if self.write_vtu and step % self.every == 0:
            self._write_vtu(step, load_factor, fields, cell_fields or {})

    def _write_vtu(self, step, load_factor, fields, cell_fields):
        ref = self.reference
        points = fields["positions"]
        point_data = {"wire": ref["node_wire"].astype(np.int32),
                      "family": ref["wire_family"][ref["node_wire"]].astype(np.int32),
                      "radius": ref["wire_radius"][ref["node_wire"]]}
        for key, value in fields.items():
            if key not in ("positions",) + NOT_NODAL and value.shape[0] == points.shape[0]:
                point_data[key] = value
        mesh = meshio.Mesh(points, [("line", ref["segments"])], point_data=point_data,
                           cell_data={k: [v] for k, v in cell_fields.items()
                                      if v.shape[0] == ref["segments"].shape[0]})
        name = f"fields_{step:06d}.vtu"
        with atomic_path(self.path(name)) as tmp:
            mesh.write(tmp, file_format="vtu", binary=True)
        self._pvd_entries.append((load_factor, name))
        self._write_pvd()

    def _write_pvd(self):
        lines = ['<?xml version="1.0"?>',
                 '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
                 "  <Collection>"]
        lines += [f'    <DataSet timestep="{t:.12g}" group="" part="0" file="{f}"/>'
                  for t, f in self._pvd_entries]
        lines += ["  </Collection>", "</VTKFile>", ""]
        _atomic_write(self.path("fields.pvd"), "\n".join(lines))

    def write_summary(self, summary):
        if self.rank == 0:
            _atomic_write(self.path("run.json"), json.dumps(summary, indent=2, sort_keys=True) + "\n")

    def close(self):
        """End of the run: remove results.h5's shadow copy (rank 0)."""
        if self.rank == 0 and self.results is not None:
            self.results.discard_shadow()


def _is_output(name):
    """Whether a file name is one of the files a run writes."""
    return name in ("monitors.csv", "results.h5", "fields.pvd", "run.json", CHECKPOINT) or \
        _VTU.match(name) is not None


def _csv_line(row):
    buf = io.StringIO()
    csv.writer(buf).writerow(row)
    return buf.getvalue()
