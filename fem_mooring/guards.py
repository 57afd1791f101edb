"""What stops a run that cannot give a valid result, and the diagnosis it prints.

The :class:`fem_mooring.timestepping.Integrator` calls these at construction, before and
after every step:

* :class:`StepGuard` — an explicit scheme's linear stability bound on the CFL number
  (:func:`fem_mooring.stability.cfl_bound`): a CFL above it is refused unless forced, a
  fixed step above it stops the run, and the stiff local forces (seabed, friction, drag)
  limit the step at the same fraction of the stability region;
* :func:`all_finite` — the non-finite check of the state after every step;
* the energy guard — E − W_in of the lines (:class:`fem_mooring.energy.EnergyBalance`)
  must not grow by more than :data:`ENERGY_GROWTH_TOL` of its scale (explicit runs);
* the front guard — a slack–taut front the mesh does not resolve
  (:class:`fem_mooring.viscosity.FrontGuard`, runs without shock capturing);
* :func:`newton_note` — the SNES reason of a lost Newton convergence (implicit runs);
* :class:`ProgressGuard` — a run that makes no progress (a step below
  :data:`MIN_STEP_FRACTION` of t_end, or :data:`STALL_STEPS` steps at the same time).

See ``docs/stability.md`` for the measurements behind the thresholds.
"""

from __future__ import annotations

import numpy as np

from .diagnostics import kernels
from .errors import NumericalFailure, SceneError
from .line_kernels import OVERFLOW
from .stability import METHOD_OPTIONS, Scheme, cfl_bound, stable_step
from .viscosity import FRONT_MODES

ENERGY_GROWTH_TOL = 0.01
"""Largest growth of E − W_in over its scale before a run is stopped [-]."""
CHECK_EVERY = 8
"""The energy and front guards look every this many steps (and at output times); the end
work is integrated at every step."""

MIN_STEP_FRACTION = 1e-10
"""Smallest step as a fraction of the end time: below it a run would not finish [-]."""
STALL_STEPS = 20
"""Steps in a row that do not advance the time before a run is stopped."""
BLOWUP_GRACE_STEPS = 5000
"""Steps below the floor allowed to a run forced above its stability bound: its state
becomes non-finite within them (then :meth:`Integrator.diagnose` names it)."""

_LOCAL = "stiff local forces (seabed spring/damper, friction, drag)"


def scheme_of(ts_type: str, opts) -> Scheme:
    """The :class:`Scheme` of a TS type with its method options from a PETSc options DB."""
    method = METHOD_OPTIONS.get(ts_type, ())
    return Scheme(ts_type, tuple((k, opts.getString(k)) for k in method if opts.hasName(k)))


class StepGuard:
    """Step size limits of an explicit scheme and their diagnoses.

    Args:
        system: the (cable or coupled) system: ``stable_dt``, ``source_eigenvalues``,
            ``degree``.
        scheme: the TS scheme.  explicit: whether it is explicit (else no limits).
        cfl: the CFL number of the step control.  force: accept steps above the bound.
    """

    def __init__(self, system, scheme: Scheme, explicit: bool, cfl: float, force: bool):
        self.system, self.scheme, self.explicit = system, scheme, explicit
        self.cfl, self.force = float(cfl), bool(force)
        self.bound = cfl_bound(scheme, system.degree) if explicit else np.inf
        self._fast = _StepLimits.of(system, scheme, self.cfl) if explicit else None

    def where(self) -> str:
        """e.g. ``ssp/rks3 (4 stages) at P = 4``."""
        return f"{self.scheme.label} at P = {self.system.degree}"

    def refuse_cfl(self) -> None:
        """Raise :class:`SceneError` for a CFL-controlled explicit run above the bound."""
        if self.explicit and not self.force and self.cfl > self.bound:
            raise SceneError(
                "time.cfl",
                f"CFL number {self.cfl:g} is above the linear stability bound "
                f"{self.bound:.3g} of {self.where()}; lower it, or set time.force_cfl = true "
                "to run anyway",
            )

    def source_limit(self, x) -> float:
        """Largest explicit step [s] for the stiff local eigenvalues (inf: none/implicit)."""
        eig = getattr(self.system, "source_eigenvalues", None)
        if not self.explicit or eig is None:
            return np.inf
        return stable_step(self.scheme, eig(x))

    def cfl_step(self, x, limits: tuple[float, float] | None = None) -> float:
        """Step [s] of the CFL control: the CFL step, and the local-force limit scaled by
        the same fraction CFL/bound of the stability region.  ``limits``: the (CFL step,
        local-force rate) of ``x`` already computed by the energy balance's call after the
        step that produced ``x`` (:meth:`fem_mooring.energy.EnergyBalance.step`)."""
        frac = self.cfl / self.bound if self.bound > 0 else self.cfl
        if self._fast is not None:  # the same numbers from one compiled call
            dt, limit = self._fast.limits(x, limits)
            return min(dt, frac * limit)
        return min(self.system.stable_dt(self.cfl, x), frac * self.source_limit(x))

    def check_fixed(self, t: float, dt: float, x) -> None:
        """Raise :class:`NumericalFailure` for a fixed explicit step above a limit."""
        if not self.explicit or self.force:
            return
        c = dt / self.system.stable_dt(1.0, x)
        fix = "use a smaller time.dt, the CFL control, or time.force_cfl = true"
        if c > self.bound:
            raise NumericalFailure(
                f"fixed step {dt:.3g} s at t = {t:.6g} s gives CFL number {c:.3g}, above the "
                f"stability bound {self.bound:.3g} of {self.where()}; {fix}",
                time=t,
            )
        lim = self.source_limit(x)
        if dt > lim:
            raise NumericalFailure(
                f"fixed step {dt:.3g} s at t = {t:.6g} s is above the {lim:.3g} s that the "
                f"{_LOCAL} allow with {self.scheme.label}; {fix}",
                time=t,
            )

    def causes(self, dt: float, x) -> list[str]:
        """The step's CFL number against the bound, and a local-force limit it exceeds."""
        if not self.explicit:
            return [f"implicit step {dt:.3g} s"]
        out = []
        try:
            c = dt / self.system.stable_dt(1.0, x)
            rel = "above" if c > self.bound else "within"
            out.append(
                f"CFL number {c:.3g} {rel} the stability bound {self.bound:.3g} of {self.where()}"
            )
            lim = self.source_limit(x)
            if dt > lim:
                out.append(f"step {dt:.3g} s above the {lim:.3g} s the {_LOCAL} allow")
        except Exception:  # noqa: BLE001 - a diagnosis must not fail
            pass
        return out

    def unstable(self, dt: float, x) -> bool:
        """Whether the step exceeds the CFL bound or the local-force limit."""
        return dt / self.system.stable_dt(1.0, x) > self.bound or dt > self.source_limit(x)


class _StepLimits:
    """:meth:`StepGuard.cfl_step`'s two limits, ``system.stable_dt(cfl, x)`` and
    ``source_limit(x)``, from one compiled reduction over the nodes
    (:meth:`fem_mooring.diagnostics.LineDiagnostics.step_limits`) and the state-independent
    parts computed once: the parabolic limit of a visco-elastic law, and the stable step
    of the seabed's damped spring (:func:`stable_step` of the constant eigenvalues).

    The two are equal to the reference methods bit for bit: :func:`stable_step` of all
    eigenvalues is min(ρ/max |λ_real|, table step of the rest), ρ the real interval, and
    the state-dependent eigenvalues (friction, drag) are negative reals, so splitting them
    off the constant ones, min(ρ/max(A ∪ B)) = min(ρ/max A, ρ/max B), rounds the same
    (``tests/unit/test_guards_cost.py``).
    """

    def __init__(self, system, cable, scheme: Scheme, cfl: float):
        from .stability import stability_radii

        self.nc = cable.size if cable is not system else None
        self.diag, self.cfl = cable.diagnostics, float(cfl)
        self.shock = getattr(cable, "shock", None) is not None
        self.parabolic = self.diag.parabolic_step(self.cfl)
        self.radius = float(stability_radii(scheme)[-1])
        self.constant = stable_step(scheme, self.diag.constant_eigenvalues())

    @classmethod
    def of(cls, system, scheme: Scheme, cfl: float) -> _StepLimits | None:
        """The fast path of a cable or coupled system whose ``stable_dt`` and
        ``source_eigenvalues`` are the reference ones; None for any other system."""
        from .coupling import CoupledSystem
        from .system import CableSystem

        cable = getattr(system, "cable", system)
        if not isinstance(cable, CableSystem) or type(system) not in (CableSystem, CoupledSystem):
            return None
        names = ("stable_dt", "source_eigenvalues")
        if any(getattr(type(cable), n) is not getattr(CableSystem, n) for n in names):
            return None
        if any(n in vars(cable) or n in vars(system) for n in names):  # patched instances
            return None
        return cls(system, cable, scheme, cfl)

    def limits(self, x, known: tuple[float, float] | None = None) -> tuple[float, float]:
        """(``stable_dt(cfl, x)``, ``source_limit(x)``) [s]; ``known``: the (wave step, rate)
        of :meth:`LineDiagnostics.step_limits` at ``x``, computed already."""
        if known is None:
            known = self.diag.step_limits(x if self.nc is None else x[: self.nc], self.cfl)
        dt, rate = known
        par = self.diag.parabolic_step(self.cfl) if self.shock else self.parabolic
        lim = self.constant if rate <= 0.0 else min(self.constant, self.radius / rate)
        return float(min(dt, par)), float(lim)


class ProgressGuard:
    """Stops a run that makes no progress, instead of letting it hang.

    Args:
        t_end: the end time [s] (the floor on the step is relative to it).
        t0: the start time [s].  controller: what sets the step (for the diagnosis).
    """

    def __init__(self, t_end: float, t0: float, controller: str):
        self.floor = MIN_STEP_FRACTION * abs(t_end)
        self.t_last, self.stalled, self.controller = float(t0), 0, controller
        self.graced, self.collapsed = 0, False

    def check_step(self, t: float, dt: float) -> None:
        """Raise :class:`NumericalFailure` for a step [s] below the floor (or not a number)."""
        self.collapsed = not (dt >= self.floor and dt > 0.0)
        if not self.collapsed:
            return
        raise NumericalFailure(
            f"no progress at t = {t:.6g} s: the step {dt:.3g} s from {self.controller} is "
            f"below the floor {self.floor:.3g} s ({MIN_STEP_FRACTION:g} × t_end), so the run "
            "would not finish; a stiffening line (strain, seabed, drag) shrinks the CFL step, "
            "tight tolerances or -ts_adapt_dt_max the adaptive one",
            time=t,
        )

    def check_time(self, t: float) -> NumericalFailure | None:
        """The failure after :data:`STALL_STEPS` steps in a row that left t unchanged."""
        if self.collapsed:  # a step of the grace: judged by grace()
            return None
        if t > self.t_last:
            self.t_last, self.stalled = t, 0
            return None
        self.stalled += 1
        if self.stalled < STALL_STEPS:
            return None
        return NumericalFailure(
            f"no progress at t = {t:.6g} s: {self.stalled} steps in a row left the time "
            f"unchanged (steps from {self.controller} below the time's round-off)",
            time=t,
        )

    def grace(self) -> bool:
        """Take one more step below the floor, within :data:`BLOWUP_GRACE_STEPS`."""
        self.graced += 1
        return self.graced <= BLOWUP_GRACE_STEPS


def all_finite(x: np.ndarray) -> bool:
    """Whether every entry of the state ``x`` is finite and below
    :data:`~fem_mooring.line_kernels.OVERFLOW` in magnitude: the non-finite check after
    every step, one compiled loop (NumPy where numba is missing)."""
    k = kernels()
    return bool(k.all_finite(x)) if k.compiled else bool(np.all(np.abs(x) < OVERFLOW))


def bounded(a: np.ndarray) -> bool:
    """Whether every entry of ``a`` is finite and below
    :data:`~fem_mooring.line_kernels.OVERFLOW` in magnitude (NumPy; the body states' check
    before their kinematics, whose quaternion norm would overflow)."""
    return bool(np.all(np.abs(a) < OVERFLOW))


def blowup_failure(system, guard: StepGuard, t: float, dt: float, x) -> NumericalFailure | None:
    """The diagnosis of a CFL step [s] that collapsed under a forced CFL number above the
    bound: the state is blowing up where the velocity is largest (None: another cause)."""
    if not (guard.explicit and guard.force and guard.cfl > guard.bound):
        return None
    try:
        v = np.abs(np.asarray(x[: system.cable_size]).reshape(-1, 9)[:, 3:6]).max(axis=1)
        line, elem = system.locate_node(int(np.argmax(v)))
        name = system.lines[line].spec.name
    except (ValueError, AttributeError, IndexError):
        return None
    return NumericalFailure(
        f"state blowing up at t = {t:.6g} s, line {name!r}, element {elem} (the CFL step "
        f"stayed below the progress floor for {BLOWUP_GRACE_STEPS} steps, {dt:.3g} s): CFL "
        f"number {guard.cfl:g} above the stability bound {guard.bound:.3g} of {guard.where()}",
        time=t,
        line=name,
        element=elem,
    )


def energy_failure(guard: StepGuard, balance, t: float, dt: float, x) -> NumericalFailure:
    """Diagnosis of a growing energy balance: an unstable step, or an unresolved front."""
    head = (
        f"energy grew at t = {t:.6g} s in line {balance.worst!r}: E − W_in rose by "
        f"{balance.growth:.3g} J ({100 * balance.relative_growth:.1f} % of the motion's "
        f"energy {balance.scale:.3g} J) although every term can only dissipate it"
    )
    causes = "; ".join(guard.causes(dt, x))
    if guard.unstable(dt, x):
        why = f"; the time integration is unstable: {causes}"
    else:
        why = (
            f"; the step is stable ({causes}), so the spatial discretisation produced it: "
            "an unresolved slack–taut front (snap load) or tension kink; refine the line "
            '(more elements) or set discretisation.limiter = "viscosity"'
        )
    return NumericalFailure(head + why, time=t, line=balance.worst)


def front_failure(system, fronts, t: float, s: float, k: int, e: int) -> NumericalFailure:
    """Diagnosis of an unresolved slack–taut front (snap load) in element e of line k."""
    name = system.lines[k].spec.name
    if fronts.limited:
        where = "where the shock capturing is fully on and has not smoothed it"
        fix = "refine the line (more elements)"
    else:
        where = "where shock capturing would be fully on"
        fix = 'refine the line (more elements), set discretisation.limiter = "viscosity"'
    return NumericalFailure(
        f"unresolved slack–taut front (snap load) at t = {t:.6g} s in line {name!r}, "
        f"element {e}: smoothness indicator log10 S = {s:.2f} above {fronts.level:g}, "
        f"{where}; the tensions after it may depend on the mesh and the step.  To go on: "
        f'{fix}, or set discretisation.resolution_guard = "warn" to accept',
        time=t,
        line=name,
        element=e,
    )


def front_mode(value) -> str:
    """The front guard's mode from a scene value (``True``/``False`` = stop/off)."""
    if value is True:
        return "stop"
    if value is False:
        return "off"
    if value not in FRONT_MODES:
        raise ValueError(f"resolution_guard must be one of {FRONT_MODES}, got {value!r}")
    return value


def front_warning(message: str) -> str:
    """The front diagnosis as a warning of a run that went on (``"warn"`` mode)."""
    head = message.split(";", 1)[0]
    return (
        f"warning: {head}; the tensions after it may depend on the mesh and the step "
        "(docs/stability.md §3): check them under refinement, or set "
        'discretisation.limiter = "viscosity"; discretisation.resolution_guard = "stop" '
        "stops such runs"
    )


def newton_note(ts, dt: float) -> str:
    """'; Newton lost convergence: <SNES reason> ...' after a failed implicit step, or ''."""
    from petsc4py import PETSc

    snes = ts.getSNES()
    r = snes.getConvergedReason()
    if r >= 0:
        return ""
    name = reason_name(r, PETSc.SNES.ConvergedReason)
    if ts.getType() == PETSc.TS.Type.ROSW:  # linearly implicit: one linear solve per stage
        return (
            f"; a stage's linear solve failed ({name}), step {dt:.3g} s: the step "
            "linearises the snap badly, try a smaller time.dt"
        )
    return (
        f"; Newton lost convergence: {name} after "
        f"{snes.getIterationNumber()} iterations, |F| = {snes.getFunctionNorm():.3g}, "
        f"step {dt:.3g} s"
    )


def reason_name(code: int, table) -> str:
    """The PETSc name of a converged/diverged reason code."""
    for k in dir(table):
        if not k.startswith("_") and getattr(table, k) == code:
            return k
    return f"reason {code}"


__all__ = [
    "CHECK_EVERY",
    "all_finite",
    "bounded",
    "BLOWUP_GRACE_STEPS",
    "ENERGY_GROWTH_TOL",
    "MIN_STEP_FRACTION",
    "STALL_STEPS",
    "ProgressGuard",
    "StepGuard",
    "blowup_failure",
    "energy_failure",
    "front_failure",
    "newton_note",
    "reason_name",
    "scheme_of",
]
