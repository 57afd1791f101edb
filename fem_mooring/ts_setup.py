"""Setting up the PETSc ``TS`` of an :class:`fem_mooring.timestepping.Integrator`.

:class:`TSSetup` is a base of the integrator: the scene's PETSc defaults under the options
database, the TS and its callbacks, the step guard, and the refusals of a setup that cannot
run, each naming the scene field (or the PETSc option) that asked for it.
"""

from __future__ import annotations

from petsc4py import PETSc

from . import compat, guards, petsc_options
from .errors import SceneError
from .petsc_options import option_error, option_field
from .stability import METHOD_OPTIONS

EXPLICIT_TYPES = {"ssp", "rk", "euler"}
_IMPLICIT = "use bdf, theta, beuler or cn for implicit stepping"
UNSUPPORTED_TYPES = {
    # ARKIMEX with only an IFunction converges to a wrong solution here (O(1) error at
    # every dt in the manufactured-solution study); until the IMEX split exists it is refused.
    "arkimex": "an IMEX split (explicit RHS + implicit IFunction) is not implemented yet; "
    + _IMPLICIT,
    # these end PETSc 3.18 with a segmentation fault at the first step of an IFunction
    "alpha2": "it integrates second-order systems (an I2Function); the cable equations are "
    "first order; use alpha, " + _IMPLICIT,
    "discgrad": "it needs a gradient (discrete-gradient) formulation; " + _IMPLICIT,
    "mimex": "PETSc 3.18 crashes with it on an IFunction alone; " + _IMPLICIT,
    # these do not run, or do not advance the state, with an IFunction alone
    "glee": "with an IFunction alone it does not advance the state; " + _IMPLICIT,
    "basicsymplectic": "it needs a position/momentum split of the RHS; " + _IMPLICIT,
    "mprk": "it needs a slow/fast split of the RHS; " + _IMPLICIT,
    "irk": "PETSc 3.18 cannot set up its Kronecker matrix for this Jacobian; " + _IMPLICIT,
    "python": "it needs a Python TS implementation; " + _IMPLICIT,
    "pseudo": "it is pseudo-transient continuation towards a steady state, not time accurate "
    "(a steady state is what the statics solve for); " + _IMPLICIT,
}


def _has(opts: PETSc.Options, key: str) -> bool:
    """Whether the database has an option, without marking it read (as ``hasName`` does)."""
    return (opts.prefix or "") + key in PETSc.Options().getAll()


def _set_default(opts: PETSc.Options, key: str, value, inserted: list) -> None:
    """Set an option unless the user's options database already has it."""
    if not _has(opts, key):
        opts.setValue(key, value)
        inserted.append(key)


class TSSetup:
    """The TS setup of an :class:`~fem_mooring.timestepping.Integrator` (a base class); it
    uses the integrator's callbacks ``_rhs``, ``_ifunction``, ``_ijacobian``, ``_prestep``
    and ``_poststep``."""

    def _configure(self, system, ts_type, dt, options: dict, prefix, force_cfl) -> PETSc.TS:
        """The TS from the scene's defaults and the options database, and the step guard;
        PETSc's refusals as a :class:`SceneError` naming the field.  The scene's defaults
        are removed from the database afterwards (the next integrator starts clean)."""
        opts = PETSc.Options(prefix)
        ins: list[str] = []
        keys_before = set(PETSc.Options().getAll())
        defaults = {
            "ts_type": ts_type,
            "ts_ssp_type": "rks3",
            "ts_ssp_nstages": 4,
            "ts_rk_type": "3bs",
            "ts_adapt_type": "none",
            "ksp_type": "preonly",
            "pc_type": "lu",
            # RCM leaves no fill in the LU of a line's banded Jacobian of dense blocks and
            # little in that of its probed sparsity (PETSc's nested dissection fills
            # both): −10 % per implicit step, the answer the same to round-off
            # (docs/performance.md, "The compiled implicit path", "The Jacobian's true
            # sparsity")
            "pc_factor_mat_ordering_type": "rcm",
        }
        defaults.update(options)
        for k, v in defaults.items():
            _set_default(opts, k, v, ins)
        compat.alias_petsc_options(opts, ins)  # names PETSc changed after 3.22
        self._user_dt = user_dt = _has(opts, "ts_dt")  # -ts_dt or time.petsc.ts_dt fix the step
        try:
            if user_dt:  # before PETSc parses it (3.22 refuses NaN itself, unclearly)
                self._check_user_dt(opts, ins, options)
            ts = self._create_ts(system, opts, prefix, dt, user_dt, ins)
            # the explicit scheme's stability function is one PETSc step of it: PETSc
            # rejects some method options only there (-ts_ssp_nstages 5 with rks3)
            self.guard = guards.StepGuard(system, self.scheme, self.explicit, self.cfl, force_cfl)
        except PETSc.Error as exc:
            raise option_error(exc, ins, options) from None
        except SceneError:
            raise
        except ValueError as exc:  # a method whose stability function is not a polynomial
            raise SceneError(self._method_field(ins, options), str(exc)) from None
        finally:
            petsc_options.note_renamed_reads(ins, prefix)
            #: Scene options PETSc read nowhere (:func:`options_check.check_options`).
            self.unused_scene_options = [
                k for k in ins if k in options and petsc_options.used(k) is False
            ]
            for k in ins:  # scene defaults must not leak into the next integrator
                opts.delValue(k)
            # nor PETSc's own copies of them under a deprecated name's successor (PETSc
            # 3.23+ copies -ts_max_reject into -ts_max_step_rejections when it reads it)
            for k in set(PETSc.Options().getAll()) - keys_before:
                PETSc.Options().delValue(k)
        return ts

    def _check_controls(self, check_dt: bool, outputs: str, step_ratio: float, options) -> None:
        """Refuse a step control that cannot run: a bad fixed step, an explicit scheme with
        neither an adaptive nor a fixed step above its CFL bound, an unknown output mode, a
        step ratio without an adaptive step."""
        if check_dt and self.fixed_dt:
            ins = self._inserted
            field = option_field("ts_dt", ins, options) if self._user_dt else "time.dt"
            petsc_options.check_step(self.dt_nominal, None, field)
        if not (self.adaptive or self.fixed_dt):
            self.guard.refuse_cfl()
        if outputs not in ("steps", "interpolate"):
            raise SceneError("time.outputs", f"{outputs!r}: 'steps' or 'interpolate'")
        if step_ratio and not self.adaptive:
            raise SceneError(
                "time.step_ratio",
                f"{step_ratio:g} rounds an adaptive step: needs time.petsc.ts_adapt_type "
                "(e.g. 'basic'); this run's step is fixed or set by the CFL control, use 0",
            )

    def _create_ts(self, system, opts, prefix, dt, user_dt, ins) -> PETSc.TS:
        ts = PETSc.TS().create(comm=PETSc.COMM_SELF)
        ts.setOptionsPrefix(prefix)
        ts.setProblemType(PETSc.TS.ProblemType.NONLINEAR)
        self.x = system.new_vector()
        self.f = system.new_vector()
        ts.setTimeStep(dt if dt is not None else 1e-3)
        ts.setFromOptions()
        self.adaptive = opts.getString("ts_adapt_type", "none") != "none"
        every = PETSc.Options().getAll()  # getString would mark the options read
        self._scene_options = {k: every.get((opts.prefix or "") + k) for k in ins}
        self._inserted = ins
        self.ts_type = ts.getType()
        if self.ts_type in UNSUPPORTED_TYPES:
            field = option_field("ts_type", ins, {})
            raise SceneError(field, f"{self.ts_type!r}: {UNSUPPORTED_TYPES[self.ts_type]}")
        self.dt_nominal = ts.getTimeStep()
        self.fixed_dt = dt is not None or user_dt
        self.explicit = self.ts_type in EXPLICIT_TYPES
        self.scheme = guards.scheme_of(self.ts_type, opts)
        if self.explicit:
            ts.setRHSFunction(self._rhs, self.f)
        else:
            self.J = system.create_jacobian()
            ts.setIFunction(self._ifunction, self.f)
            ts.setIJacobian(self._ijacobian, self.J, self.J)
        ts.setExactFinalTime(PETSc.TS.ExactFinalTime.MATCHSTEP)
        ts.setMaxSteps(10**9)
        ts.setPreStep(self._prestep)
        ts.setPostStep(self._poststep)
        if not self.explicit:
            ts.getSNES().setFromOptions()
            ts.getSNES().getKSP().setFromOptions()
            ts.getSNES().getKSP().getPC().setFromOptions()
        return ts

    @staticmethod
    def _check_user_dt(opts: PETSc.Options, inserted: list, scene_options: dict) -> None:
        """Refuse a ``ts_dt`` that is a number but not a valid step (NaN, ≤ 0, infinite)."""
        raw = PETSc.Options().getAll().get((opts.prefix or "") + "ts_dt")
        try:
            value = float(raw)
        except (TypeError, ValueError):
            return  # not a number: PETSc's own error names it
        petsc_options.check_step(value, None, option_field("ts_dt", inserted, scene_options))

    def _method_field(self, ins: list[str], options: dict) -> str:
        """The field that chose the explicit method: a method option the user set."""
        for key in reversed(METHOD_OPTIONS.get(self.ts_type, ())):
            if key not in ins or key in options:
                return option_field(key, ins, options)
        return option_field("ts_type", ins, options)
