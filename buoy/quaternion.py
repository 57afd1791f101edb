"""Unit-quaternion attitude kinematics (paper Eqs. 3 and 6).

Convention. The unit quaternion ``b = [b0, b1, b2, b3]`` (scalar first) describes the
attitude of the body frame I = {i, j, k} relative to the inertial frame X = {x, y, z}.
``R(b)`` (Eq. 3) transforms vector *components* from the inertial frame to the body frame,
``v_body = R @ v_inertial``; its transpose ``R.T`` transforms body components to inertial
ones. Equivalently ``R.T`` is the active rotation by the angle ``2 acos(b0)`` about the
axis ``(b1, b2, b3)``. The attitude rate (Eq. 6) takes the angular velocity in body
components.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from . import kernels


def _components(b: Sequence[float]) -> tuple[float, float, float, float, float]:
    b0, b1, b2, b3 = (float(c) for c in b)
    n2 = b0 * b0 + b1 * b1 + b2 * b2 + b3 * b3
    if not (0.0 < n2 < math.inf):
        raise ValueError(
            f"quaternion must be finite and non-zero (|b|^2 in (0, inf)), got {list(b)}"
        )
    return b0, b1, b2, b3, n2


def validate_quaternion(b: Sequence[float]) -> np.ndarray:
    """Return ``b`` as a float array of shape (4,) after checking it is finite and non-zero.

    Raises:
        ValueError: If ``b`` has the wrong length, is zero, or has non-finite entries.
    """
    arr = np.asarray(b, dtype=float)
    if arr.shape != (4,):
        raise ValueError(f"quaternion must have shape (4,), got shape {arr.shape}")
    _components(arr)
    return arr


def normalise(b: Sequence[float]) -> np.ndarray:
    """Return the unit quaternion ``b / |b|`` (raises ValueError for zero or non-finite b)."""
    b0, b1, b2, b3, n2 = _components(validate_quaternion(b))
    return np.array([b0, b1, b2, b3]) / math.sqrt(n2)


def rotation_matrix(b: Sequence[float]) -> np.ndarray:
    """Rotation matrix R(b) of Eq. 3, inertial -> body components.

    ``R = sigma_b I + B + antisymmetric part``, with ``B_ij = 2 b_i b_j`` and
    ``sigma_b = b0^2 - b1^2 - b2^2 - b3^2``. A non-unit ``b`` is normalised implicitly
    (every entry is divided by ``|b|^2``), so R is always orthogonal.

    Args:
        b: Quaternion ``[b0, b1, b2, b3]``.

    Returns:
        R, shape (3, 3): ``v_body = R @ v_inertial``.
    """
    b0, b1, b2, b3, n2 = _components(b)
    return np.array(kernels.rotation(b0, b1, b2, b3, n2)).reshape(3, 3)


def quaternion_rate(b: Sequence[float], omega: Sequence[float], gain: float = 0.0) -> np.ndarray:
    """Quaternion rate of Eq. 6 with an optional norm-restoring (Baumgarte-type) term.

    ``db/dt = 1/2 Q(b) [0, omega] + gain (1 - |b|^2) b``. The second term vanishes on the
    unit sphere and pulls a drifting ``|b|`` back to 1 at the rate ``2 gain`` [1/s].

    Args:
        b: Quaternion ``[b0, b1, b2, b3]``.
        omega: Angular velocity in body components [rad/s].
        gain: Norm-restoring gain [1/s], >= 0.

    Returns:
        ``db/dt``, shape (4,) [1/s].
    """
    b0, b1, b2, b3, n2 = _components(b)
    wx, wy, wz = (float(w) for w in omega)
    return np.array(kernels.quat_rate(b0, b1, b2, b3, wx, wy, wz, gain * (1.0 - n2)))


def from_axis_angle(axis: Sequence[float], angle: float) -> np.ndarray:
    """Unit quaternion whose body frame is the inertial frame rotated by ``angle`` about ``axis``.

    Args:
        axis: Rotation axis (inertial components, any non-zero length).
        angle: Rotation angle [rad], right-handed.

    Returns:
        ``b`` such that ``R(b).T`` is the active rotation by ``angle`` about ``axis``; e.g.
        ``from_axis_angle((0, 1, 0), theta)`` tilts the body k axis from z towards +x.
    """
    a = np.asarray(axis, dtype=float)
    na = float(np.linalg.norm(a))
    if a.shape != (3,) or not (0.0 < na < math.inf):
        raise ValueError(f"axis must be a finite non-zero 3-vector, got {axis!r}")
    half = 0.5 * float(angle)
    return np.concatenate(([math.cos(half)], math.sin(half) * a / na))
