"""Fluid kinematics seen by the cable: velocity u_f(x, t) and acceleration a_f(x, t).

A fluid object returns UFL expressions of the cable position ``x`` (a 3-vector expression)
and the time ``t`` (a ``fem.Constant``), so the form is compiled once and every stage only
updates ``t``.  Still water is the default; a uniform current and a uniform oscillating flow
(used to verify the Froude–Krylov term, whose acceleration is non-zero) are provided.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import ufl


@dataclass(frozen=True)
class Fluid:
    """Uniform flow u_f(t) = U + A sin(ω t) (still water when U = A = 0).

    Attributes:
        density: ρ [kg/m^3].
        current: U, uniform current [m/s] (3-vector).
        oscillation: A, amplitude of a uniform oscillating flow [m/s] (3-vector).
        frequency: ω [rad/s] of the oscillating flow.
    """

    density: float = 1025.0
    current: tuple[float, float, float] = (0.0, 0.0, 0.0)
    oscillation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    frequency: float = 0.0

    @property
    def still(self) -> bool:
        """True when the fluid never moves (velocity and acceleration identically zero)."""
        return not any(self.current) and (not any(self.oscillation) or self.frequency == 0.0)

    @property
    def accelerates(self) -> bool:
        """True when the fluid acceleration is not identically zero."""
        return any(self.oscillation) and self.frequency != 0.0

    def velocity(self, x, t):
        """u_f [m/s] at positions ``x`` and time ``t`` (UFL)."""
        U = ufl.as_vector(self.current)
        if not self.accelerates:
            return U
        return U + ufl.as_vector(self.oscillation) * ufl.sin(self.frequency * t)

    def acceleration(self, x, t):
        """∂u_f/∂t [m/s^2] (UFL)."""
        if not self.accelerates:
            return ufl.as_vector((0.0, 0.0, 0.0))
        return ufl.as_vector(self.oscillation) * self.frequency * ufl.cos(self.frequency * t)

    def velocity_np(self, x, t: float) -> np.ndarray:
        """u_f [m/s] (NumPy), broadcast to the shape of ``x``."""
        u = np.asarray(self.current, float) + np.asarray(self.oscillation, float) * np.sin(
            self.frequency * t
        )
        return np.broadcast_to(u, np.shape(x))
