"""Validation of the time settings and PETSc options before a run.

:func:`check_options` validates the scene's ``time`` settings and every PETSc option (the
command line's and ``time.petsc``) on a scratch integrator before anything is built or
solved (``fem-mooring check`` and ``run`` alike):

1. TS types that PETSc cannot run on this formulation are refused by name;
2. values PETSc accepts but that cannot give a result (``ts_ssp_nstages`` outside
   [1, 63]) are refused with their allowed range;
3. a scratch :class:`~fem_mooring.timestepping.Integrator` on a one-unknown problem sets
   every option (TS, TSAdapt, SNES, KSP, PC) and computes the explicit scheme's stability
   bound, as the real run does; any PETSc error becomes one line naming the option;
4. the step (``time.dt``, ``time.petsc.ts_dt``, ``-ts_dt``) must be finite, at least
   :data:`~fem_mooring.guards.MIN_STEP_FRACTION` of ``t_end`` and at most ``t_end``;
5. two trial steps on y' = −λ y (λ Δt = 10⁻³) must run and agree with e^{−λt}, which
   exercises what only a step detects (an adaptor that cannot work with the type, a
   method PETSc cannot set up, a type that does not advance the state);
6. an option that PETSc read nowhere (a typo such as ``-ts_tyoe``, or ``-ts_ssp_nstages``
   with ``-ts_type bdf``) is refused with the close matches; ``--allow-unused-options`` turns this
   into a warning.

See ``docs/scenes.md`` (PETSc options).
"""

from __future__ import annotations

import difflib
import math
import os
import re
import sys

from petsc4py import PETSc

from . import petsc_options as po
from .errors import NumericalFailure, SceneError
from .petsc_options import check_step, option_error

STATIC_PREFIX = "static_"
"""Options prefix of the static solve's SNES (:class:`fem_mooring.statics.StaticSolver`)."""
INT_RANGES = {
    "ts_ssp_nstages": (
        1,
        63,
        "stages (the stability analysis samples R(z) at 64 points, exact below 64 stages)",
    ),
}
"""Integer options PETSc accepts beyond what can give a result: (lo, hi, what)."""
COMMON = (
    "ts_type ts_dt ts_max_time ts_max_steps ts_exact_final_time ts_monitor ts_view "
    "ts_adapt_type ts_adapt_dt_min ts_adapt_dt_max ts_adapt_clip ts_adapt_safety "
    "ts_adapt_reject_safety ts_adapt_monitor ts_adapt_always_accept ts_rtol ts_atol "
    "ts_max_reject ts_max_snes_failures ts_ssp_type ts_ssp_nstages ts_rk_type "
    "ts_bdf_order ts_bdf_adapt ts_theta_theta ts_theta_endpoint ts_theta_initial_guess_extrapolate "
    "ts_alpha_radius ts_rosw_type ts_eimex_max_rows ts_eimex_row_col ts_glle_type "
    "snes_type snes_rtol snes_atol snes_stol snes_max_it snes_max_funcs snes_monitor "
    "snes_converged_reason snes_linesearch_type snes_linesearch_monitor snes_lag_jacobian "
    "snes_view snes_divergence_tolerance ksp_type ksp_rtol ksp_atol ksp_max_it "
    "ksp_monitor ksp_converged_reason ksp_view pc_type pc_factor_mat_solver_type "
    "pc_factor_shift_type log_view info options_left"
).split()
"""Option names offered as close matches of an unknown one (suggestions only)."""
_GLOBAL = set(
    "log_view log_view_memory log_summary log_trace log_all info options_left options_view "
    "options_monitor help malloc_debug malloc_dump malloc_view memory_view on_error_abort "
    "fp_trap no_signal_handler objects_dump check_pointer_intensity".split()
)
_READ_LATER = re.compile(r"^(static_)?(ts|snes|ksp|pc|mat|vec)_\w*(view|converged_reason)\w*$")
"""Viewers that PETSc reads only at the end of a solve, not at set-up."""


def unused_note(key: str, field: str, ts_type: str, explicit: bool) -> str:
    """Why an option PETSc read nowhere is suspect, with its close matches."""
    bare = key.removeprefix(STATIC_PREFIX)
    names = COMMON + [STATIC_PREFIX + n for n in COMMON if n.startswith(("snes", "ksp", "pc"))]
    dash = "" if field.startswith("time.") else "-"
    run = f"ts_type {ts_type}"
    if explicit and bare == key and key.startswith(("ksp_", "pc_")):
        run += f", explicit; the statics' solver reads -{STATIC_PREFIX}{key}"
    if key in names:
        owner = re.match(r"ts_([a-z]+)_", key)
        of = f"; it is an option of ts_type {owner.group(1)}" if owner else ""
        return f"PETSc does not read this option in this run ({run}){of}"
    close = [c for c in difflib.get_close_matches(key, names, n=3, cutoff=0.75) if c != key]
    hint = f"; did you mean {' or '.join(dash + c for c in close)}?" if close else ""
    return f"unknown PETSc option: PETSc reads it nowhere in this run ({run}){hint}"


def _ignorable(key: str) -> bool:
    return key in _GLOBAL or bool(_READ_LATER.match(key))


# ------------------------------------------------------------------ validation --------
def _check_ranges(options: dict) -> None:
    opts = PETSc.Options()
    for key, (lo, hi, what) in INT_RANGES.items():
        if key in po.cli_keys():
            text, field = opts.getString(key), f"-{key}"
        elif key in options:
            text, field = str(options[key]), f"time.petsc.{key}"
        else:
            continue
        try:
            v = int(text)
        except ValueError:
            continue  # PETSc names a value that is not an integer
        if not lo <= v <= hi:
            raise SceneError(field, f"{v} is outside the allowed {lo} to {hi} {what}")


def _step_field(dt, options) -> str:
    if "ts_dt" in po.cli_keys():
        return "-ts_dt"
    if "ts_dt" in options:
        return "time.petsc.ts_dt"
    return "time.dt" if dt is not None else "-ts_dt"


class _Probe:
    """A one-unknown system y' = −λ y with the interface an Integrator needs."""

    size = 1
    cable_size = 0
    degree = 1
    lines: list = []

    def __init__(self):
        self.rate = 1.0

    def new_vector(self) -> PETSc.Vec:
        return PETSc.Vec().createSeq(1, comm=PETSc.COMM_SELF)

    def create_jacobian(self) -> PETSc.Mat:
        J = PETSc.Mat().createAIJ((1, 1), nnz=1, comm=PETSc.COMM_SELF)
        J.setUp()
        return J

    def stable_dt(self, cfl: float, x) -> float:
        return float(cfl)  # "element size" 1 s: the CFL step is the CFL number [s]

    def rhs(self, t, x, f) -> None:
        f[:] = -self.rate * x

    def ifunction(self, t, x, xdot, f) -> None:
        f[:] = xdot + self.rate * x

    def ijacobian(self, t, x, xdot, a, P) -> None:
        P.setValue(0, 0, a + self.rate)
        P.assemble()


class _Mute:
    """Route the C-level stdout to /dev/null (PETSc monitors of the scratch steps)."""

    def __enter__(self):
        sys.stdout.flush()
        try:
            self.saved = os.dup(1)
        except OSError:  # no stdout to mute
            self.saved = None
            return
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 1)
        os.close(null)

    def __exit__(self, *exc):
        if self.saved is not None:
            os.dup2(self.saved, 1)
            os.close(self.saved)


def _trial(integ, probe: _Probe, options: dict, t_end: float | None) -> None:
    """Two steps of y' = −λ y with λ Δt = 1e-3 must run and follow e^{−λt}."""
    from .guards import MIN_STEP_FRACTION

    dt = integ.dt_nominal if (integ.fixed_dt or integ.adaptive) else integ.cfl
    probe.rate = 1e-3 / dt
    field = po.suspects(options)
    try:
        with _Mute():
            y = integ.run([1.0], 0.0, [2.0 * dt])[0]
    except NumericalFailure as exc:
        err = integ.petsc_error
        if err is not None:
            raise option_error(err, integ._inserted, options, integ._scene_options) from None
        raise SceneError(field, f"trial step on y' = -y failed: {exc}") from None
    t = integ.ts.getTime()
    if t_end is not None and t < 2.0 * MIN_STEP_FRACTION * t_end:
        raise SceneError(field, f"trial steps reached only t = {t:.3g} s: no progress")
    lt = probe.rate * t
    if lt > 1e-8 and not abs(y - math.exp(-lt)) <= 0.01 * -math.expm1(-lt):
        raise SceneError(
            field,
            f"ts_type {integ.ts_type} does not integrate y' = -y with this formulation "
            f"(y = {y:.6g} after t = {t:.3g} s, expected {math.exp(-lt):.6g})",
        )


def _check_interpolant(integ) -> None:
    """``time.outputs = "interpolate"`` needs ``TSInterpolate`` of the type (and tableau):
    tried inside the trial's last step."""
    ts = integ.ts
    t = 0.5 * (ts.getPrevTime() + ts.getTime())  # inside the last step
    v = ts.getSolution().duplicate()
    try:
        with _Mute():
            ts.interpolate(t, v)
    except PETSc.Error:
        kind = ts.getType()
        raise SceneError(
            "time.outputs",
            f"'interpolate' needs a TS type with an interpolant; ts_type {kind!r} (with "
            "its tableau) has none here: use e.g. bdf, theta, or rosw with "
            "ts_rosw_type 'ra34pw2', or time.outputs = 'steps'",
        ) from None
    finally:
        v.destroy()


def _static_snes() -> None:
    """Set the statics' SNES (prefix ``static_``) from the options, as the statics do."""
    snes = PETSc.SNES().create(comm=PETSc.COMM_SELF)
    snes.setOptionsPrefix(STATIC_PREFIX)
    snes.setFromOptions()
    snes.getKSP().setFromOptions()
    snes.destroy()


def _check_used(integ, options: dict, warn) -> None:
    """Refuse (or warn about) user options PETSc read nowhere."""
    for key in [*po.cli_keys(), *options]:
        field = f"time.petsc.{key}" if key in options and key not in po.cli_keys() else f"-{key}"
        if key in options and key not in po.cli_keys():
            read = key not in integ.unused_scene_options
        else:
            read = po.used(key)
        if read is not False or _ignorable(key):
            continue
        note = unused_note(key, field, integ.ts_type, integ.explicit)
        if not po.unused_allowed():
            raise SceneError(field, note + " (--allow-unused-options: run with a warning)")
        warn(f"fem-mooring: warning: {field}: {note}; PETSc ignores it")


def check_options(
    ts_type: str = "ssp",
    dt: float | None = None,
    options: dict | None = None,
    t_end: float | None = None,
    cfl: float = 0.5,
    warn=None,
    *,
    outputs: str = "steps",
    step_ratio: float = 0.0,
) -> str:
    """Validate a scene's integrator settings and the command line's PETSc options.

    Args:
        ts_type, dt, options, cfl: the scene's ``time`` settings (options without dash).
        t_end: end time [s]; bounds the step.  warn: where warnings go (stderr).
        outputs, step_ratio: ``time.outputs`` and ``time.step_ratio``; ``"interpolate"``
            needs a TS type with an interpolant, tried after the trial steps.

    Returns:
        The TS type PETSc will use.

    Raises:
        SceneError: one line naming the option (or ``time.*`` field) and PETSc's reason.
    """
    from .timestepping import Integrator

    options = dict(options or {})
    warn = warn or (lambda m: print(m, file=sys.stderr))
    _check_ranges(options)
    po.fresh(po.cli_keys())
    probe = _Probe()
    integ = Integrator(
        probe,
        ts_type=ts_type,
        cfl=cfl,
        dt=dt,
        options=options,
        force_cfl=True,
        energy_guard=False,
        resolution_guard=False,
        check_dt=False,
        outputs=outputs,
        step_ratio=step_ratio,
    )
    if integ.fixed_dt or "ts_dt" in po.cli_keys() or "ts_dt" in options:
        check_step(integ.dt_nominal, t_end, _step_field(dt, options))
    _trial(integ, probe, options, t_end)
    if outputs == "interpolate":
        _check_interpolant(integ)
    try:
        _static_snes()
    except PETSc.Error as exc:
        raise option_error(exc, [], {}) from None
    _check_used(integ, options, warn)
    integ.ts.destroy()
    return integ.ts_type
