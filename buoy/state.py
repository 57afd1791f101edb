"""Layout of the 13-component rigid-body state (paper Eq. 14) and state builders.

``U = [O_X (3), b (4), v^b (3), omega^b (3)]``: the centre-of-mass position in the inertial
frame [m], the unit quaternion (scalar first, see :mod:`buoy.quaternion`), and the linear
[m/s] and angular [rad/s] velocities in body components.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .errors import require_choice, require_vector
from .quaternion import normalise, rotation_matrix

#: Slices into the state vector.
POSITION = slice(0, 3)
QUATERNION = slice(3, 7)
VELOCITY = slice(7, 10)
OMEGA = slice(10, 13)
STATE_SIZE = 13


def make_state(
    position: Sequence[float] = (0.0, 0.0, 0.0),
    quaternion: Sequence[float] = (1.0, 0.0, 0.0, 0.0),
    velocity: Sequence[float] = (0.0, 0.0, 0.0),
    omega: Sequence[float] = (0.0, 0.0, 0.0),
    frame: str = "body",
) -> np.ndarray:
    """Assemble a state vector U (Eq. 14).

    Args:
        position: Centre of mass O_X, inertial frame [m].
        quaternion: Attitude ``b``; normalised here (zero or non-finite -> ValueError).
        velocity: Centre-of-mass velocity [m/s], in the frame given by ``frame``.
        omega: Angular velocity [rad/s], in the frame given by ``frame``.
        frame: ``"body"`` or ``"inertial"``: components of ``velocity`` and ``omega``.

    Returns:
        U, shape (13,).
    """
    require_choice("frame", frame, ("body", "inertial"))
    b = normalise(quaternion)
    v = require_vector("velocity", velocity)
    w = require_vector("omega", omega)
    if frame == "inertial":
        rot = rotation_matrix(b)
        v, w = rot @ v, rot @ w
    return np.concatenate((require_vector("position", position), b, v, w))


def renormalise(state: np.ndarray) -> np.ndarray:
    """Return a copy of ``state`` with its quaternion scaled to unit norm."""
    out = np.array(state, dtype=float)
    out[QUATERNION] = normalise(out[QUATERNION])
    return out


def decay_state(
    position: Sequence[float],
    attachment: Sequence[float],
    quaternion: Sequence[float] = (1.0, 0.0, 0.0, 0.0),
    surge_velocity: float = 1.0,
) -> np.ndarray:
    """Initial state of the paper's decay test (§5.1): surge with the attachment at rest.

    The centre of mass gets the inertial velocity ``(surge_velocity, 0, 0)`` and the
    angular velocity ``omega = (v x OM) / |OM|^2`` (body frame), which makes the attachment
    velocity ``v + omega x OM`` vanish when v is normal to OM. For a vertical buoy with
    ``OM = (0, 0, z_B)`` this is ``omega_y = -v_x / z_B`` (> 0 for z_B < 0); the paper
    prints ``omega_y = v_x z_B^-1``, which has the opposite sign in this convention.

    Args:
        position: Centre of mass, inertial frame [m].
        attachment: Attachment point OM held at rest, body frame [m].
        quaternion: Attitude b.
        surge_velocity: v_x(0) [m/s].

    Returns:
        U, shape (13,).
    """
    b = normalise(quaternion)
    om = require_vector("attachment", attachment)
    n2 = float(om @ om)
    if not n2 > 0.0:
        raise ValueError("attachment must be a non-zero body-frame point [m]")
    v = rotation_matrix(b) @ np.array([float(surge_velocity), 0.0, 0.0])
    w = np.cross(v, om) / n2
    return make_state(position, b, v, w, frame="body")
