"""Body trajectories and OpenFOAM's ``tabulated6DoFMotion`` table (docs/cfd.md).

A :class:`Trajectory` holds the rigid motion of the mesh relative to its pose at the first
sample: the displacement ``d(t)`` [m] of the centre of gravity and the rotation matrix
``Q(t)`` that maps a point's initial position about the centre to its position at t, so
that a mesh point moves as ``p(t) = c + d(t) + Q(t) (p(0) - c)``. OpenFOAM's table stores
``(t ((dx dy dz) (rx ry rz)))`` with ``rx, ry, rz`` the angles [deg] of ``Q = Rx Ry Rz``
(its ``quaternion::XYZ`` order) about ``CofG``.

From a fem_mooring run (``/bodies/<name>/state`` of results.h5, docs/output.md): the body
frame maps to inertial components by ``R(b)^T`` (paper Eq. 3), so
``Q(t) = R(b(t))^T R(b(t0))`` and ``d(t) = O_X(t) - O_X(t0)``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from buoy.quaternion import rotation_matrix

from ..errors import SceneError

#: Significant digits of the table's numbers.
TABLE_DIGITS = 12


@dataclass(frozen=True)
class Trajectory:
    """Rigid motion relative to the first sample.

    Attributes:
        time: sample times [s], strictly increasing, starting at 0.
        displacement: (n, 3) displacement of the centre of gravity [m].
        rotation: (n, 3, 3) rotation of the body relative to its initial attitude.
        attitude0: (3, 3) initial attitude, body components to inertial (``R(b0)^T``).
        start: time of the first sample in the run it was taken from [s] (0 otherwise).
        preroll: table time at which the run's motion begins [s] (:func:`upright`; 0
            otherwise): the body's centre is at the mesh origin, its run position at
            ``start + preroll``.
    """

    time: np.ndarray
    displacement: np.ndarray
    rotation: np.ndarray
    attitude0: np.ndarray
    start: float = 0.0
    preroll: float = 0.0

    def __post_init__(self) -> None:
        t = np.asarray(self.time, float)
        if t.ndim != 1 or len(t) < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise SceneError("trajectory.time", "needs at least 2 finite, increasing times")
        n = len(t)
        if np.shape(self.displacement) != (n, 3) or np.shape(self.rotation) != (n, 3, 3):
            raise SceneError("trajectory", "displacement (n, 3) and rotation (n, 3, 3) needed")
        if not (np.all(np.isfinite(self.displacement)) and np.all(np.isfinite(self.rotation))):
            raise SceneError("trajectory", "displacement and rotation must be finite")

    @property
    def amplitude(self) -> float:
        """Largest distance of the centre from its start [m]."""
        return float(np.max(np.linalg.norm(self.displacement, axis=1)))

    def largest_speed(self, reach: float) -> float:
        """Largest speed of a body point within ``reach`` [m] of the centre [m/s].

        Over each interval between samples: the centre's speed ``|d_(k+1) - d_k| / dt``
        plus ``reach`` times the rotation rate (the angle of ``Q_(k+1) Q_k^T`` over dt),
        the bound the rim of a body of that reach attains when the two add up.
        """
        dt = np.diff(self.time)
        v = np.linalg.norm(np.diff(self.displacement, axis=0), axis=1) / dt
        rel = np.einsum("kij,klj->kil", self.rotation[1:], self.rotation[:-1])
        cos = np.clip(0.5 * (np.trace(rel, axis1=1, axis2=2) - 1.0), -1.0, 1.0)
        return float(np.max(v + float(reach) * np.arccos(cos) / dt))

    @property
    def euler_deg(self) -> np.ndarray:
        """(n, 3) angles [deg] with ``rotation = Rx(rx) Ry(ry) Rz(rz)``."""
        return np.degrees(np.array([euler_xyz(q) for q in self.rotation]))


def axis_rotation(axis: int, angle: float) -> np.ndarray:
    """Active rotation by ``angle`` [rad] about the coordinate axis 0, 1 or 2."""
    c, s = math.cos(angle), math.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    m = np.eye(3)
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def from_euler_xyz(angles) -> np.ndarray:
    """``Rx(a) Ry(b) Rz(c)`` for angles (a, b, c) [rad]."""
    a, b, c = (float(x) for x in angles)
    return axis_rotation(0, a) @ axis_rotation(1, b) @ axis_rotation(2, c)


def euler_xyz(q: np.ndarray) -> np.ndarray:
    """Angles (a, b, c) [rad] with ``q = Rx(a) Ry(b) Rz(c)``, b in [-pi/2, pi/2]."""
    b = math.asin(max(-1.0, min(1.0, float(q[0, 2]))))
    return np.array([math.atan2(-q[1, 2], q[2, 2]), b, math.atan2(-q[0, 1], q[0, 0])])


def from_body_states(time, states, window: tuple[float, float] | None = None) -> Trajectory:
    """The trajectory of fem_mooring body states ``[O_X, b, v^b, omega^b]`` (Eq. 14).

    Args:
        time: (n,) output times [s].  states: (n, >=7) states.
        window: ``(t0, t1)`` [s]; the samples inside, with time shifted to start at 0.
    """
    t = np.asarray(time, float)
    s = np.asarray(states, float)
    keep = (
        np.ones(len(t), bool)
        if window is None
        else (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    )
    t, s = t[keep], s[keep]
    if len(t) < 2:
        raise SceneError("trajectory.window", f"holds fewer than 2 samples: {window}")
    att = np.array([rotation_matrix(b).T for b in s[:, 3:7]])
    rot = np.einsum("nij,kj->nik", att, att[0])  # R(t)^T R(t0)
    return Trajectory(t - t[0], s[:, :3] - s[0, :3], rot, att[0], float(t[0]))


def _axis_angle(q: np.ndarray) -> tuple[np.ndarray, float]:
    """Unit axis and angle [rad] of a rotation matrix (angle in [0, pi))."""
    angle = math.acos(max(-1.0, min(1.0, 0.5 * (float(np.trace(q)) - 1.0))))
    w = np.array([q[2, 1] - q[1, 2], q[0, 2] - q[2, 0], q[1, 0] - q[0, 1]])
    norm = float(np.linalg.norm(w))
    if angle < 1e-12 or norm < 1e-12:
        return np.array([0.0, 0.0, 1.0]), 0.0
    return w / norm, angle


def _rodrigues(axis: np.ndarray, angle: float) -> np.ndarray:
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def upright(traj: Trajectory, preroll: float) -> Trajectory:
    """The same motion for a mesh of the body upright (``attitude0`` the identity).

    The table then carries the start attitude A0 as well: the body turns from upright to
    A0 about A0's axis over ``preroll`` [s] (a half-cosine in the angle, from rest), and
    the motion follows, its samples shifted by ``preroll`` and its rotations ``Q(t) A0``
    (upright points to their position at t). ``start`` moves back by ``preroll``, so that
    a time t of the new table is the run's time ``start + t`` after the pre-roll.

    Raises:
        SceneError: ``preroll`` not in (0, 100] s.
    """
    if not 0.0 < preroll <= 100.0:
        raise SceneError("--preroll", f"a pre-roll in (0, 100] s needed; got {preroll:g}")
    a0 = np.asarray(traj.attitude0, float)
    axis, angle = _axis_angle(a0)
    dt = float(np.min(np.diff(traj.time)))
    n = max(2, int(math.ceil(preroll / dt)))
    tau = np.linspace(0.0, preroll, n + 1)[:-1]
    ramp = 0.5 * (1.0 - np.cos(np.pi * tau / preroll))
    pre = np.array([_rodrigues(axis, r * angle) for r in ramp])
    return Trajectory(
        np.concatenate([tau, np.asarray(traj.time, float) + preroll]),
        np.concatenate([np.zeros((n, 3)), traj.displacement]),
        np.concatenate([pre, np.einsum("nij,jk->nik", traj.rotation, a0)]),
        np.eye(3),
        traj.start - preroll,
        traj.preroll + preroll,
    )


def from_results(path: Path, body: str | None = None, window=None, last_periods=None) -> Trajectory:
    """The trajectory of a body of a fem_mooring ``results.h5`` (docs/output.md).

    Args:
        path: results.h5 or its run directory.  body: the body's group name (the only one
            when None).  window: ``(t0, t1)`` [s].  last_periods: ``(n, T_p)``: the window is
            the last n periods of length T_p [s] (ignored when ``window`` is given).
    """
    import h5py

    path = Path(path)
    path = path / "results.h5" if path.is_dir() else path
    if not path.is_file():
        raise SceneError("trajectory", f"no results file {path}")
    with h5py.File(path, "r") as f:
        names = list(f.get("bodies", {}))
        if not names:
            raise SceneError("trajectory", f"{path} holds no bodies (/bodies/<name>/state)")
        name = body if body is not None else names[0]
        if name not in names:
            raise SceneError("trajectory.body", f"must be one of {', '.join(names)}; got {name!r}")
        t, s = f["time"][:], f[f"bodies/{name}/state"][:]
    if window is None and last_periods is not None:
        n, period = last_periods
        window = (t[-1] - n * period, t[-1])
    return from_body_states(t, s, window)


def sinusoid(
    amplitude: float,
    period: float,
    cycles: float,
    *,
    axis: int = 0,
    ramp: float = 1.0,
    dt: float | None = None,
) -> Trajectory:
    """Forced oscillation ``x = r(t) A sin(2 pi t / T)`` along a coordinate axis.

    ``r`` rises from 0 to 1 as a half cosine over ``ramp`` periods (so the motion starts
    from rest). Args: amplitude A [m], period T [s], cycles (total, ramp included),
    axis 0/1/2, dt sample interval [s] (T/100 by default).
    """
    return _translation(
        lambda t: amplitude * _ramp(t, ramp * period) * np.sin(2 * np.pi * t / period),
        cycles * period,
        dt or period / 100.0,
        axis,
    )


def towing(
    speed: float, duration: float, *, axis: int = 0, ramp: float = 2.0, dt: float = 0.02
) -> Trajectory:
    """Steady towing at ``speed`` [m/s] along -axis after a half-cosine ramp of ``ramp`` [s]."""

    def x(t):
        # integral of speed * r(t): r = (1 - cos(pi t / ramp)) / 2 on the ramp
        on = np.minimum(t, ramp)
        xr = 0.5 * (on - ramp / np.pi * np.sin(np.pi * on / ramp))
        return -speed * (xr + np.maximum(t - ramp, 0.0))

    return _translation(x, duration, dt, axis)


def _ramp(t: np.ndarray, length: float) -> np.ndarray:
    if length <= 0:
        return np.ones_like(t)
    return np.where(t < length, 0.5 * (1.0 - np.cos(np.pi * t / length)), 1.0)


def _translation(x, duration: float, dt: float, axis: int) -> Trajectory:
    if not (duration > 0 and dt > 0 and duration / dt < 1e7):
        raise SceneError("trajectory", f"duration {duration} and dt {dt} must be positive")
    n = int(round(duration / dt))
    t = np.linspace(0.0, n * dt, n + 1)
    d = np.zeros((n + 1, 3))
    d[:, axis] = x(t)
    return Trajectory(t, d, np.broadcast_to(np.eye(3), (n + 1, 3, 3)).copy(), np.eye(3))


def format_table(traj: Trajectory) -> str:
    """The ``tabulated6DoFMotion`` table: ``N ( (t ((x y z) (rx ry rz))) ... )``."""
    g = f"{{:.{TABLE_DIGITS}g}}"
    rows = []
    for t, d, r in zip(traj.time, traj.displacement, traj.euler_deg, strict=True):
        rows.append(
            f"({g.format(t)} (({' '.join(map(g.format, d))}) ({' '.join(map(g.format, r))})))"
        )
    return f"{len(rows)}\n(\n" + "\n".join(rows) + "\n)\n"


_ROW = re.compile(r"\(\s*([-+0-9.eEinfa]+)\s*\(\s*\(([^()]*)\)\s*\(([^()]*)\)\s*\)\s*\)")


def parse_table(text: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times [s], displacements (n, 3) [m] and angles (n, 3) [deg] of a table's text."""
    head = text.lstrip().split("(", 1)[0].split()
    rows = _ROW.findall(text)
    if not head or int(head[0]) != len(rows):
        raise SceneError("trajectory table", f"declares {head[:1]} rows, holds {len(rows)}")
    t = np.array([float(r[0]) for r in rows])
    d = np.array([[float(v) for v in r[1].split()] for r in rows])
    a = np.array([[float(v) for v in r[2].split()] for r in rows])
    return t, d, a


def read_table(path: Path) -> Trajectory:
    """The trajectory of a table file (attitude0 is the identity: the table does not store it)."""
    return read_table_text(Path(path).read_text())


def read_table_text(text: str) -> Trajectory:
    """The trajectory of a table's text (see :func:`read_table`)."""
    t, d, a = parse_table(text)
    rot = np.array([from_euler_xyz(np.radians(x)) for x in a])
    return Trajectory(t, d, rot, np.eye(3))


def transform_points(
    traj: Trajectory, k: int, points: np.ndarray, centre=(0.0, 0.0, 0.0)
) -> np.ndarray:
    """Positions at sample k of points given at the start: ``c + d + Q (p - c)``."""
    c = np.asarray(centre, float)
    return c + traj.displacement[k] + (np.asarray(points, float) - c) @ traj.rotation[k].T


def check_buoy(path: Path, buoy: str, body: str | None = None) -> None:
    """Refuse a ``buoy`` (a name of :data:`buoy.geometry.NAMED_BUOYS`) whose diameter and
    height are not those of the body in a ``results.h5`` (or its run directory): the CFD
    case would mesh another cylinder around that body's motion."""
    import h5py

    from buoy.geometry import NAMED_BUOYS

    path = Path(path)
    path = path / "results.h5" if path.is_dir() else path
    with h5py.File(path, "r") as f:
        names = list(f.get("bodies", {}))
        attrs = dict(f[f"bodies/{body or names[0]}"].attrs) if names else {}
    if "diameter" not in attrs or buoy not in NAMED_BUOYS:
        return  # no geometry recorded (older files) or an unknown name (refused elsewhere)
    d, h = float(attrs["diameter"]), float(attrs["height"])

    def same(c) -> bool:
        return abs(c.diameter - d) <= 1e-9 * d and abs(c.height - h) <= 1e-9 * h

    if same(NAMED_BUOYS[buoy]):
        return
    match = [n for n, c in NAMED_BUOYS.items() if same(c)]
    hint = f"give --buoy {match[0]}" if match else "no named buoy has that geometry"
    raise SceneError(
        "--buoy",
        f"{buoy}, but the body of {path} is a cylinder of D = {d:g} m, h = {h:g} m: {hint}",
    )
