"""Line ends: weak boundary data through the cable's own numerical flux.

Each end supplies the exterior (ghost) state of the local Lax–Friedrichs flux, written out
as its contributions to the boundary terms of the strain equation (``q_flux``) and of the
momentum equation (``momentum_flux``); ``n`` is the outward normal (−1 at s = 0, +1 at
s = L).  See ``docs/theory.md`` §Boundary data.

* :class:`Motion`: prescribed position r_b(t) and velocity v_b(t) (anchor, fairlead,
  body attachment).  Ghost v_e = 2 v_b − v, q_e = q: the strain flux sees exactly v_b and
  the momentum flux is T q/|q| n − λ γ0 (v − v_b), the Godunov flux of the linear wave.
* :class:`Force`: prescribed end force F_b (free end for F_b = 0).  Ghost T_e n = 2 F_b − T n,
  v_e = v: the momentum flux is exactly F_b.

End data are ``fem.Constant`` values updated by :meth:`update` once per stage; nothing is
recompiled per step.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .motions import Circle

MotionFn = Callable[[float], tuple[np.ndarray, np.ndarray]]


class Motion:
    """Prescribed end motion r_b(t), v_b(t).

    Args:
        position: a ``fem.Constant`` (3,) or UFL expression of the end position [m].
        velocity: a ``fem.Constant`` (3,) or UFL expression of the end velocity [m/s].
        motion: optional callable t -> (position, velocity) that :meth:`update` writes
            into the constants (when they are constants).
    """

    kind = "motion"

    def __init__(self, position, velocity, motion: MotionFn | None = None):
        self.position = position
        self.velocity = velocity
        self.motion = motion

    @property
    def motion(self) -> MotionFn | None:
        """The prescribed motion t -> (r_b, v_b), or None (data written by others)."""
        return self._motion

    @motion.setter
    def motion(self, value: MotionFn | None) -> None:
        self._motion = value
        self._written_at: float | None = None  # the time of the data in the constants
        self._held = False  # a constant motion, written

    def update(self, t: float) -> None:
        """Write r_b(t), v_b(t) into the constants.  Nothing else writes the constants of
        an end with a motion, so the data of the last call are kept when ``t`` is its time
        (the integrator asks for each time more than once), and a constant motion (an
        anchor, :func:`fixed_motion`) is written once."""
        m = self._motion
        if m is None or self._held or t == self._written_at:
            return
        p, v = m(t)
        self.position.value[:] = p
        self.velocity.value[:] = v
        self._written_at = t
        self._held = bool(getattr(m, "constant", False))

    def q_flux(self, st, n, lam, tension_vector):
        """Boundary contribution to the strain equation: +v_b n."""
        return self.velocity * n

    def momentum_flux(self, st, n, lam, tension_vector):
        """Boundary contribution to the momentum equation: T n − λ γ0 (v − v_b)."""
        return tension_vector * n - lam * st.props.gamma0 * (st.v - self.velocity)

    # statics -------------------------------------------------------------------------
    def static_position(self, st):
        """Trace of r used by the static compatibility equation."""
        return self.position

    def static_force(self, st, n, tension_vector, penalty):
        """End force on the line in the static equilibrium."""
        return tension_vector * n + penalty * (self.position - st.r)


class Force:
    """Prescribed force F_b [N] on the line end (a free end for F_b = 0).

    Args:
        force: a ``fem.Constant`` (3,) or UFL expression [N].
        update_fn: optional callable t -> force written into the constant by :meth:`update`.
    """

    kind = "force"

    def __init__(self, force, update_fn: Callable[[float], np.ndarray] | None = None):
        self.force = force
        self.update_fn = update_fn

    def update(self, t: float) -> None:
        """Write F_b(t) into the constant."""
        if self.update_fn is not None:
            self.force.value[:] = self.update_fn(t)

    def q_flux(self, st, n, lam, tension_vector):
        """Strain-equation boundary term: v n − (T q/|q| − F_b n)/(γ0 λ)."""
        return st.v * n - (tension_vector - self.force * n) / (st.props.gamma0 * lam)

    def momentum_flux(self, st, n, lam, tension_vector):
        """Momentum boundary term: exactly F_b."""
        return self.force

    def static_position(self, st):
        return st.r

    def static_force(self, st, n, tension_vector, penalty):
        return self.force


def circle_motion(
    center,
    amplitude: float,
    period: float,
    ramp_periods: float = 2.0,
    phase: float = 0.0,
    direction=(1.0, 0.0, 0.0),
) -> MotionFn:
    """Fairlead on a circle in a vertical plane about ``center`` (paper §4.2).

    r(t) = c + ρ(t) a (cos(ωt + φ) ê + sin(ωt + φ) ẑ) with the cosine amplitude ramp ρ over
    ramp_periods·period: :class:`fem_mooring.motions.Circle`.

    Args:
        center: mean position [m].  amplitude: a [m].  period: T_p [s].
        ramp_periods: ramp length in periods.  phase: φ [rad].
        direction: horizontal direction ê of the circle's plane.
    """
    return Circle(center, amplitude, period, ramp_periods, phase, direction)


class _Fixed:
    """t -> (position, 0): a fixed point; ``constant`` lets :meth:`Motion.update` write it
    once."""

    constant = True

    def __init__(self, position):
        self.p = np.asarray(position, dtype=float)
        self.z = np.zeros(3)

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        return self.p, self.z


def fixed_motion(position) -> MotionFn:
    """A fixed point (anchor)."""
    return _Fixed(position)


__all__ = ["Force", "Motion", "circle_motion", "fixed_motion"]
