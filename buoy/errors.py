"""Input validation helpers shared by the buoy library.

Every check raises :class:`ValueError` with a message that names the offending parameter
and the allowed range, so that a bad scene file is diagnosed at construction time and
never inside the time loop.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np


def require_positive(name: str, value: float, unit: str = "") -> float:
    """Return ``value`` as a float if it is finite and > 0, else raise ValueError.

    Args:
        name: Parameter name used in the error message.
        value: Value to check.
        unit: Unit shown in the message, e.g. ``"[kg]"``.

    Returns:
        The value converted to ``float``.
    """
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number > 0 {unit}, got {value!r}") from None
    if not (math.isfinite(x) and x > 0.0):
        raise ValueError(f"{name} must be a finite number > 0 {unit}, got {value!r}")
    return x


def require_finite(name: str, value: float, unit: str = "", minimum: float | None = None) -> float:
    """Return ``value`` as a float if finite (and >= ``minimum`` if given), else raise."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number {unit}, got {value!r}") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} must be a finite number {unit}, got {value!r}")
    if minimum is not None and x < minimum:
        raise ValueError(f"{name} must be >= {minimum} {unit}, got {value!r}")
    return x


def require_vector(name: str, value: Iterable[float], size: int = 3) -> np.ndarray:
    """Return ``value`` as a finite float array of shape ``(size,)``, else raise."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must contain finite numbers only, got {arr.tolist()}")
    return arr


def require_points(name: str, value: Iterable[Iterable[float]]) -> np.ndarray:
    """Return ``value`` as a finite float array of shape ``(n, 3)`` (n >= 0), else raise."""
    arr = np.asarray(value, dtype=float)
    if arr.size == 0:
        return np.zeros((0, 3))
    if arr.ndim == 1 and arr.shape == (3,):
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (n, 3), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must contain finite numbers only")
    return arr


def require_int(name: str, value: int, minimum: int) -> int:
    """Return ``value`` if it is an integer >= ``minimum``, else raise ValueError."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    if value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def require_choice(name: str, value: str, allowed: Iterable[str]) -> str:
    """Return ``value`` if it is one of ``allowed``, else raise ValueError listing them."""
    allowed = tuple(allowed)
    if value not in allowed:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, allowed))}; got {value!r}")
    return value
