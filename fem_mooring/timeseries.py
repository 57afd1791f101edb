"""Buoy time series from ``results.h5`` or a CSV file, for ``identify`` and ``compare``.

Both readers return a :class:`Record`: the body history (:class:`buoy.identify.BodySeries`)
when the file has the state and the attachment forces, the buoy's description, the
excitation period, and the named signals of the comparison (``eta_x``, ``eta_y``,
``eta_z`` [m]: centre of mass; ``theta`` [rad]: pitch, the tilt of the body axis towards
+x; ``tau_<P>`` [N]: tension at the analysis point P). The CSV layout is in
docs/output.md ("CSV time series").
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import tomllib

from buoy.identify import BodySeries, BuoyDescription

from .errors import SceneError

#: Columns of the CSV layout with their units (the body history; forces: ``F<i>_x [N]``...).
STATE_COLUMNS = (
    ("time", "s"), ("x", "m"), ("y", "m"), ("z", "m"),
    ("b0", "-"), ("b1", "-"), ("b2", "-"), ("b3", "-"),
    ("v_i", "m/s"), ("v_j", "m/s"), ("v_k", "m/s"),
    ("omega_i", "rad/s"), ("omega_j", "rad/s"), ("omega_k", "rad/s"),
)  # fmt: skip
SIGNAL_UNITS = {"eta_x": "m", "eta_y": "m", "eta_z": "m", "theta": "rad"}
_HEADER = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*\[([^\]]*)\]\s*$")


@dataclass
class Record:
    """One run or measurement.

    Attributes:
        source: the file. time: (n,) [s]. series: the body history or None (no forces).
        buoy: the buoy or None. period: T_p [s] or None. signals: name -> (n,) array.
        truth: the coefficients the run used (results.h5), else empty. label: buoy name
        and model of the run, for the tables. still_water: the body saw still water.
        inertia_form: the body's inertial terms (``buoy.inertia``).
    """

    source: str
    time: np.ndarray
    series: BodySeries | None = None
    buoy: BuoyDescription | None = None
    period: float | None = None
    signals: dict = field(default_factory=dict)
    truth: dict = field(default_factory=dict)
    label: str = ""
    still_water: bool = True
    inertia_form: str = "kirchhoff"


def read(path: str | Path, **kw) -> Record:
    """A ``results.h5`` (or a run directory holding one) or a ``.csv`` file."""
    p = Path(path)
    if p.is_dir():
        p = p / "results.h5"
    if not p.exists():
        raise SceneError(str(path), "no such file (expected results.h5, a run directory or .csv)")
    if p.suffix.lower() == ".csv":
        return read_csv(p, **kw)
    return read_h5(p, period=kw.get("period"))


def _scene(text: str):
    """The scene stored in results.h5 (its text plus the ``# overrides:`` line)."""
    from . import scene as scene_mod

    sets = []
    for line in text.splitlines():
        if line.startswith("# overrides: "):
            sets = line.removeprefix("# overrides: ").split()
    return scene_mod.parse(scene_mod.apply_overrides(tomllib.loads(text), sets))


def pitch(quaternions: np.ndarray) -> np.ndarray:
    """theta [rad]: tilt of the body axis k towards +x (rotation about +y)."""
    from buoy.quaternion import rotation_matrix

    k = np.array([rotation_matrix(b)[2] for b in quaternions])  # R^T z = third row of R
    return atan2(k[:, 0], k[:, 2])


def atan2(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Element-wise atan2(y, x) [rad] by the C library, the same bits for the same values.

    NumPy's vectorised ``arctan2`` can differ in the last bit with the memory layout of
    its operands (strided, contiguous, aligned), so a signal computed twice from one file
    would not compare equal to itself.
    """
    yl, xl = np.asarray(y, float).ravel().tolist(), np.asarray(x, float).ravel().tolist()
    return np.fromiter(map(math.atan2, yl, xl), float, count=len(yl)).reshape(np.shape(y))


def _state_signals(states: np.ndarray) -> dict:
    return {
        "eta_x": states[:, 0],
        "eta_y": states[:, 1],
        "eta_z": states[:, 2],
        "theta": pitch(states[:, 3:7]),
    }


def read_h5(path: Path, period: float | None = None, body: int = 0) -> Record:
    """Read ``results.h5`` (layout in docs/output.md); body ``body`` (index) is identified."""
    import h5py

    with h5py.File(path, "r") as f:
        sc = _scene(str(f.attrs["scene_toml"]))
        t = np.asarray(f["time"][()], float)
        signals = {}
        names = [ln.name for ln in sc.lines]
        for p, (k, which) in sc.analysis.points.items():
            signals[f"tau_{p}"] = np.asarray(f[f"lines/{names[k]}/tension_ends"][:, which])
        rec = Record(str(path), t, period=period or sc.analysis.period, signals=signals)
        if not sc.bodies:
            return rec
        bname = sc.bodies[body].name
        g = f[f"bodies/{bname}"]
        states = np.asarray(g["state"][()], float)
        rec.signals.update(_state_signals(states))
        rec.label = f"{sc.bodies[body].buoy}^{g.attrs.get('model', sc.bodies[body].model)}"
        rec.still_water = bool(g.attrs.get("still_water", True))
        rec.inertia_form = str(g.attrs.get("inertia_form", "kirchhoff"))
        if "attachment_forces" in g and "diameter" in g.attrs:
            forces = np.asarray(g["attachment_forces"][()], float)
            rec.series = BodySeries.from_states(t, states, forces)
            rec.buoy = BuoyDescription.from_attrs(dict(g.attrs))
            rec.truth = {c: float(g.attrs[c.lower()]) for c in ("C_M1", "C_M2", "C_D1", "C_D2")}
    return rec


def _columns(path: Path) -> tuple[dict, np.ndarray]:
    """Header name -> (unit, column index) and the data of a CSV file ('#' lines skipped)."""
    with open(path, newline="") as fh:
        rows = [r for r in csv.reader(fh) if r and not r[0].lstrip().startswith("#")]
    if len(rows) < 2:
        raise SceneError(str(path), "a CSV record needs a header line and data lines")
    cols = {}
    for j, h in enumerate(rows[0]):
        m = _HEADER.match(h)
        if not m:
            raise SceneError(f"{path}: column {j + 1}", f"header {h!r} must read 'name [unit]'")
        cols[m.group(1)] = (m.group(2).strip(), j)
    try:
        data = np.array([[float(v) for v in r] for r in rows[1:]])
    except ValueError as exc:
        raise SceneError(str(path), f"non-numeric value in the data ({exc})") from None
    if data.ndim != 2 or data.shape[1] != len(cols):
        raise SceneError(str(path), "every line must have one value per header column")
    return cols, data


def _column(cols: dict, data: np.ndarray, name: str, unit: str, path: Path) -> np.ndarray:
    if name not in cols:
        raise SceneError(f"{path}", f"column '{name} [{unit}]' is missing")
    got, j = cols[name]
    if got != unit:
        raise SceneError(f"{path}: column {name}", f"unit must be [{unit}] (SI), got [{got}]")
    return data[:, j]


def read_csv(
    path: Path,
    period: float | None = None,
    buoy: str | None = None,
    attachments=None,
    rho: float = 1025.0,
    gravity: float = 9.81,
) -> Record:
    """Read a CSV record (docs/output.md). The buoy is named (``D0``, ``D1``, ``D2``; its
    attachment points default to (0, 0, z_B)); without forces only signals are read."""
    cols, data = _columns(path)
    t = _column(cols, data, "time", "s", path)
    rec = Record(str(path), t, period=period)
    for name in cols:
        want = SIGNAL_UNITS.get(name, "N" if name.startswith("tau_") else None)
        if want is not None:
            rec.signals[name] = _column(cols, data, name, want, path)
    have_state = all(c in cols for c, _ in STATE_COLUMNS[1:])
    if have_state:
        states = np.column_stack([_column(cols, data, c, u, path) for c, u in STATE_COLUMNS[1:]])
        for k, v in _state_signals(states).items():
            rec.signals.setdefault(k, v)
    n_att = 0
    while f"F{n_att}_x" in cols:
        n_att += 1
    if n_att and buoy is not None:
        if not have_state:
            missing = [f"{c} [{u}]" for c, u in STATE_COLUMNS if c not in cols]
            raise SceneError(str(path), f"columns missing for identification: {missing}")
        import buoy as buoy_lib

        cyl = buoy_lib.named_buoy(buoy)
        pts = attachments if attachments else [(0.0, 0.0, cyl.z_b)] * n_att
        if len(pts) != n_att:
            raise SceneError("--attachment", f"{len(pts)} points for {n_att} force triples")
        forces = np.stack(
            [
                np.column_stack([_column(cols, data, f"F{i}_{c}", "N", path) for c in "xyz"])
                for i in range(n_att)
            ],
            axis=1,
        )
        rec.series = BodySeries.from_states(t, states, forces)
        rec.buoy = BuoyDescription.from_cylinder(cyl, pts, rho=rho, gravity=gravity)
        rec.label = buoy
    return rec


def write_csv(path: Path, rec: Record, signals=("tau_B", "tau_C")) -> None:
    """Write a record in the CSV layout (the body history and the named signals)."""
    s = rec.series
    head = [f"{c} [{u}]" for c, u in STATE_COLUMNS]
    cols = [s.time, *s.states().T]
    for i in range(s.forces.shape[1]):
        for j, c in enumerate("xyz"):
            head.append(f"F{i}_{c} [N]")
            cols.append(s.forces[:, i, j])
    for name in signals:
        if name.startswith("tau_") and name in rec.signals:
            head.append(f"{name} [N]")
            cols.append(rec.signals[name])
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(head)
        w.writerows(np.column_stack(cols).tolist())
