"""Initial state of a line: a displacement and a velocity added along s at t = 0.

``[lines.initial]`` of a scene adds, to the static state (or, with ``statics.enabled =
false``, to the initial guess), a displacement profile d(s) [m] and/or a velocity profile
w(s) [m/s] along the unstretched coordinate s ∈ [0, L]:

    r(s) ← r(s) + d(s),      q(s) ← q(s) + d'(s),      v(s) ← v(s) + w(s),

so that q = ∂r/∂s stays the derivative of the position.  A profile is a half-sine mode
A sin(nπ s/L) ê (amplitude A [m] or [m/s], mode number n, direction ê), a table along s
(columns ``s, x, y, z``, inline or a CSV file, interpolated by a not-a-knot cubic spline),
or a list of these (summed).  Used for decay tests and textbook experiments (a plucked
string); see ``docs/scenes.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import SceneError
from .motions import _keys, _num, _vec, read_csv


@dataclass(frozen=True)
class Mode:
    """A half-sine mode A sin(nπ s/L) ê.

    Attributes:
        amplitude: A [m] (displacement) or [m/s] (velocity).  number: n ≥ 1.
        direction: unit vector ê.  length: L [m].
    """

    amplitude: float
    number: int
    direction: tuple
    length: float

    def __call__(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(value, derivative along s) at s [m], shapes s.shape + (3,)."""
        k = self.number * math.pi / self.length
        e = np.asarray(self.direction)
        s = np.asarray(s, float)[..., None]
        return self.amplitude * np.sin(k * s) * e, self.amplitude * k * np.cos(k * s) * e


class Profile:
    """A tabulated profile p(s) along s, a not-a-knot cubic spline (linear for 2 or 3 rows).

    Args:
        s: stations [m], strictly increasing, covering [0, L].  values: (n, 3).
    """

    def __init__(self, s, values):
        from scipy.interpolate import CubicSpline, make_interp_spline

        s, values = np.asarray(s, float), np.asarray(values, float)
        if len(s) >= 4:
            self.spline = CubicSpline(s, values, axis=0, bc_type="not-a-knot")
        else:
            self.spline = make_interp_spline(s, values, k=1, axis=0)
        self.dspline = self.spline.derivative()

    def __call__(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self.spline(s), self.dspline(s)


@dataclass(frozen=True)
class InitialSpec:
    """What ``[lines.initial]`` adds to a line's state at t = 0.

    Attributes:
        displacement: profiles d(s) [m] (summed).  velocity: profiles w(s) [m/s] (summed).
    """

    displacement: tuple = ()
    velocity: tuple = ()

    def apply(self, system, k: int, x: np.ndarray) -> None:
        """Add the profiles to line k of the cable state ``x`` (in place)."""
        X = x.reshape(-1, 9)
        nodes = system.line_nodes[k]
        s = system.lines[k].s_nodes
        for prof in self.displacement:
            d, ds = prof(s)
            X[nodes, 0:3] += d
            X[nodes, 6:9] += ds
        for prof in self.velocity:
            X[nodes, 3:6] += prof(s)[0]


def apply_initial(system, lines, x: np.ndarray) -> np.ndarray:
    """Add every line's ``initial`` profiles to the cable part of ``x`` (in place); ``x``."""
    cable = x[: system.size]
    for k, spec in enumerate(lines):
        if spec.initial is not None:
            spec.initial.apply(system, k, cable)
    return x


def _mode(d, path, length, unit):
    _keys(d, path, {"mode", "amplitude", "direction"})
    n = d.get("mode")
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 1000:
        raise SceneError(f"{path}.mode", f"expected an integer mode number in [1, 1000], got {n!r}")
    amp = _num(d, "amplitude", path, -1e3, 1e3)
    e = _vec(d, "direction", path, unit="-")
    norm = float(np.linalg.norm(e))
    if norm == 0.0:
        raise SceneError(f"{path}.direction", "must be a non-zero vector [-]")
    return Mode(amp, n, tuple(e / norm), length)


def _profile_table(d, path, length, base):
    _keys(d, path, {"file", "s", "x", "y", "z"})
    if "file" in d:
        if any(k in d for k in "sxyz"):
            raise SceneError(f"{path}.file", "give either file or inline columns, not both")
        f = d["file"]
        if not isinstance(f, str):
            raise SceneError(f"{path}.file", f"expected a path (string), got {f!r}")
        p = Path(f) if base is None or Path(f).is_absolute() else Path(base) / f
        cols, where = read_csv(p, f"{path}.file"), f"{path}.file"
    else:
        cols, where = {}, path
        for k in "sxyz":
            v = d.get(k)
            if v is None:
                continue
            if not isinstance(v, list) or any(
                isinstance(c, bool) or not isinstance(c, int | float) for c in v
            ):
                raise SceneError(f"{path}.{k}", "expected a list of numbers")
            cols[k] = [float(c) for c in v]
    for k in "sxyz":
        if k not in cols:
            raise SceneError(where, f"missing column {k!r}; needed: s, x, y, z")
        if len(cols[k]) != len(cols["s"]):
            raise SceneError(
                where, f"column {k!r} has {len(cols[k])} values, s has {len(cols['s'])}"
            )
        if not np.all(np.isfinite(cols[k])):
            raise SceneError(where, f"column {k!r} has a value that is not finite")
    s = np.asarray(cols["s"], float)
    if len(s) < 2 or np.any(np.diff(s) <= 0):
        raise SceneError(where, "s must have at least 2 rows and increase strictly [m]")
    tol = 1e-9 * length
    if s[0] > tol or s[-1] < length - tol:
        raise SceneError(where, f"s covers [{s[0]:g}, {s[-1]:g}] m; it must cover [0, {length:g}]")
    return Profile(s, np.column_stack([cols[k] for k in "xyz"]))


def _profiles(v, path, length, base, unit):
    items = v if isinstance(v, list) else [v]
    if not items:
        raise SceneError(path, "expected a profile table or a non-empty list of them")
    out = []
    for i, item in enumerate(items):
        p = f"{path}[{i}]" if isinstance(v, list) else path
        if not isinstance(item, dict):
            raise SceneError(
                p,
                f"expected a table {{mode, amplitude, direction}} or {{s, x, y, z}}, got {item!r}",
            )
        out.append(
            _mode(item, p, length, unit)
            if "mode" in item
            else _profile_table(item, p, length, base)
        )
    return tuple(out)


def parse_initial(d, path: str, length: float, base: Path | None = None, held=(True, True)):
    """The ``[lines.initial]`` table of a line (None when absent).

    Args:
        d: the table (or None).  path: its field path.  length: the line's L [m].
        base: directory of relative ``file`` paths.  held: whether the ends at s = 0, L
            are held (fixed, moving, on a body): a displacement must vanish there.

    Raises:
        SceneError: naming the field and the allowed values.
    """
    if d is None:
        return None
    if not isinstance(d, dict):
        raise SceneError(path, f"expected a table, got {type(d).__name__}")
    _keys(d, path, {"displacement", "velocity"})
    disp = (
        _profiles(d["displacement"], f"{path}.displacement", length, base, "m")
        if "displacement" in d
        else ()
    )
    vel = (
        _profiles(d["velocity"], f"{path}.velocity", length, base, "m/s") if "velocity" in d else ()
    )
    for s, h, where in ((0.0, held[0], "s = 0"), (length, held[1], f"s = L = {length:g} m")):
        if h and disp:
            val = sum(np.linalg.norm(p(np.array([s]))[0]) for p in disp)
            if val > 1e-6 * max(length, 1.0):
                raise SceneError(
                    f"{path}.displacement",
                    f"must vanish at the held end {where} (it is {val:g} m there)",
                )
    return InitialSpec(disp, vel)
