"""``[environment.waves]``: the scene table of the waves, validated into a :class:`WaveField`.

Out of range means: a period outside [PERIOD_MIN, PERIOD_MAX] s, a regular wave above
Miche's breaking limit H ≤ 0.142 L tanh(kh) for its period at the scene's depth, a sea whose
Hs exceeds the limiting steepness Hs ≤ L_p tanh(k_p h)/15 at T_p, and the ranges of
:data:`AIRY` and :data:`JONSWAP`.  Each error names the field and the allowed range.
"""

from __future__ import annotations

import math
from typing import Any

from .errors import SceneError
from .motions import _keys, _num
from .waves import MICHE, SEA_STEEPNESS, WaveField, airy, jonswap_sea, wave_number

TYPES = ("airy", "jonswap")
STRETCHING = ("wheeler", "none")
PERIOD_MIN, PERIOD_MAX = 0.5, 60.0  # [s]
#: field: (default, lo, hi) of the regular wave (None: required); angles in degrees.  The
#: lower bounds of heights and periods are open, the others closed.
AIRY = {
    "height": (None, 0.0, 50.0),
    "period": (None, PERIOD_MIN, PERIOD_MAX),
    "direction": (0.0, -360.0, 360.0),
    "phase": (0.0, -360.0, 360.0),
}
#: field: (default, lo, hi) of the JONSWAP sea.
JONSWAP = {
    "hs": (None, 0.0, 30.0),
    "tp": (None, PERIOD_MIN, PERIOD_MAX),
    "gamma": (3.3, 1.0, 7.0),
    "direction": (0.0, -360.0, 360.0),
}
MAX_COMPONENTS = 200
COMMON = {"type", "stretching", "ramp_time"}


def parse_waves(d: Any, depth: float, g: float, path: str = "environment.waves") -> WaveField:
    """The :class:`WaveField` of a ``[environment.waves]`` table (depth h [m], gravity g)."""
    if not isinstance(d, dict):
        raise SceneError(path, f"expected a table, got {type(d).__name__}")
    kind = d.get("type")
    if kind not in TYPES:
        why = "missing (required)" if kind is None else f"{kind!r} not allowed"
        raise SceneError(f"{path}.type", f"{why}; allowed: {', '.join(TYPES)}")
    stretching = d.get("stretching", "wheeler")
    if stretching not in STRETCHING:
        raise SceneError(
            f"{path}.stretching", f"{stretching!r} not allowed; allowed: {', '.join(STRETCHING)}"
        )
    if kind == "airy":
        _keys(d, path, COMMON | set(AIRY))
        p = _fields(d, path, AIRY)
        _breaking(p["height"], p["period"], depth, g, MICHE, f"{path}.height", "H")
        ramp = _num(d, "ramp_time", path, 0.0, 1e4, 2.0 * p["period"])
        return airy(
            p["height"], p["period"], depth, g=g, direction=p["direction"], phase=p["phase"],
            stretching=stretching, ramp_time=ramp,
        )  # fmt: skip
    _keys(d, path, COMMON | set(JONSWAP) | {"seed", "components", "frequency_range"})
    p = _fields(d, path, JONSWAP)
    _breaking(p["hs"], p["tp"], depth, g, SEA_STEEPNESS, f"{path}.hs", "Hs")
    seed = _integer(d, "seed", path, 0, 2**63 - 1, 0)
    n = _integer(d, "components", path, 1, MAX_COMPONENTS, 30)
    wp = 2.0 * math.pi / p["tp"]
    band = _frequency_range(d, path, wp)
    ramp = _num(d, "ramp_time", path, 0.0, 1e4, 2.0 * p["tp"])
    return jonswap_sea(
        p["hs"], p["tp"], depth, g=g, gamma=p["gamma"], direction=p["direction"], seed=seed,
        components=n, frequency_range=band, stretching=stretching, ramp_time=ramp,
    )  # fmt: skip


def _fields(d, path, spec) -> dict[str, float]:
    return {k: _num(d, k, path, lo, hi, df, lo_open=df is None) for k, (df, lo, hi) in spec.items()}


def _breaking(height, period, depth, g, limit, field, name) -> None:
    """Refuse a height above ``limit`` · L tanh(kh) at ``period`` and ``depth``."""
    k = wave_number(2.0 * math.pi / period, depth, g)
    h_max = limit * (2.0 * math.pi / k) * math.tanh(k * depth)
    if height > h_max:
        raise SceneError(
            field,
            f"{height:g} m breaks: {name} ≤ {limit:.4g} L tanh(kh) = {h_max:.4g} m for a period "
            f"of {period:g} s at depth {depth:g} m (L = {2 * math.pi / k:.4g} m); "
            f"allowed (0, {h_max:.4g}] m",
        )


def _integer(d, key, path, lo, hi, default) -> int:
    if key not in d:
        return default
    v = d[key]
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise SceneError(f"{path}.{key}", f"expected an integer in [{lo}, {hi}], got {v!r}")
    return int(v)


def _frequency_range(d, path, wp) -> tuple[float, float]:
    """[ω_lo, ω_hi] [rad/s] around the peak ω_p (default [0.5, 3] ω_p)."""
    v = d.get("frequency_range", [0.5 * wp, 3.0 * wp])
    ok = (
        isinstance(v, list)
        and len(v) == 2
        and all(isinstance(c, int | float) and not isinstance(c, bool) for c in v)
        and 0.0 < v[0] < wp < v[1] <= 20.0 * wp
    )
    if not ok:
        raise SceneError(
            f"{path}.frequency_range",
            f"expected [w_lo, w_hi] [rad/s] with 0 < w_lo < w_p = {wp:.4g} < w_hi ≤ "
            f"{20 * wp:.4g} (20 w_p), got {v!r}",
        )
    return float(v[0]), float(v[1])
