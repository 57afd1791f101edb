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


#: the recorder's per-line series: name in ``arrays()`` and the table, whether per end
LINE_SERIES = {
    "tension": True,
    "tension_vector": True,
    "position": False,
    "velocity": False,
    "strain": False,
}


class Recorder:
    """Collects time series at output times, one row of a
    :class:`~fem_mooring.record_table.RecordTable` per output, written by one compiled
    call (:meth:`fem_mooring.output_row.OutputReadout.record`).

    Attributes (arrays gathered from the table over the recorded outputs, reused until
    the next output; read, do not write):
        times: output times [s].  tension: per line, (n_t, 2) end tensions [N] at s = 0, L.
        tension_vector: per line, (n_t, 2, 3) end tension vectors T t [N] at s = 0, L
            (:func:`end_tension_vector`).
        positions, velocities, strain: per line, nodal values at output times, (n_t, n, 3)
            [m], [m/s] and (n_t, n) [-].
        body_states: per body, (n_t, 13) states U.  body_forces: per body, (n_t, n_att, 3)
            forces of the lines on its attachment points [N], inertial (NaN while the
            body's state is not usable).
    """

    def __init__(self, system):
        from .output_row import L_BODY, L_E, L_FORCE, L_R, L_T, L_TV, L_V, OutputReadout
        from .record_table import RecordTable

        self.dynamic = system
        self.system = getattr(system, "cable", system)
        self.nc = self.system.size
        bodies = getattr(system, "bodies", [])
        self.n_bodies = len(bodies)
        s = self.system
        n_lines = len(s.lines)
        self._sizes = [s.line_nodes[k].size for k in range(n_lines)]
        self._cuts = np.cumsum([0] + self._sizes)
        self._att = [b.n_attachments for b in bodies]
        n, n_pts = int(self._cuts[-1]), sum(self._att)
        self.table = RecordTable(
            {
                "time": (),
                "tension": (2 * n_lines,),
                "tension_vector": (2 * n_lines, 3),
                "position": (n, 3),
                "velocity": (n, 3),
                "strain": (n,),
                "body": (self.n_bodies, 13),
                "body_force": (n_pts, 3),
            }
        )
        names = ("tension", "tension_vector", "position", "velocity", "strain", "body")
        cols = self.table.columns
        lay = {L_T: names[0], L_TV: names[1], L_R: names[2], L_V: names[3], L_E: names[4]}
        lay.update({L_BODY: "body", L_FORCE: "body_force"})
        self._lay = np.array([cols[lay[i]][0] for i in range(len(lay))], dtype=np.int64)
        coupled = system if self.n_bodies else None
        self._readout = OutputReadout(s.diagnostics, coupled=coupled)

    def __len__(self) -> int:
        return len(self.table)

    def __call__(self, t: float, x: np.ndarray) -> None:
        row = self.table.row()
        row[0] = t
        self._readout.record(x, row, self._lay)
        self.table.commit()  # only now: an interrupt leaves the table as it was

    # ------------------------------------------------------------- the series --------
    @property
    def times(self) -> np.ndarray:
        return self.table.block("time")

    def _per_line(self, name: str, ends: bool) -> list[np.ndarray]:
        a = self.table.block(name)
        if ends:
            return [a[:, 2 * k : 2 * k + 2] for k in range(len(self._sizes))]
        return [a[:, i:j] for i, j in zip(self._cuts[:-1], self._cuts[1:])]

    tension = property(lambda self: self._per_line("tension", True))
    tension_vector = property(lambda self: self._per_line("tension_vector", True))
    positions = property(lambda self: self._per_line("position", False))
    velocities = property(lambda self: self._per_line("velocity", False))
    strain = property(lambda self: self._per_line("strain", False))

    @property
    def body_states(self) -> list[np.ndarray]:
        a = self.table.block("body")
        return [a[:, i] for i in range(self.n_bodies)]

    @property
    def body_forces(self) -> list[np.ndarray]:
        a = self.table.block("body_force")
        cuts = np.cumsum([0] + self._att)
        return [a[:, i:j] for i, j in zip(cuts[:-1], cuts[1:])]

    def arrays(self, n: int | None = None) -> dict[str, np.ndarray]:
        """The first ``n`` samples (default all) of every series as arrays (copies), keyed
        ``time``, ``tension/<k>``, ``tension_vector/<k>``, ``position/<k>``,
        ``velocity/<k>``, ``strain/<k>`` (line index k) and ``body/<i>``,
        ``body_force/<i>`` (body index i)."""
        n = len(self.table) if n is None else min(n, len(self.table))
        out = {"time": np.array(self.times[:n])}
        for name, ends in LINE_SERIES.items():
            for k, data in enumerate(self._per_line(name, ends)):
                out[f"{name}/{k}"] = np.array(data[:n])
        for i in range(self.n_bodies):
            out[f"body/{i}"] = np.array(self.body_states[i][:n])
            out[f"body_force/{i}"] = np.array(self.body_forces[i][:n])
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
        for k, n_nodes in enumerate(self._sizes):
            pos = np.asarray(arrays[f"position/{k}"])
            if n and pos.shape[1:] != (n_nodes, 3):
                raise ValueError(f"line {k}: records have {pos.shape[1]} nodes, not {n_nodes}")
        lines = range(len(self._sizes))

        def cat(name: str, shape: tuple) -> np.ndarray:
            return np.concatenate(
                [np.asarray(arrays[f"{name}/{k}"], float).reshape(n, *shape) for k in lines],
                axis=1,
            )

        data = {"time": arrays["time"]}
        for name, ends in LINE_SERIES.items():  # per line: 2 ends or its nodes, then the rest
            data[name] = cat(name, (2 if ends else -1, *self.table.shapes[name][1:]))
        if self.n_bodies:
            data["body"] = np.stack([arrays[f"body/{i}"] for i in range(self.n_bodies)], 1)
            nan = [np.full((n, m, 3), np.nan) for m in self._att]  # older checkpoints
            data["body_force"] = np.concatenate(
                [arrays.get(f"body_force/{i}", nan[i]) for i in range(self.n_bodies)], axis=1
            )
        self.table.fill(data)

    def trim(self, n: int | None = None) -> None:
        """Cut every series to its first ``n`` samples (default: all recorded; an
        interrupted :meth:`__call__` records nothing)."""
        if n is not None:
            self.table.trim(n)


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
