"""Result files of a run: ``results.h5``, ``summary.json`` and figures.

Every file is written under a temporary name and renamed into place, so a reader sees
either the previous file or the new one, never a torn one.  During a run ``results.h5``
is rewritten at a cadence with ``complete = false`` and the time reached; the final write
sets ``complete = true``.  A run that fails numerically still writes what it computed,
with ``complete = false`` and the diagnosis.  The layout is documented in
``docs/output.md``.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import tomllib  # noqa: F401  (documents that scenes are TOML)

from .guards import bounded


def _atomic(path: Path, write, sync: bool = False) -> None:
    """Write ``path`` through ``write(tmp)`` on a temporary name, then rename it into place.

    Args:
        path: the final file.  write: callable writing the whole file at the path it gets.
        sync: flush the temporary file to disk before the rename (result files and
            checkpoints: the rename must not overtake the data after a power loss).
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        write(tmp)
        if sync:
            fd = os.open(tmp, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


class Recorder:
    """Collects time series at output times.

    Attributes:
        times: output times [s].  tension: per line, (n_t, 2) end tensions [N] at s = 0, L.
        tension_vector: per line, (n_t, 2, 3) end tension vectors T t [N] at s = 0, L
            (:func:`end_tension_vector`).
        positions, velocities, strain: per line, nodal values at output times.
    """

    def __init__(self, system):
        self.dynamic = system
        self.system = getattr(system, "cable", system)
        self.nc = self.system.size
        self.n_bodies = len(getattr(system, "bodies", []))
        self.body_states: list[list[np.ndarray]] = [[] for _ in range(self.n_bodies)]
        #: per body, (n_att, 3) forces of the lines on its attachment points [N], inertial
        self.body_forces: list[list[np.ndarray]] = [[] for _ in range(self.n_bodies)]
        self.times: list[float] = []
        n = len(self.system.lines)
        self.tension = [[] for _ in range(n)]
        self.tension_vector = [[] for _ in range(n)]
        self.positions = [[] for _ in range(n)]
        self.velocities = [[] for _ in range(n)]
        self.strain = [[] for _ in range(n)]

    def __len__(self) -> int:
        return len(self.times)

    def arrays(self, n: int | None = None) -> dict[str, np.ndarray]:
        """The first ``n`` samples (default all) of every series as arrays, keyed ``time``,
        ``tension/<k>``, ``tension_vector/<k>``, ``position/<k>``, ``velocity/<k>``,
        ``strain/<k>`` (line index k) and ``body/<i>`` (body index i)."""
        n = len(self.times) if n is None else n
        out = {"time": np.asarray(self.times[:n], float)}
        for k in range(len(self.system.lines)):
            for name, data in (
                ("tension", self.tension[k]),
                ("tension_vector", self.tension_vector[k]),
                ("position", self.positions[k]),
                ("velocity", self.velocities[k]),
                ("strain", self.strain[k]),
            ):
                out[f"{name}/{k}"] = np.asarray(data[:n], float)
        for i in range(self.n_bodies):
            out[f"body/{i}"] = np.asarray(self.body_states[i][:n], float)
            out[f"body_force/{i}"] = np.asarray(self.body_forces[i][:n], float)
        return out

    def restore(self, arrays: dict[str, np.ndarray]) -> None:
        """Replace the series by those of :meth:`arrays` (a checkpoint's records).

        Raises:
            ValueError: when the arrays do not fit this system (other lines or nodes).
        """
        n = len(arrays["time"])
        for key, a in arrays.items():
            if len(a) != n:
                raise ValueError(f"record {key!r} has {len(a)} samples, time has {n}")
        self.times = [float(t) for t in arrays["time"]]
        for k in range(len(self.system.lines)):
            n_nodes = self.system.line_nodes[k].size
            pos = arrays[f"position/{k}"]
            if n and pos.shape[1:] != (n_nodes, 3):
                raise ValueError(f"line {k}: records have {pos.shape[1]} nodes, not {n_nodes}")
            self.tension[k] = [list(r) for r in arrays[f"tension/{k}"]]
            self.tension_vector[k] = list(arrays[f"tension_vector/{k}"])
            self.positions[k] = list(pos)
            self.velocities[k] = list(arrays[f"velocity/{k}"])
            self.strain[k] = list(arrays[f"strain/{k}"])
        for i in range(self.n_bodies):
            self.body_states[i] = list(arrays[f"body/{i}"])
            nan = np.full((n, self.dynamic.bodies[i].n_attachments, 3), np.nan)
            self.body_forces[i] = list(arrays.get(f"body_force/{i}", nan))  # older checkpoints

    def _layout(self) -> tuple:
        """All lines' nodes in one index array, each line's slice of it, the NaN
        attachment forces of every body, the compiled read-out
        (:class:`fem_mooring.output_row.OutputReadout`) and each attachment's end (built
        once)."""
        lay = self.__dict__.get("_lay")
        if lay is None:
            from .output_row import OutputReadout

            s = self.system
            flat = [s.line_nodes[k].ravel() for k in range(len(s.lines))]
            cuts = np.cumsum([0] + [f.size for f in flat])
            nans = [np.full((b.n_attachments, 3), np.nan) for b in self.dynamic.bodies] if (
                self.n_bodies
            ) else []  # fmt: skip
            ends = self.dynamic.attachment_ends if self.n_bodies else None
            lay = self._lay = (
                np.concatenate(flat),
                list(zip(cuts[:-1], cuts[1:])),
                nans,
                OutputReadout(s.diagnostics),
                ends,
            )
        return lay

    def __call__(self, t: float, x: np.ndarray) -> None:
        _, cuts, nans, readout, att_ends = self._layout()
        bodies = [
            np.array(x[self.nc + 13 * i : self.nc + 13 * (i + 1)]) for i in range(self.n_bodies)
        ]
        usable = self.n_bodies and bounded(x[self.nc :])  # every body state
        if usable:
            self.dynamic.set_end_data(x)  # the end forces the bodies receive at (t, x)
        # every end's tension and holder force, every node's r, v, ε: one compiled call
        tension, vectors, F, r, v, e = readout(x[: self.nc])
        forces = self.dynamic.point_forces(F[att_ends]) if usable else []
        T = tension.tolist()
        # append only once everything is computed: an interrupt leaves at most a ragged end
        for i, b in enumerate(bodies):
            self.body_states[i].append(b)
            self.body_forces[i].append(np.array(forces[i]) if forces else nans[i])
        for k, (a, z) in enumerate(cuts):
            self.tension[k].append(T[2 * k : 2 * k + 2])
            self.tension_vector[k].append(vectors[2 * k : 2 * k + 2])
            self.positions[k].append(r[a:z])
            self.velocities[k].append(v[a:z])
            self.strain[k].append(e[a:z])
        self.times.append(float(t))

    def _series(self) -> list[list]:
        return [
            self.times,
            *self.body_states,
            *self.body_forces,
            *self.tension,
            *self.tension_vector,
            *self.positions,
            *self.velocities,
            *self.strain,
        ]

    def trim(self, n: int | None = None) -> None:
        """Cut every series to its first ``n`` samples (default: to the shortest series, the
        samples all series hold after an interrupted :meth:`__call__`)."""
        series = self._series()
        n = min(len(a) for a in series) if n is None else n
        for a in series:
            del a[n:]


def end_tension_vector(system, k: int, x: np.ndarray, tension, ends=None) -> np.ndarray:
    """End tension vectors T t [N] of line k, shape (2, 3): rows s = 0 and s = L.

    t = q/|q| is the unit tangent in the direction of increasing s at the end trace and T
    the end tension magnitude (``tension``: the two values of ``system.end_tension``).  The
    line pulls what holds its end at s = 0 with +T t and at s = L with −T t.  ``ends``:
    the two end traces (``system.end_values``), when the caller has them.
    """
    out = np.zeros((2, 3))
    for which in (0, 1):
        val = system.end_values(k, which, x) if ends is None else ends[which]
        q = val[6:9]
        n = math.sqrt(q @ q)  # = np.linalg.norm(q), bit for bit
        if n > 0.0:
            out[which] = tension[which] * q / n
    return out


def tension_components(vectors) -> dict[str, np.ndarray]:
    """Horizontal and vertical parts of tension vectors (..., 3) [N].

    Returns:
        ``horizontal`` sqrt(T_x² + T_y²) ≥ 0 and ``vertical`` T_z (positive where the
        tangent in the direction of increasing s points up), each of shape (...).
    """
    v = np.asarray(vectors, float)
    return {"horizontal": np.hypot(v[..., 0], v[..., 1]), "vertical": v[..., 2].copy()}


def write_h5(
    path: Path, rec: Recorder, scene_text: str, meta: dict, compression: str | None = "gzip"
) -> None:
    """Write ``results.h5`` atomically (and synced to disk) with the series recorded so far.

    Args:
        path: the file.  rec: the recorder.  scene_text: the scene and its overrides.
        meta: root attributes (``complete``, ``failure``, ``t_reached`` [s], ...);
            ``body_names`` names the ``/bodies`` groups.
        compression: the HDF5 filter of the series (None: none; the partial writes during
            a run, which a later write replaces, skip gzip: a seventh of the time).
    """
    import h5py

    s = rec.system

    def write(tmp):
        with h5py.File(tmp, "w") as f:
            f.attrs["scene_toml"] = scene_text
            for k, v in meta.items():
                if k != "body_names":
                    f.attrs[k] = v if v is not None else ""
            d = f.create_dataset("time", data=np.asarray(rec.times))
            d.attrs["units"] = "s"
            for k, line in enumerate(s.lines):
                g = f.create_group(f"lines/{line.spec.name}")
                g.attrs["length"] = line.spec.length
                g.create_dataset("s", data=line.s_nodes.ravel()).attrs["units"] = "m"
                tv = np.asarray(rec.tension_vector[k], float).reshape(-1, 2, 3)
                parts = tension_components(tv)
                for name, data, unit in (
                    ("tension_ends", rec.tension[k], "N"),
                    ("tension_vector_ends", tv, "N"),
                    ("tension_horizontal_ends", parts["horizontal"], "N"),
                    ("tension_vertical_ends", parts["vertical"], "N"),
                    ("position", rec.positions[k], "m"),
                    ("velocity", rec.velocities[k], "m/s"),
                    ("strain", rec.strain[k], "-"),
                ):
                    ds = g.create_dataset(name, data=np.asarray(data), compression=compression)
                    ds.attrs["units"] = unit
            for i, name in enumerate(meta.get("body_names", [])):
                st = np.asarray(rec.body_states[i])
                g = f.create_group(f"bodies/{name}")
                d = g.create_dataset("state", data=st, compression=compression)
                d.attrs["layout"] = (
                    "O_X [m] (3), quaternion b (4), v^b [m/s] (3), omega^b [rad/s] (3)"
                )
                fd = np.asarray(rec.body_forces[i]).reshape(len(st), -1, 3)
                d = g.create_dataset("attachment_forces", data=fd, compression=compression)
                d.attrs["units"] = "N"
                d.attrs["layout"] = "force of the lines on each attachment point, inertial"
                _body_attrs(g, rec.dynamic.bodies[i], name)

    _atomic(path, write, sync=True)


def _body_attrs(group, body, name: str) -> None:
    """The body's description for the inverse model (``buoy.identify.BuoyDescription``)."""
    from buoy.identify import body_attrs

    for k, v in body_attrs(body, name).items():
        group.attrs[k] = v


def write_json(path: Path, data: dict, sync: bool = False) -> None:
    """Write a JSON file atomically (``sync``: flushed to disk before the rename)."""

    def write(tmp):
        tmp.write_text(json.dumps(data, indent=2, sort_keys=True, default=_jsonable) + "\n")

    _atomic(path, write, sync)


def _jsonable(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o).__name__)


def plot(path: Path, rec: Recorder) -> None:
    """Figure of the end tensions over time and the line shapes at a few times."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = rec.system
    t = np.asarray(rec.times)
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for k, line in enumerate(s.lines):
        T = np.asarray(rec.tension[k])
        ax[0].plot(t, T[:, 1] / 1e3, label=f"{line.spec.name}, s = L")
        ax[0].plot(t, T[:, 0] / 1e3, "--", label=f"{line.spec.name}, s = 0")
        for j in np.linspace(0, len(t) - 1, min(4, len(t))).astype(int):
            p = rec.positions[k][j]
            ax[1].plot(p[:, 0], p[:, 2], lw=1, label=f"t = {t[j]:.1f} s" if k == 0 else None)
    ax[0].set(xlabel="t [s]", ylabel="tension [kN]", title="end tensions")
    ax[0].legend(fontsize=7)
    ax[1].set(xlabel="x [m]", ylabel="z [m]", title="line shapes")
    ax[1].legend(fontsize=7)
    fig.tight_layout()

    def write(tmp):
        fig.savefig(tmp, dpi=110, format="png")

    _atomic(path, write)
    plt.close(fig)


def write_vtk(path: Path, rec: Recorder) -> None:
    """Line shapes at every output time as one legacy-VTK polyline file per time."""
    s = rec.system
    path.mkdir(parents=True, exist_ok=True)
    for j, t in enumerate(rec.times):
        pts = [rec.positions[k][j] for k in range(len(s.lines))]
        lines = []
        off = 0
        for p in pts:
            lines.append(list(range(off, off + len(p))))
            off += len(p)
        allp = np.vstack(pts)
        text = [
            "# vtk DataFile Version 3.0",
            f"fem_mooring t={t:.6g}",
            "ASCII",
            "DATASET POLYDATA",
            f"POINTS {len(allp)} double",
        ]
        text += [f"{a:.9g} {b:.9g} {c:.9g}" for a, b, c in allp]
        text.append(f"LINES {len(lines)} {sum(len(ln) + 1 for ln in lines)}")
        text += [" ".join(map(str, [len(ln), *ln])) for ln in lines]
        eps = np.concatenate([rec.strain[k][j] for k in range(len(s.lines))])
        text += [f"POINT_DATA {len(allp)}", "SCALARS strain double 1", "LOOKUP_TABLE default"]
        text += [f"{e:.9g}" for e in eps]
        f = path / f"cables_{j:05d}.vtk"
        body = "\n".join(text) + "\n"
        _atomic(f, lambda tmp, body=body: tmp.write_text(body))
    for old in path.glob("cables_*.vtk"):  # shapes of an earlier, longer run
        stem = old.stem.removeprefix("cables_")
        if stem.isdigit() and int(stem) >= len(rec.times):
            old.unlink(missing_ok=True)
