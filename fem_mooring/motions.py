"""Prescribed end motions: small classes over one interface.

A motion is a callable ``t -> (r_b(t) [m], v_b(t) [m/s])`` that :class:`fem_mooring.ends.
Motion` evaluates once per stage into the ``fem.Constant`` values of the end's position and
velocity (the weak boundary data of the cable form; nothing is recompiled).  Every motion
is

    r_b(t) = r_ref + ρ(t) d(t),      v_b(t) = ρ'(t) d(t) + ρ(t) d'(t),

with its own displacement d(t) from the reference point r_ref and the common cosine ramp
ρ(t) = ½(1 − cos(π t/t_r)) for t < t_r, ρ = 1 after (ρ(0) = ρ'(0) = 0: an end whose d(0)
is bounded starts at r_ref, at rest; t_r = 0: no ramp).  The velocity is the exact time
derivative of the position, so the end's flux and its position never disagree.

A new motion type is one subclass of :class:`PrescribedMotion` (its ``displacement``) and a
:data:`MOTIONS` entry that reads its fields from a scene table.  Scene fields are
documented in ``docs/scenes.md``; :func:`parse_end` validates them.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from .errors import SceneError

Vec = np.ndarray


def cosine_ramp(t: float, t_ramp: float) -> tuple[float, float]:
    """ρ(t) = ½(1 − cos(π t/t_r)) on [0, t_r), 1 after, and ρ'(t) [1/s]."""
    if t_ramp > 0 and t < t_ramp:
        return (
            0.5 * (1.0 - np.cos(np.pi * t / t_ramp)),
            0.5 * np.pi / t_ramp * np.sin(np.pi * t / t_ramp),
        )
    return 1.0, 0.0


def smooth_step(tau: float, width: float) -> tuple[float, float]:
    """H(τ) = ½(1 − cos(π τ/w)) on [0, w), 0 before, 1 after, and H'(τ) [1/s] (w = 0: a jump)."""
    if tau < 0.0:
        return 0.0, 0.0
    if width > 0.0 and tau < width:
        return 0.5 * (1.0 - math.cos(math.pi * tau / width)), (
            0.5 * math.pi / width * math.sin(math.pi * tau / width)
        )
    return 1.0, 0.0


def smooth_step_integral(tau: float, width: float) -> float:
    """∫_0^τ H [s] of :func:`smooth_step`: ½(τ − w/π sin(π τ/w)) on [0, w), τ − w/2 after."""
    if tau < 0.0:
        return 0.0
    if width > 0.0 and tau < width:
        return 0.5 * (tau - width / math.pi * math.sin(math.pi * tau / width))
    return tau - 0.5 * width


class PrescribedMotion:
    """Base of the prescribed motions: r_b = r_ref + ρ d, v_b = ρ' d + ρ d'.

    Args:
        reference: r_ref [m], the point the ramp starts from.
        ramp_time: t_r [s] of the cosine ramp ρ (0: none).

    Attributes:
        period: the excitation period [s] of a periodic motion (else None); the default
            of ``time.periods`` and of the Fourier analysis.
    """

    name = "motion"
    period: float | None = None

    def __init__(self, reference, ramp_time: float = 0.0):
        self.reference = np.asarray(reference, dtype=float)
        self.ramp_time = float(ramp_time)

    def displacement(self, t: float) -> tuple[Vec, Vec]:
        """d(t) [m] and d'(t) [m/s] of the motion before the ramp."""
        raise NotImplementedError

    def __call__(self, t: float) -> tuple[Vec, Vec]:
        """(r_b(t) [m], v_b(t) [m/s])."""
        d, dd = self.displacement(t)
        rho, drho = cosine_ramp(t, self.ramp_time)
        return self.reference + rho * d, drho * d + rho * dd

    def position(self, t: float) -> Vec:
        """r_b(t) [m]."""
        return self(t)[0]

    def velocity(self, t: float) -> Vec:
        """v_b(t) [m/s]."""
        return self(t)[1]


class Circle(PrescribedMotion):
    """Fairlead on a circle about ``center`` in a vertical plane (paper §4.2).

    r(t) = c + ρ(t) a (cos(ωt + φ) ê + sin(ωt + φ) ẑ), ω = 2π/T_p, t_r = ramp_periods T_p:
    d(t) = a e(t) with ê the horizontal unit vector of the circle's plane.

    Args:
        center: c [m].  amplitude: a [m].  period: T_p [s].  ramp_periods: t_r/T_p [-].
        phase: φ [rad].  direction: ê (normalised here; default x̂: the x–z plane).
    """

    name = "circle"

    def __init__(self, center, amplitude, period, ramp_periods=2.0, phase=0.0, direction=(1, 0, 0)):
        super().__init__(center, ramp_periods * period)
        eh = np.asarray(direction, dtype=float)
        self.eh = eh / np.linalg.norm(eh)
        self.amplitude, self.period, self.phase = float(amplitude), float(period), float(phase)
        self.omega = 2.0 * np.pi / period
        self._eh = tuple(float(v) for v in self.eh)
        self._ref = tuple(float(v) for v in self.reference)

    def _unit(self, t):
        ph = self.omega * t + self.phase
        ez = np.array([0.0, 0.0, 1.0])
        e = np.cos(ph) * self.eh + np.sin(ph) * ez
        de = self.omega * (-np.sin(ph) * self.eh + np.cos(ph) * ez)
        return e, de

    def displacement(self, t):
        e, de = self._unit(t)
        return self.amplitude * e, self.amplitude * de

    def __call__(self, t):
        # the base class's formula with the factors in this order (a ρ e): the arithmetic
        # the regression data of the circle scenes were computed with, bit for bit.  Written
        # out per component with the same operations as NumPy's element-wise ones (the
        # trigonometric functions stay NumPy's, which differ from ``math``'s in the last
        # bit): this runs several times per time step.
        rho, drho = cosine_ramp(t, self.ramp_time)
        ph = self.omega * t + self.phase
        c, s = float(np.cos(ph)), float(np.sin(ph))
        a, om, ar = self.amplitude, self.omega, self.amplitude * rho
        pos, vel = [], []
        for i in range(3):
            eh, ez = self._eh[i], _EZ[i]
            e = c * eh + s * ez
            de = om * (-s * eh + c * ez)
            pos.append(self._ref[i] + ar * e)
            vel.append(a * (drho * e + rho * de))
        return np.array(pos), np.array(vel)


_EZ = (0.0, 0.0, 1.0)


class Sine(PrescribedMotion):
    """Harmonic motion along a vector: d(t) = A sin(2π t/T + φ).

    Args:
        center: r_ref [m].  amplitude: A, a vector [m].  period: T [s].  phase: φ [rad].
        ramp_periods: t_r/T [-].
    """

    name = "sine"

    def __init__(self, center, amplitude, period, phase=0.0, ramp_periods=2.0):
        super().__init__(center, ramp_periods * period)
        self.amplitude = np.asarray(amplitude, dtype=float)
        self.period, self.phase = float(period), float(phase)
        self.omega = 2.0 * np.pi / period

    def displacement(self, t):
        ph = self.omega * t + self.phase
        return self.amplitude * np.sin(ph), self.amplitude * (self.omega * np.cos(ph))


class Ramp(PrescribedMotion):
    """Move by D at the speed D/τ, starting at t_0, the velocity's corners smoothed over w.

    The velocity is (D/τ)(H(t − t_0) − H(t − t_0 − τ)) with H the cosine step of width w
    (:func:`smooth_step`; w = 0: a constant-speed ramp from t_0 to t_0 + τ with velocity
    jumps): it rises over [t_0, t_0 + w], holds D/τ, falls over [t_0 + τ, t_0 + τ + w],
    and the end comes to rest at r_ref + D.

    Args:
        start: r_ref [m].  displacement: D [m].  duration: τ [s].  t_start: t_0 [s].
        smoothing: w [s], 0 ≤ w ≤ τ.
    """

    name = "ramp"

    def __init__(self, start, displacement, duration, t_start=0.0, smoothing=0.0):
        super().__init__(start)
        self.D = np.asarray(displacement, dtype=float)
        self.duration, self.t_start, self.smoothing = float(duration), float(t_start), smoothing

    def displacement(self, t):
        tau, w, T = t - self.t_start, self.smoothing, self.duration
        dist = smooth_step_integral(tau, w) - smooth_step_integral(tau - T, w)
        speed = smooth_step(tau, w)[0] - smooth_step(tau - T, w)[0]
        return self.D * (dist / T), self.D * (speed / T)


class Step(PrescribedMotion):
    """A step by D at t_0, smoothed over w: d(t) = D H(t − t_0) (:func:`smooth_step`).

    Args:
        start: r_ref [m].  displacement: D [m].  t_start: t_0 [s].  smoothing: w > 0 [s].
    """

    name = "step"

    def __init__(self, start, displacement, t_start=0.0, smoothing=1.0):
        super().__init__(start)
        self.D = np.asarray(displacement, dtype=float)
        self.t_start, self.smoothing = float(t_start), float(smoothing)

    def displacement(self, t):
        h, dh = smooth_step(t - self.t_start, self.smoothing)
        return self.D * h, self.D * dh


INTERPOLATIONS = {
    "cubic": "C2 cubic spline (not-a-knot): position error O(Δt⁴), velocity O(Δt³)",
    "hermite": "cubic Hermite through the given velocities: position O(Δt⁴), velocity O(Δt³)",
}


class Table(PrescribedMotion):
    """A sampled trajectory, interpolated: d(t) = p(t) − p(0), r_ref = p(0).

    Args:
        time: sample times t_i [s], strictly increasing, t_0 ≤ 0.
        position: (n, 3) positions p_i [m].
        velocity: (n, 3) velocities [m/s] for ``hermite`` (else None).
        interpolation: a key of :data:`INTERPOLATIONS`; v_b is the derivative of the
            interpolant.
        ramp_time: t_r [s].
    """

    name = "table"

    def __init__(self, time, position, velocity=None, interpolation="cubic", ramp_time=0.0):
        from scipy.interpolate import CubicHermiteSpline, CubicSpline

        t = np.asarray(time, dtype=float)
        p = np.asarray(position, dtype=float)
        if interpolation == "hermite":
            self.spline = CubicHermiteSpline(t, p, np.asarray(velocity, float), axis=0)
        else:
            self.spline = CubicSpline(t, p, axis=0, bc_type="not-a-knot")
        self.dspline = self.spline.derivative()
        self.interpolation = interpolation
        self.t_last = float(t[-1])
        super().__init__(self.spline(0.0), ramp_time)

    def displacement(self, t):
        return self.spline(t) - self.reference, self.dspline(t)


# ------------------------------------------------------------------ scene fields -------
def _num(d, key, path, lo=-math.inf, hi=math.inf, default=None, *, lo_open=False):
    """A finite number in [lo, hi] (or (lo, hi] with ``lo_open``); ``default`` if absent."""
    p = f"{path}.{key}"
    if key not in d:
        if default is None:
            raise SceneError(p, "missing (required)")
        return float(default)
    v = d[key]
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise SceneError(p, f"expected a finite number, got {v!r}")
    if (v <= lo if lo_open else v < lo) or v > hi:
        raise SceneError(p, f"{v!r} out of range {'(' if lo_open else '['}{lo:g}, {hi:g}]")
    return float(v)


def _vec(d, key, path, default=None, unit="m"):
    p = f"{path}.{key}"
    if key not in d:
        if default is None:
            raise SceneError(p, "missing (required)")
        return np.asarray(default, float)
    v = d[key]
    if not isinstance(v, list) or len(v) != 3:
        raise SceneError(p, f"expected a list of 3 numbers [{unit}], got {v!r}")
    for i, c in enumerate(v):
        if isinstance(c, bool) or not isinstance(c, int | float) or not math.isfinite(c):
            raise SceneError(f"{p}[{i}]", f"expected a finite number [{unit}], got {c!r}")
    return np.array(v, dtype=float)


def _keys(d, path, allowed):
    for k in d:
        if k not in allowed:
            raise SceneError(f"{path}.{k}", f"unknown key; allowed: {', '.join(sorted(allowed))}")


def _ramp_time(d, path, period=None, default_periods=0.0):
    """t_r [s] from ``ramp_time`` [s] or (periodic motions) ``ramp_periods`` [-]."""
    if "ramp_time" in d and "ramp_periods" in d:
        raise SceneError(f"{path}.ramp_time", "give either ramp_time or ramp_periods, not both")
    if "ramp_periods" in d:
        if period is None:
            raise SceneError(f"{path}.ramp_periods", "only for periodic motions; use ramp_time")
        return _num(d, "ramp_periods", path, 0.0, 100.0) * period
    default = default_periods * period if period else 0.0
    return _num(d, "ramp_time", path, 0.0, 1e6, default)


def _circle(d, path, base):
    _keys(
        d,
        path,
        {"type", "motion", "center", "amplitude", "period", "ramp_periods", "phase", "direction"},
    )
    c = _vec(d, "center", path)
    amp = _num(d, "amplitude", path, 0.0, 100.0)
    period = _num(d, "period", path, 0.0, 1e4, lo_open=True)
    ramp = _num(d, "ramp_periods", path, 0.0, 100.0, 2.0)
    phase = _num(d, "phase", path, -10.0, 10.0, 0.0)
    direc = _vec(d, "direction", path, (1.0, 0.0, 0.0), unit="-")
    if abs(direc[2]) > 0 or np.linalg.norm(direc) == 0:
        raise SceneError(f"{path}.direction", "must be a non-zero horizontal vector [-]")
    return Circle(c, amp, period, ramp, phase, direc)


def _sine(d, path, base):
    _keys(
        d,
        path,
        {"type", "motion", "center", "amplitude", "period", "phase", "ramp_periods", "ramp_time"},
    )
    period = _num(d, "period", path, 0.0, 1e4, lo_open=True)
    amp = _vec(d, "amplitude", path)
    if np.linalg.norm(amp) > 100.0:
        raise SceneError(f"{path}.amplitude", "|A| out of range [0, 100] m")
    sine = Sine(_vec(d, "center", path), amp, period, _num(d, "phase", path, -10.0, 10.0, 0.0))
    sine.ramp_time = _ramp_time(d, path, period, default_periods=2.0)
    return sine


def _ramp(d, path, base):
    _keys(
        d,
        path,
        {
            "type",
            "motion",
            "start",
            "displacement",
            "duration",
            "t_start",
            "smoothing",
            "ramp_time",
        },
    )
    duration = _num(d, "duration", path, 0.0, 1e6, lo_open=True)
    smoothing = _num(d, "smoothing", path, 0.0, duration, 0.0)
    m = Ramp(
        _vec(d, "start", path),
        _vec(d, "displacement", path),
        duration,
        _num(d, "t_start", path, 0.0, 1e7, 0.0),
        smoothing,
    )
    m.ramp_time = _ramp_time(d, path)
    return m


def _step(d, path, base):
    _keys(d, path, {"type", "motion", "start", "displacement", "t_start", "smoothing", "ramp_time"})
    m = Step(
        _vec(d, "start", path),
        _vec(d, "displacement", path),
        _num(d, "t_start", path, 0.0, 1e7, 0.0),
        _num(d, "smoothing", path, 0.0, 1e6, lo_open=True),
    )
    m.ramp_time = _ramp_time(d, path)
    return m


TABLE_COLUMNS = ("time", "x", "y", "z")
VELOCITY_COLUMNS = ("vx", "vy", "vz")


def read_csv(path: Path, field: str) -> dict[str, list[float]]:
    """Columns of a CSV file with a header row (``time, x, y, z[, vx, vy, vz]``).

    Raises:
        SceneError: (``field``) unreadable file, a ragged row or a value that is no number.
    """
    try:
        with open(path, newline="") as f:
            rows = [r for r in csv.reader(f) if r and not r[0].lstrip().startswith("#")]
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(field, f"cannot read {path} ({exc})") from None
    if not rows:
        raise SceneError(
            field, f"{path} is empty; expected a header row {', '.join(TABLE_COLUMNS)}"
        )
    head = [h.strip() for h in rows[0]]
    cols: dict[str, list[float]] = {h: [] for h in head}
    for i, row in enumerate(rows[1:], start=2):
        if len(row) != len(head):
            raise SceneError(field, f"{path} row {i}: {len(row)} values, header has {len(head)}")
        for h, v in zip(head, row, strict=True):
            try:
                cols[h].append(float(v))
            except ValueError:
                raise SceneError(
                    field, f"{path} row {i}, column {h}: {v!r} is not a number"
                ) from None
    return cols


def _table_columns(d, path, base):
    """The table's columns, inline or from ``file`` (relative to the scene file)."""
    if "file" in d:
        if any(k in d for k in (*TABLE_COLUMNS, *VELOCITY_COLUMNS)):
            raise SceneError(f"{path}.file", "give either file or inline columns, not both")
        f = d["file"]
        if not isinstance(f, str):
            raise SceneError(f"{path}.file", f"expected a path (string), got {f!r}")
        p = Path(f) if base is None or Path(f).is_absolute() else Path(base) / f
        return read_csv(p, f"{path}.file"), f"{path}.file"
    cols = {}
    for k in (*TABLE_COLUMNS, *VELOCITY_COLUMNS):
        if k in d:
            v = d[k]
            if not isinstance(v, list) or any(
                isinstance(c, bool) or not isinstance(c, int | float) for c in v
            ):
                raise SceneError(f"{path}.{k}", "expected a list of numbers")
            cols[k] = [float(c) for c in v]
    return cols, path


def _check_columns(cols, where, needed):
    for k in needed:
        if k not in cols:
            raise SceneError(f"{where}", f"missing column {k!r}; needed: {', '.join(needed)}")
    n = len(cols["time"])
    for k in needed:
        a = np.asarray(cols[k], float)
        if len(a) != n:
            raise SceneError(where, f"column {k!r} has {len(a)} values, time has {n}")
        if not np.all(np.isfinite(a)):
            i = int(np.flatnonzero(~np.isfinite(a))[0])
            raise SceneError(where, f"column {k!r}, value {i + 1}: {a[i]!r} is not finite")
    t = np.asarray(cols["time"], float)
    if n < 4:
        raise SceneError(where, f"needs at least 4 rows, got {n}")
    if np.any(np.diff(t) <= 0):
        i = int(np.flatnonzero(np.diff(t) <= 0)[0])
        raise SceneError(
            where, f"time must increase strictly; value {i + 2}: {t[i + 1]!r} s after {t[i]!r} s"
        )
    if t[0] > 0:
        raise SceneError(where, f"time starts at {t[0]!r} s; the table must cover t = 0")
    return t


def _table(d, path, base):
    _keys(
        d,
        path,
        {"type", "motion", "file", "interpolation", "ramp_time", *TABLE_COLUMNS, *VELOCITY_COLUMNS},
    )
    interp = d.get("interpolation", "cubic")
    if interp not in INTERPOLATIONS:
        raise SceneError(
            f"{path}.interpolation", f"{interp!r} not allowed; allowed: {', '.join(INTERPOLATIONS)}"
        )
    cols, where = _table_columns(d, path, base)
    needed = TABLE_COLUMNS + (VELOCITY_COLUMNS if interp == "hermite" else ())
    t = _check_columns(cols, where, needed)
    pos = np.column_stack([cols[k] for k in "xyz"])
    vel = np.column_stack([cols[k] for k in VELOCITY_COLUMNS]) if interp == "hermite" else None
    return Table(t, pos, vel, interp, _ramp_time(d, path))


REQUIRED_NAME = object()

#: motion name -> parser(table, field path, scene directory) -> PrescribedMotion
MOTIONS = {"circle": _circle, "sine": _sine, "ramp": _ramp, "step": _step, "table": _table}


def parse_motion(d: dict, path: str, base: Path | None = None) -> PrescribedMotion:
    """The motion of an end table ``{type = "motion", motion = NAME, ...}`` (or the legacy
    ``{type = "circle", ...}``).

    Args:
        d: the end's table.  path: its field path (``lines[0].end``).
        base: directory that relative ``file`` paths start from (the scene file's).

    Raises:
        SceneError: naming the field and the allowed range.
    """
    if d.get("type") == "circle" and "motion" in d:
        raise SceneError(f"{path}.motion", 'not used by type "circle"; or use type = "motion"')
    name = "circle" if d.get("type") == "circle" else d.get("motion", REQUIRED_NAME)
    if not isinstance(name, str) or name not in MOTIONS:
        allowed = ", ".join(MOTIONS)
        if name is REQUIRED_NAME:
            raise SceneError(f"{path}.motion", f"missing (required); allowed: {allowed}")
        raise SceneError(f"{path}.motion", f"{name!r} not allowed; allowed: {allowed}")
    return MOTIONS[name](d, path, base)


def check_coverage(motion: PrescribedMotion, path: str, t_end: float) -> None:
    """A table must cover the run: refuse one that ends before ``time.t_end`` [s]."""
    last = getattr(motion, "t_last", math.inf)
    if last < t_end * (1.0 - 1e-12):
        raise SceneError(
            f"{path}.time", f"the table ends at {last:g} s, before time.t_end = {t_end:g} s"
        )


def excitation_period(end: dict) -> float | None:
    """Period [s] of an end table's periodic motion (circle, sine), else None."""
    if not isinstance(end, dict):
        return None
    if end.get("type") == "circle" or (
        end.get("type") == "motion" and end.get("motion") in ("circle", "sine")
    ):
        p = end.get("period")
        if isinstance(p, int | float) and not isinstance(p, bool):
            return float(p)
    return None


__all__ = [
    "MOTIONS",
    "Circle",
    "PrescribedMotion",
    "Ramp",
    "Sine",
    "Step",
    "Table",
    "cosine_ramp",
    "parse_motion",
]
