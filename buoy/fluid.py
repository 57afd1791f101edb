"""Ambient fluid kinematics evaluated at the body origin (paper §2.2.2).

The buoy is small compared with the length scales of the flow, so the fluid velocity and
acceleration are taken at the centre of mass (``v^f = v_0^f``, ``dv^f/dt = a_0^f``). A
fluid object only needs ``velocity(x, t)`` and ``acceleration(x, t)`` returning inertial
components; waves can be added later by implementing the same two methods.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

from .errors import require_vector


class Fluid(Protocol):
    """Interface of an ambient flow field (inertial frame)."""

    #: True if velocity and acceleration are zero everywhere (lets the body skip work).
    still: bool

    def velocity(self, x: Sequence[float], t: float) -> Sequence[float]:
        """Fluid velocity at position ``x`` [m] and time ``t`` [s], inertial [m/s]."""
        ...

    def acceleration(self, x: Sequence[float], t: float) -> Sequence[float]:
        """Fluid acceleration at ``x`` [m] and ``t`` [s], inertial [m/s^2]."""
        ...


class StillWater:
    """Fluid at rest everywhere (the paper's §4.2 setting, the default)."""

    still = True
    steady = True

    def velocity(self, x: Sequence[float], t: float) -> tuple[float, float, float]:
        """Return (0, 0, 0) [m/s]."""
        return (0.0, 0.0, 0.0)

    def acceleration(self, x: Sequence[float], t: float) -> tuple[float, float, float]:
        """Return (0, 0, 0) [m/s^2]."""
        return (0.0, 0.0, 0.0)


class UniformCurrent:
    """Steady, spatially uniform current.

    Args:
        velocity: Current velocity, inertial components [m/s].
    """

    still = False
    steady = True

    def __init__(self, velocity: Sequence[float]) -> None:
        self._u = tuple(float(c) for c in require_vector("current velocity", velocity))

    def velocity(self, x: Sequence[float], t: float) -> tuple[float, float, float]:
        """Return the constant current velocity [m/s]."""
        return self._u

    def acceleration(self, x: Sequence[float], t: float) -> tuple[float, float, float]:
        """Return (0, 0, 0) [m/s^2]."""
        return (0.0, 0.0, 0.0)
