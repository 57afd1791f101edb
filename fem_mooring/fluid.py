"""Fluid kinematics seen by the cable: velocity u_f(x, t) and acceleration a_f(x, t).

A fluid object returns UFL expressions of the cable position ``x`` (a 3-vector expression)
and the time ``t`` (a ``fem.Constant``), so the form is compiled once and every stage only
updates ``t``.  Still water is the default; a uniform current, a uniform oscillating flow
(used to verify the Froude–Krylov term, whose acceleration is non-zero) and waves
(:mod:`fem_mooring.waves`, added to the current) are provided.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import ufl

from .waves import WaveField


@dataclass(frozen=True)
class Fluid:
    """Flow u_f(x, t) = U + A sin(ω t) + u_w(x, t) (still water when U = A = 0, no waves).

    Attributes:
        density: ρ [kg/m^3].
        current: U, uniform current [m/s] (3-vector).
        oscillation: A, amplitude of a uniform oscillating flow [m/s] (3-vector).
        frequency: ω [rad/s] of the oscillating flow.
        waves: a :class:`fem_mooring.waves.WaveField` (None: no waves, no wave terms).
    """

    density: float = 1025.0
    current: tuple[float, float, float] = (0.0, 0.0, 0.0)
    oscillation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    frequency: float = 0.0
    waves: WaveField | None = None

    @property
    def oscillates(self) -> bool:
        """True when the uniform oscillating flow is on."""
        return any(self.oscillation) and self.frequency != 0.0

    @property
    def still(self) -> bool:
        """True when the fluid never moves (velocity and acceleration identically zero)."""
        return not any(self.current) and not self.oscillates and self.waves is None

    @property
    def accelerates(self) -> bool:
        """True when the fluid acceleration is not identically zero."""
        return self.oscillates or self.waves is not None

    @property
    def speed_bound(self) -> float:
        """An upper bound of |u_f| [m/s] over space and time: |U| + |A| + the waves' bound."""
        waves = 0.0 if self.waves is None else self.waves.speed_bound
        return float(np.linalg.norm(self.current) + np.linalg.norm(self.oscillation)) + waves

    def velocity(self, x, t):
        """u_f [m/s] at positions ``x`` and time ``t`` (UFL)."""
        u = ufl.as_vector(self.current)
        if self.oscillates:
            u = u + ufl.as_vector(self.oscillation) * ufl.sin(self.frequency * t)
        if self.waves is not None:
            u = u + self.waves.velocity(x, t)
        return u

    def acceleration(self, x, t):
        """∂u_f/∂t [m/s^2] (UFL)."""
        a = ufl.as_vector((0.0, 0.0, 0.0))
        if self.oscillates:
            a = ufl.as_vector(self.oscillation) * self.frequency * ufl.cos(self.frequency * t)
        if self.waves is not None:
            a = a + self.waves.acceleration(x, t)
        return a

    def velocity_np(self, x, t: float) -> np.ndarray:
        """u_f [m/s] at points ``x`` (..., 3) [m] (NumPy), the shape of ``x``."""
        u = np.asarray(self.current, float) + np.asarray(self.oscillation, float) * np.sin(
            self.frequency * t
        )
        u = np.broadcast_to(u, np.shape(x))
        return u if self.waves is None else u + self.waves.velocity_np(x, t)

    def acceleration_np(self, x, t: float) -> np.ndarray:
        """∂u_f/∂t [m/s^2] at points ``x`` (..., 3) [m] (NumPy)."""
        a = np.asarray(self.oscillation, float) * self.frequency * np.cos(self.frequency * t)
        a = np.broadcast_to(a if self.oscillates else np.zeros(3), np.shape(x))
        return a if self.waves is None else a + self.waves.acceleration_np(x, t)
