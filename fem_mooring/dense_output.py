"""Output times between the steps (``time.outputs = "interpolate"``) and the step ladder
of adaptive runs (``time.step_ratio``; docs/scenes.md, "Output times from the
interpolant; the step ladder").

:class:`DenseOutput` is a base of :class:`fem_mooring.timestepping.Integrator`: the state
at an output time inside the last step from the TS type's interpolant (``TSInterpolate``)
and the rate the read-outs use.
"""

from __future__ import annotations

import math

import numpy as np


def ladder_step(dt: float, dt0: float, ratio: float) -> float:
    """``dt`` [s] rounded down to ``dt0`` × ratio^k, k an integer (a step within 1e-9 of
    a level stays on it)."""
    k = math.floor(math.log(dt / dt0) / math.log(ratio) + 1e-9)
    return dt0 * ratio**k


class DenseOutput:
    """The interpolated output states of an :class:`~fem_mooring.timestepping.Integrator`
    (a base class; it uses the integrator's ``system`` and ``_out``)."""

    def _interpolate(self, ts, t: float, x: np.ndarray | None = None) -> np.ndarray:
        """The state at ``t`` inside the last step from the TS type's interpolant (``x``:
        the state there, known), with the cable's rate u_t set to the interpolant's
        derivative at ``t`` (what the read-outs of the tension's rate term use): a central
        difference over 1e-4 of the step, one-sided at the step's ends."""
        if self._out is None:
            self._out = [self.system.new_vector() for _ in range(3)]
        u, ua, ub = self._out
        t0, t1 = ts.getPrevTime(), ts.getTime()
        h = 1e-4 * (t1 - t0)
        ta, tb = max(t0, t - h), min(t1, t + h)
        cable = getattr(self.system, "cable", self.system)
        if hasattr(cable, "udot") and tb > ta:
            ts.interpolate(ta, ua)
            ts.interpolate(tb, ub)
            n = cable.size
            rate = (ub.getArray(readonly=True)[:n] - ua.getArray(readonly=True)[:n]) / (tb - ta)
            cable.udot.x.array[:] = rate
        if x is not None:
            return x
        ts.interpolate(t, u)
        return u.getArray(readonly=True)
