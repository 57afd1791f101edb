"""PETSc ``TS`` time stepping of a :class:`fem_mooring.system.CableSystem`.

Explicit types get the right-hand side u_t = M⁻¹ R(u) (no linear solve: the mass is
diagonal per node); implicit types get F(t, u, u_t) = M(u) u_t − R(u) and its Jacobian
∂F/∂u + a ∂F/∂u_t from ``ufl.derivative``.  PETSc options pass through unchanged
(``-ts_type``, ``-ts_dt``, ``-ts_adapt_type``, ``-snes_*``, ``-ksp_*``): the scene gives the
defaults, the options database overrides them.

The default is the paper's explicit third-order SSP Runge–Kutta (PETSc ``ssp``/``rks3``
with 4 stages) with Δt from the CFL condition λ Δt (2P + 1)/h = CFL on the current tangent
wave speed λ, re-evaluated every step (the polynomial law stiffens with strain).
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable

import numpy as np
from petsc4py import PETSc

from . import compat, guards
from . import energy as _energy
from .dense_output import DenseOutput, ladder_step
from .errors import NumericalFailure
from .kept_jacobian import KeptJacobian
from .line_kernels import OVERFLOW
from .petsc_options import first_line as _first_line
from .ts_setup import EXPLICIT_TYPES, UNSUPPORTED_TYPES, TSSetup  # noqa: F401 (public names)
from .viscosity import FrontGuard


class Integrator(TSSetup, KeptJacobian, DenseOutput):
    """Time integration of a cable system with PETSc TS.

    Args:
        system: the :class:`CableSystem` (or any object with the same ``rhs``/forms API).
        ts_type: default TS type (``ssp``, ``rk``, ``bdf``, ``theta``, ``beuler``,
            ``arkimex``, ...); ``-ts_type`` overrides it.
        cfl: CFL number for the step-size control of fixed-step runs.
        dt: a fixed step [s] instead of the CFL control (``-ts_dt`` also fixes it).
        options: extra PETSc options, ``{"ts_ssp_nstages": 9, ...}`` (no leading dash).
        prefix: PETSc options prefix.
        jacobian_lag: implicit types keep a Jacobian for up to this many steps while
            Newton converges in two iterations and no cable node crossed between slack
            and taut (see :meth:`_ijacobian`). The default 1 builds a fresh Jacobian at
            every Newton iteration (PETSc's default); measured effects of a lag on BDF and
            Rosenbrock-W in docs/performance.md.
        force_cfl: run an explicit scheme even above its linear stability bound, which is
            refused otherwise (:class:`fem_mooring.guards.StepGuard`).
        energy_guard: stop an explicit run when the energy balance of its lines grows
            (:mod:`fem_mooring.guards`; the implicit types offered are A-stable).
        resolution_guard: what to do at a slack–taut front the mesh does not resolve,
            with or without shock capturing (:class:`fem_mooring.viscosity.FrontGuard`):
            ``"warn"`` (default) records it in :attr:`resolution_warning` and goes on,
            ``"stop"`` raises :class:`NumericalFailure`, ``"off"`` does not look.  ``True``
            and ``False`` mean ``"stop"`` and ``"off"``.
        check_dt: refuse a fixed step that is not a finite number above 0 (what
            :func:`fem_mooring.options_check.check_options` does itself, with ``t_end``).
        outputs: ``"steps"`` shortens the steps to land on the output times;
            ``"interpolate"`` evaluates the output times a step passes by the TS type's
            interpolant (``TSInterpolate``) and lands only on the last one.
        step_ratio: round every adaptive step down to ``dt0`` × ratio^k (``dt0`` the
            initial step, k an integer) so that a kept Jacobian survives the adaptor's
            small changes of the step (its shift ``a`` changes with the step); 0: off.
            Needs an adaptive step (``-ts_adapt_type``).
        recombine: a kept Jacobian asked for another shift is recombined from its two
            parts where the system keeps them (``system.reshift``), else rebuilt.
        slack_refresh: a kept Jacobian is rebuilt where a cable node crossed between
            slack and taut since it was built; False keeps it to its age.
    """

    def __init__(
        self,
        system,
        *,
        ts_type: str = "ssp",
        cfl: float = 0.5,
        dt: float | None = None,
        options: dict | None = None,
        prefix: str = "",
        jacobian_lag: int = 1,
        force_cfl: bool = False,
        energy_guard: bool = True,
        resolution_guard: str | bool = "warn",
        check_dt: bool = True,
        outputs: str = "steps",
        step_ratio: float = 0.0,
        recombine: bool = True,
        slack_refresh: bool = True,
    ):
        self.system = system
        self.cfl = float(cfl)
        ts = self._configure(system, ts_type, dt, options or {}, prefix, force_cfl)
        self._check_controls(check_dt, outputs, step_ratio, options or {})
        self.cfl_bound = self.guard.bound
        self.energy_guard = bool(energy_guard)
        self.balance: _energy.EnergyBalance | None = None
        cable = getattr(system, "cable", system)
        self.front_mode = guards.front_mode(resolution_guard)
        self.fronts = FrontGuard.of(cable) if self.front_mode != "off" else None
        #: First unresolved front met in ``"warn"`` mode (time, line, element, indicator,
        #: message), with the count of checks that found one and the worst indicator.
        self.resolution_warning: dict | None = None
        self._dt_step = self.dt_nominal
        self.ts = ts
        self.rhs_calls = 0
        self.rhs_time = 0.0
        self._init_jacobian(jacobian_lag, recombine, slack_refresh)
        #: deliver output times from the scheme's interpolant (steps not shortened to them)
        self.dense = outputs == "interpolate"
        #: adaptive steps rounded down to dt0 * ratio**k (0: as the adaptor proposes)
        self.step_ratio = float(step_ratio)
        self._out: list[PETSc.Vec] | None = None
        self.step_count = 0
        self._targets: list[float] = []
        self._callback = None
        self.failure: NumericalFailure | None = None
        self.petsc_error: PETSc.Error | None = None

    # -- callbacks --------------------------------------------------------------------
    def _rhs(self, ts, t, X, F):
        t0 = _time.perf_counter()
        self.system.rhs(t, X.getArray(readonly=True), F.getArray())
        self.rhs_calls += 1
        self.rhs_time += _time.perf_counter() - t0

    def _ifunction(self, ts, t, X, Xdot, F):
        t0 = _time.perf_counter()
        self.system.ifunction(
            t, X.getArray(readonly=True), Xdot.getArray(readonly=True), F.getArray()
        )
        self.rhs_calls += 1
        self.rhs_time += _time.perf_counter() - t0

    def _prestep(self, ts):
        t = ts.getTime()
        x = ts.getSolution().getArray(readonly=True)
        if hasattr(self.system, "prepare_step"):
            self.system.prepare_step(x)  # e.g. the shock-capturing viscosity
        if self.adaptive:
            dt = ts.getTimeStep()
            last = self._targets[-1] if self._targets else np.inf
            if self.step_ratio > 1.0 and t + dt < last * (1 - 1e-12):
                dt = ladder_step(dt, self.dt_nominal, self.step_ratio)
        elif self.fixed_dt:
            dt = self.dt_nominal
            self.guard.check_fixed(t, dt, x)
        else:  # the limits of x from the call after the step that produced it, if any
            known = self._limits[2] if self._limits[:2] == (self.step_count, t) else None
            dt = self.guard.cfl_step(x, known)
        try:
            self._progress.check_step(t, dt)
        except NumericalFailure as exc:
            blowup = (
                None if self.fixed_dt else guards.blowup_failure(self.system, self.guard, t, dt, x)
            )
            if blowup is None:
                raise exc from None
            if not self._progress.grace():  # the state goes non-finite within these steps
                raise blowup from None
        target = self._targets[0] if self._targets else np.inf
        if self.dense:
            target = self._targets[-1] if self._targets else np.inf
        # an adaptive step that would stop short of the target by a sliver is stretched
        # onto it (the next step would be below the progress guard's floor)
        slack = 1e-3 * dt if self.adaptive else 0.0
        if t + dt > target - max(1e-12 * max(1.0, abs(target)), slack):
            dt = max(target - t, 1e-300)
        ts.setTimeStep(dt)
        self._dt_step = dt

    def _poststep(self, ts):
        self.step_count += 1
        x = ts.getSolution().getArray(readonly=True)
        if not guards.all_finite(x):
            self.failure = self.diagnose(ts.getTime(), self._dt_step, x)
            ts.setConvergedReason(PETSc.TS.ConvergedReason.DIVERGED_STEP_REJECTED)
            return
        t = ts.getTime()
        self.failure = self._progress.check_time(t) or self._guards(t, x)
        if self.failure is not None:
            ts.setConvergedReason(PETSc.TS.ConvergedReason.DIVERGED_STEP_REJECTED)
            return
        self._last_good[:] = x
        while self._targets and t >= self._targets[0] - 1e-9 * max(1.0, self._targets[0]):
            target = self._targets.pop(0)
            if not self._callback:
                continue
            if not self.dense:
                self._callback(t, x)
            elif target < t - 1e-9 * max(1.0, t):
                self._callback(target, self._interpolate(ts, target))
            else:  # on the step's end: its state, the interpolant's rate
                self._callback(t, self._interpolate(ts, t, x))

    def _guards(self, t: float, x) -> NumericalFailure | None:
        """The energy and front guards after a step (:mod:`fem_mooring.guards`)."""
        check = self.step_count % guards.CHECK_EVERY == 0 or bool(
            self._targets and t >= self._targets[0] - 1e-9 * max(1.0, self._targets[0])
        )
        b = self.balance
        if b is not None:
            growth = b.step(t, x, check, finite=True, cfl=self._fused_cfl)
            self._limits = (self.step_count, t, b.limits)  # for the next step's control
            if growth > guards.ENERGY_GROWTH_TOL:
                return guards.energy_failure(self.guard, b, t, self._dt_step, self._last_good)
        if check and self.fronts is not None:
            hit = self.fronts.check(x[: self.system.cable_size])
            if hit is not None:
                failure = guards.front_failure(self.system, self.fronts, t, *hit)
                if self.front_mode == "stop":
                    return failure
                self._record_front(t, hit, failure)
        return None

    def _record_front(self, t: float, hit, failure: NumericalFailure) -> None:
        w = self.resolution_warning
        if w is None:
            s, k, e = hit
            self.resolution_warning = {
                "time": t,
                "line": self.system.lines[k].spec.name,
                "element": e,
                "indicator": s,
                "worst_indicator": s,
                "checks": 1,
                "message": guards.front_warning(str(failure)),
            }
            return
        w["checks"] += 1
        w["worst_indicator"] = max(w["worst_indicator"], hit[0])

    # -- driver -----------------------------------------------------------------------
    def diagnose(self, t: float, dt: float, x: np.ndarray) -> NumericalFailure:
        """Name the time, line, element and likely cause of a non-finite state (or one
        beyond :data:`~fem_mooring.line_kernels.OVERFLOW`, whose squares overflow)."""
        s = self.system
        nc = s.cable_size
        ok = np.abs(x) < OVERFLOW  # False for NaN too
        bad = np.flatnonzero(~ok[:nc].reshape(-1, 9).all(axis=1))
        line, elem = s.locate_node(int(bad[0])) if bad.size else (-1, -1)
        name = s.lines[line].spec.name if line >= 0 else "?"
        if line < 0 and not np.all(ok[nc:]):
            name = "body " + str(int(np.flatnonzero(~ok[nc:])[0]) // 13)
        cause = self.guard.causes(dt, self._last_good)
        slack = None
        try:
            slack = float(np.min(s.strain(line, self._last_good))) if line >= 0 else None
        except Exception:  # noqa: BLE001
            pass
        if slack is not None and slack <= 0:
            cause.append(f"line slack (min strain {slack:.2e}) before failure")
        where = name if name.startswith("body") else f"line {name!r}, element {elem}"
        return NumericalFailure(
            ("non-finite" if not np.all(np.isfinite(x)) else f"overflowing (|x| ≥ {OVERFLOW:g})")
            + f" state at t = {t:.6g} s, {where}"
            + (": " + "; ".join(cause) if cause else ""),
            time=t,
            line=name,
            element=elem,
        )

    def run(
        self,
        x0: np.ndarray,
        t0: float,
        output_times,
        callback: Callable[[float, np.ndarray], None] | None = None,
        *,
        resume: bool = False,
        dt: float | None = None,
    ) -> np.ndarray:
        """Integrate from ``t0`` through every time in ``output_times`` in one TS solve.

        Steps are shortened to land on the output times; ``callback(t, x)`` is called at
        ``t0`` and at every output time.  A non-finite state, a diverged TS or a guard
        (:mod:`fem_mooring.guards`) raises :class:`NumericalFailure` after the outputs
        already delivered.

        Args:
            x0: state at ``t0``.  t0: start time [s].  output_times: times [s] to land on.
            callback: ``callback(t, x)`` at the output times.
            resume: continue a run from a checkpoint: ``t0`` was delivered already (no
                callback there) and the step counters (:attr:`step_count`,
                :attr:`rhs_calls`) carry on from the values the caller restored.
            dt: the step size [s] the TS held at ``t0`` (what adaptive stepping proposes
                next; the CFL control and a fixed step recompute it anyway).
        """
        ts, x = self.ts, self.x
        x.getArray()[:] = x0
        self._last_good = np.array(x0, copy=True)
        self.balance = None
        self.resolution_warning = None
        if self.energy_guard and self.explicit and _energy.applicable(self.system) is None:
            self.balance = _energy.EnergyBalance(self.system, t0, x0)
        # the CFL control's limits come with the energy balance's call after each step
        cfl_control = not (self.adaptive or self.fixed_dt) and self.guard._fast is not None
        self._fused_cfl = self.cfl if cfl_control else None
        self._limits: tuple = (None, None, None)
        self._targets = [float(t) for t in output_times if t > t0 + 1e-12]
        self._callback = callback
        self.failure = None
        self.petsc_error = None
        self._progress = guards.ProgressGuard(
            self._targets[-1] if self._targets else t0, t0, self._controller()
        )
        ts.setTime(t0)
        ts.setStepNumber(self.step_count if resume else 0)
        if dt is not None:
            ts.setTimeStep(dt)
        if callback and not resume:
            callback(t0, x.getArray(readonly=True))
        if not self._targets:
            return x.getArray(readonly=True).copy()
        ts.setMaxTime(self._targets[-1])
        ts.setConvergedReason(PETSc.TS.ConvergedReason.ITERATING)
        try:
            with compat.petsc_callbacks():  # a guard's failure or a signal leaves as itself
                ts.solve(x)
        except PETSc.Error as exc:
            self.petsc_error = exc
            raise NumericalFailure(
                f"TS failed at t = {ts.getTime():.6g} s ({_first_line(exc)}"
                f"{self._newton_note()}); try a smaller step or another integrator",
                time=ts.getTime(),
            ) from None
        if self.failure is not None:
            raise self.failure
        reason = ts.getConvergedReason()
        if reason < 0:
            raise NumericalFailure(
                f"TS diverged at t = {ts.getTime():.6g} s "
                f"({guards.reason_name(reason, PETSc.TS.ConvergedReason)}"
                f"{self._newton_note()}); a nonlinear solve failed or the step was rejected",
                time=ts.getTime(),
            )
        return x.getArray(readonly=True).copy()

    def _controller(self) -> str:
        """What sets the step, for the no-progress diagnosis."""
        if self.adaptive:
            return "the adaptive step control (-ts_adapt_*: dt_min, dt_max, tolerances)"
        if self.fixed_dt:
            return "the fixed step (time.dt or -ts_dt)"
        return "the CFL control (wave speed or stiff local forces)"

    def _newton_note(self) -> str:
        return "" if self.explicit else guards.newton_note(self.ts, self._dt_step)

    @property
    def steps(self) -> int:
        """Steps taken so far."""
        return self.step_count
