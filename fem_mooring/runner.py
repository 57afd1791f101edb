"""Run a scene: build the system, solve the statics, integrate, write the results.

:func:`prepare` builds everything that can reject a scene (``fem-mooring check`` stops
there), :func:`initial_state` solves the statics, :func:`run_scene` integrates with
partial results and checkpoints at a cadence (:mod:`fem_mooring.flush`) and restarts
from a checkpoint (:mod:`fem_mooring.checkpoint`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import backend, checkpoint
from .errors import NumericalFailure, SceneError
from .flush import PeriodicWriter
from .initial import apply_initial
from .output import Recorder, plot, tension_components, write_h5, write_json, write_vtk
from .scene import Scene
from .statics import StaticSolver, initial_guess
from .system import CableSystem, Environment
from .timestepping import Integrator
from .waves import BodyWaves


def build_system(scene: Scene) -> CableSystem:
    """The cable system of a scene (on the scene's backend, :mod:`fem_mooring.backend`)."""
    e = scene.environment
    system = CableSystem(
        scene.lines,
        degree=scene.degree,
        env=Environment(g=e.g, rho=e.rho, depth=e.depth),
        fluid=scene.fluid(),
        quadrature_degree=scene.quadrature_degree,
        viscosity=scene.viscosity,
        backend=scene.time.backend,
        slack_ramp=scene.time.slack_ramp,
    )
    system.jacobian_sparsity = scene.time.jacobian_sparsity
    return system


def summarize(rec: Recorder, t_window: float | None = None) -> dict:
    """Per-line tension statistics over the output window t ≥ t_end − t_window."""
    t = np.asarray(rec.times)
    sel = t >= (t[-1] - t_window) if t_window else np.ones_like(t, dtype=bool)
    out = {}
    for k, line in enumerate(rec.system.lines):
        T = np.asarray(rec.tension[k])
        eps_min = min(float(e.min()) for e in rec.strain[k])
        name = line.spec.name
        out[name] = {
            "T0_start": float(T[0, 0]),
            "T0_end": float(T[0, 1]),
            "tension_range_start": float(np.ptp(T[sel, 0])),
            "tension_range_end": float(np.ptp(T[sel, 1])),
            "tension_min": float(T[sel].min()),
            "tension_max": float(T[sel].max()),
            "strain_min": eps_min,
            "slack": bool(eps_min <= 0.0),
        }
        out[name].update(static_components(rec.tension_vector[k][0]))
    return out


def static_components(vectors, names=("start", "end")) -> dict:
    """``T0_<end>_vector`` [x, y, z], ``T0_<end>_horizontal`` and ``T0_<end>_vertical`` [N]
    of the first output time's end tension vectors (rows s = 0, L)."""
    v = np.asarray(vectors, float).reshape(-1, 3)
    parts = tension_components(v)
    out = {}
    for i, end in enumerate(names):
        out[f"T0_{end}_vector"] = [float(c) for c in v[i]]
        out[f"T0_{end}_horizontal"] = float(parts["horizontal"][i])
        out[f"T0_{end}_vertical"] = float(parts["vertical"][i])
    return out


def build_bodies(scene: Scene, compiled: bool | None = None):
    """RigidBody objects of the scene's bodies (``buoy`` library); on the ``compiled``
    backend (``compiled``: the system's backend; None: the scene's) their right-hand sides
    are the numba-compiled ``buoy.kernels`` where these cover the body's fluid; in waves
    (:class:`fem_mooring.waves.BodyWaves`) the plain body evaluates them."""
    import buoy

    if compiled is None:
        compiled = backend.resolve(scene.time.backend) == "compiled"
    current = tuple(float(c) for c in scene.environment.current)
    waves = scene.environment.waves
    # the bodies sit in the same fluid as the lines: the scene's uniform current and waves
    fluid = {"fluid": buoy.UniformCurrent(current)} if any(current) else {}
    if waves is not None:  # the compiled body has no wave kinematics: the plain body
        fluid, compiled = {"fluid": BodyWaves(waves, current)}, False
    elif scene.time.backend is None and "fluid" in fluid:  # the default: where it can run
        compiled = compiled and type(fluid["fluid"]) in buoy.body.COMPILED_FLUIDS
    out = []
    for i, b in enumerate(scene.bodies):
        try:
            cyl = buoy.named_buoy(b.buoy, **b.scales)
            body = buoy.RigidBody.from_cylinder(
                cyl,
                b.model,
                n_points=b.n_points,
                rho=scene.environment.rho,
                gravity=scene.environment.g,
                inertia_form=b.inertia_form,
                compiled=compiled,
                **fluid,
            )
        except ValueError as exc:  # the buoy library names its own parameter
            raise SceneError(f"bodies[{i}]", str(exc)) from None
        out.append(body)
    return out


def initial_coupled_state(scene: Scene, coupled, x_cable: np.ndarray) -> np.ndarray:
    """Cable state plus upright bodies with attachment 0 at its scene position."""
    from buoy import make_state

    x = np.zeros(coupled.size)
    x[: coupled.nc] = x_cable
    for i, (b, spec) in enumerate(zip(coupled.bodies, scene.bodies, strict=True)):
        om = b.attachment_points[0]
        o = coupled.nc + 13 * i
        x[o : o + 13] = make_state(np.asarray(spec.attachment_position) - om)
    return x


def set_initial_velocities(scene: Scene, coupled, x: np.ndarray) -> None:
    """Body velocities at t = 0 (the decay test's v_x(0) with attachment 0 at rest)."""
    from buoy import decay_state, make_state

    for i, (b, spec) in enumerate(zip(coupled.bodies, scene.bodies, strict=True)):
        o = coupled.nc + 13 * i
        U = x[o : o + 13]
        v = np.asarray(spec.initial_velocity, float)
        if not np.any(v):
            continue
        if spec.keep_attachment_at_rest and not b.translation_only:
            if v[1] or v[2]:
                raise ValueError("keep_attachment_at_rest supports a surge velocity only")
            x[o : o + 13] = decay_state(U[0:3], b.attachment_points[0], U[3:7], float(v[0]))
        else:
            x[o : o + 13] = make_state(U[0:3], U[3:7], v, (0.0, 0.0, 0.0), frame="inertial")


@dataclass
class Prepared:
    """A scene ready to run: everything that can reject its input has been built.

    Attributes:
        scene: the scene.  system: the cable system.  dynamic: what is integrated (the
        cable system, or the coupled cables and bodies).  integ: the time integrator.
    """

    scene: Scene
    system: CableSystem
    dynamic: object
    integ: Integrator


def prepare(scene: Scene) -> Prepared:
    """Build the system, the bodies and the integrator of a scene (no statics, no steps).

    The time settings and PETSc options are validated first, on a scratch integrator
    (:func:`fem_mooring.options_check.check_options`), before anything is built.

    Raises:
        SceneError: a body the ``buoy`` library refuses, or PETSc options PETSc rejects.
    """
    from .options_check import check_options

    t = scene.time
    check_options(
        t.ts_type, t.dt, t.petsc, t.t_end, t.cfl, outputs=t.outputs, step_ratio=t.step_ratio
    )
    system = build_system(scene)
    dynamic = system
    if scene.bodies:
        from .coupling import Attachment, CoupledSystem

        dynamic = CoupledSystem(
            system,
            build_bodies(scene, system.backend == "compiled"),
            [Attachment(*a) for a in scene.attachments],
        )
    ts = scene.time
    integ = Integrator(
        dynamic,
        ts_type=ts.ts_type,
        cfl=ts.cfl,
        dt=ts.dt,
        options=ts.petsc,
        force_cfl=ts.force_cfl,
        resolution_guard=scene.resolution_guard,
        jacobian_lag=ts.jacobian_lag,
        outputs=ts.outputs,
        step_ratio=ts.step_ratio,
        recombine=ts.recombine,
        slack_refresh=ts.slack_refresh,
    )
    if not ts.slack_refresh and (integ.explicit or ts.jacobian_lag <= 1):
        why = f"ts_type {integ.ts_type!r} is explicit" if integ.explicit else "jacobian_lag is 1"
        raise SceneError(
            "time.slack_refresh",
            f"false keeps a kept Jacobian (an implicit type, jacobian_lag > 1); {why}: use true",
        )
    if ts.slack_ramp and integ.explicit:
        raise SceneError(
            "time.slack_ramp",
            f"{ts.slack_ramp:g}: a Newton aid of the implicit TS types; "
            f"ts_type {integ.ts_type!r} is explicit, use 0",
        )
    return Prepared(scene, system, dynamic, integ)


def initial_state(prep: Prepared, log=print) -> np.ndarray:
    """The state at t = 0: the statics (if enabled), the bodies' initial velocities and the
    lines' ``[lines.initial]`` profiles."""
    scene, system, dynamic = prep.scene, prep.system, prep.dynamic
    if scene.bodies:
        from .coupling import CoupledStatics

        x0 = initial_coupled_state(scene, dynamic, initial_guess(system))
        dynamic.set_end_data(x0)
        if scene.statics:
            cs = CoupledStatics(dynamic, StaticSolver(system))
            x0 = cs.solve(x0)
            log(
                f"statics: lines and {len(dynamic.bodies)} body(ies), "
                f"{cs.iterations} outer Newton iterations"
            )
            if scene.static_balance:
                dynamic.set_end_data(x0)
                system.set_balance(x0[: system.size])
        set_initial_velocities(scene, dynamic, x0)
        return apply_initial(system, scene.lines, x0)
    if scene.statics:
        static = StaticSolver(system)
        x0 = static.solve()
        log(
            f"statics: {static.iterations} Newton iterations, {static.stiffness_steps} "
            f"stiffness and {static.continuation_steps} pseudo-transient continuation steps"
        )
        if scene.static_balance:
            system.set_balance(x0)
        return apply_initial(system, scene.lines, x0)
    return apply_initial(system, scene.lines, initial_guess(system))


def _fused_note(prep: Prepared) -> str | None:
    """Why the coupled explicit right-hand side on the compiled backend is not the fused
    call (:mod:`fem_mooring.backend.fused`); None when it is or does not apply."""
    if prep.system.backend != "compiled":
        return None
    return getattr(prep.dynamic, "fused_note", None)


def check_scene(scene: Scene) -> Prepared:
    """Everything :func:`run_scene` does before the statics that can reject input."""
    prep = prepare(scene)
    if scene.bodies:
        x0 = initial_coupled_state(scene, prep.dynamic, initial_guess(prep.system))
        set_initial_velocities(scene, prep.dynamic, x0)
    else:
        x0 = initial_guess(prep.system)
    apply_initial(prep.system, scene.lines, x0)
    return prep


def run_scene(
    scene: Scene,
    out: Path,
    scene_text: str = "",
    window: float | None = None,
    log=print,
    restart: Path | None = None,
    progress=None,
) -> dict:
    """Run a scene and write ``results.h5``, ``summary.json``, ``tensions.png``, VTK shapes.

    While it runs, ``results.h5`` is rewritten with ``complete = false`` at the cadence of
    the scene's ``[output]`` table, and so is ``checkpoint.h5`` if checkpoints are on;
    ``summary.json`` says ``complete = false`` until everything else is written.  On a
    numerical failure the results computed so far are written with ``complete = false``
    and the diagnosis, and the failure is re-raised.

    Args:
        scene: the scene.  out: the output directory.  scene_text: the scene file's text
            and overrides (stored in ``results.h5``).  window: summary statistics over the
            last ``window`` seconds [s].  log: progress messages.
        restart: a checkpoint of this scene to continue from (the statics are skipped).
        progress: an object with ``update(t, steps)``, called at every output time, and
            ``close()``, called when the stepping ends (a progress display).

    Raises:
        SceneError: bad input, or a checkpoint of another scene.
        NumericalFailure: the statics or the time integration failed.
    """
    run = _SceneRun(scene, Path(out), scene_text, log, restart)
    x0, t0 = run.start()
    failure = run.integrate(x0, t0, progress)
    summary = run.finish(failure, window)
    if failure is not None:
        raise failure
    return summary


class _SceneRun:
    """One run of :func:`run_scene`: its system, recorder, checkpoint and writes."""

    def __init__(self, scene: Scene, out: Path, scene_text: str, log, restart: Path | None):
        out.mkdir(parents=True, exist_ok=True)
        self.t_start = time.perf_counter()
        self.scene, self.out, self.scene_text, self.log = scene, out, scene_text, log
        self.restart = restart
        self.prep = prep = prepare(scene)
        self.system, self.dynamic, self.integ = prep.system, prep.dynamic, prep.integ
        system = self.system
        log(
            f"{scene.name}: {len(system.lines)} line(s), P = {system.degree}, "
            f"{system.size} dofs, backend {system.backend}"
            + (f" ({system.backend_note})" if system.backend_note else "")
            + (f"; coupled right-hand side in Python ({n})" if (n := _fused_note(prep)) else "")
        )
        self.rec = Recorder(self.dynamic)
        self.ck = None
        if restart is not None:
            self.ck = checkpoint.read(restart)
            checkpoint.check(self.ck, scene.raw, self.dynamic.size, self.integ.ts_type, self.rec)
        self.wall_before = self.ck.wall_time_s if self.ck else 0.0
        self.digest = checkpoint.scene_hash(scene.raw)
        self.snap: dict = {}  # the integrator's state at the last output time (checkpoints)

    def wall(self) -> float:
        """Wall time of the run, restarts included [s]."""
        return self.wall_before + time.perf_counter() - self.t_start

    def base(self, status: str, failure=None) -> dict:
        """The summary's common entries."""
        rec, integ, system, ck = self.rec, self.integ, self.system, self.ck
        return {
            "scene": self.scene.name,
            "complete": status == "complete",
            "status": status,
            "failure": failure,
            "t_end": float(rec.times[-1]) if len(rec) else None,
            "steps": integ.steps,
            "rhs_calls": integ.rhs_calls,
            "dofs": system.size,
            "degree": system.degree,
            "ts_type": integ.ts_type,
            "backend": system.backend,
            "wall_time_s": self.wall(),
            "restarted_at": ck.time if ck else None,
            "scene_hash": self.digest,
        }

    def meta(self, complete: bool, failure: str = "") -> dict:
        """The attributes of ``results.h5``."""
        return {
            "complete": complete,
            "failure": failure,
            "t_reached": float(self.rec.times[-1]) if len(self.rec) else 0.0,
            "ts_type": self.integ.ts_type,
            "degree": self.system.degree,
            "body_names": [b.name for b in self.scene.bodies],
        }

    def write_partial(self, t: float) -> None:
        """The results so far, marked incomplete."""
        write_h5(self.out / "results.h5", self.rec, self.scene_text, self.meta(False),
                 compression=None)  # fmt: skip
        write_json(self.out / "summary.json", self.base("partial"), sync=True)

    def record(self, t: float, x: np.ndarray) -> None:
        """One output; with checkpoints on, the integrator's state to checkpoint."""
        self.rec(t, x)
        if self.scene.output.checkpoint_every > 0:
            integ = self.integ
            self.snap.update(
                t=float(t),
                x=np.array(x, copy=True),
                dt=float(integ.ts.getTimeStep()),
                steps=integ.steps,
                rhs_calls=integ.rhs_calls,
                n=len(self.rec),
            )

    def write_checkpoint(self, t: float | None = None, x=None) -> None:
        """Checkpoint at the last output time (what :meth:`record` kept)."""
        snap = self.snap
        ck_now = checkpoint.Checkpoint(
            state=snap["x"],
            time=snap["t"],
            dt=snap["dt"],
            steps=snap["steps"],
            rhs_calls=snap["rhs_calls"],
            wall_time_s=self.wall(),
            scene_hash=self.digest,
            ts_type=self.integ.ts_type,
            records=self.rec.arrays(snap["n"]),
            balance=self.system.balance,
        )
        checkpoint.write(self.out / checkpoint.NAME, ck_now)

    def start(self) -> tuple[np.ndarray, float]:
        """The initial state and time: the statics, or the checkpoint's state."""
        write_json(self.out / "summary.json", self.base("partial"), sync=True)  # no stale one
        ck = self.ck
        if ck is None:
            (self.out / "results.h5").unlink(missing_ok=True)
            try:
                x0 = initial_state(self.prep, self.log)
            except NumericalFailure as exc:
                write_json(self.out / "summary.json", self.base("failed", str(exc)), sync=True)
                raise
            return x0, 0.0
        self.system.balance = ck.balance
        self.integ.step_count, self.integ.rhs_calls = ck.steps, ck.rhs_calls
        self.log(f"restart from {self.restart} at t = {ck.time:g} s, step {ck.steps}; "
                 "statics skipped")  # fmt: skip
        self.write_partial(ck.time)
        return ck.state, ck.time

    def integrate(self, x0: np.ndarray, t0: float, progress) -> NumericalFailure | None:
        """Step to the end time, writing at the output cadence; the failure, if any."""
        ts, o, ck, integ = self.scene.time, self.scene.output, self.ck, self.integ
        n_out = int(round(ts.t_end / ts.output_dt))
        times = np.linspace(0.0, ts.t_end, n_out + 1)[1:]
        if ck is not None:
            times = times[len(self.rec.times) - 1 :]
        writer = PeriodicWriter(
            self.record,
            self.write_partial,
            self.write_checkpoint,
            flush_every=o.flush_every,
            flush_wall=o.flush_wall,
            flush_gap=o.flush_gap,
            checkpoint_every=o.checkpoint_every,
            t0=t0,
            write_at_start=ck is None,
        )

        def deliver(t: float, x: np.ndarray) -> None:
            writer(t, x)
            if progress is not None:
                progress.update(t, integ.steps)

        failure = None
        self.t_step, self.c_step = time.perf_counter(), time.process_time()
        try:
            integ.run(x0, t0, times, deliver, resume=ck is not None, dt=ck.dt if ck else None)
        except NumericalFailure as exc:
            failure = exc
        except KeyboardInterrupt:  # Ctrl-C, or SIGTERM under the command: keep what was computed
            self.interrupted(t0)
            raise
        finally:
            if progress is not None:
                progress.close()
        return failure

    def interrupted(self, t0: float) -> None:
        """Write what was computed before an interruption (and its checkpoint)."""
        rec = self.rec
        rec.trim()
        msg = f"interrupted at t = {float(rec.times[-1]) if len(rec) else t0:g} s"
        if self.snap and self.snap["n"] <= len(rec):
            self.write_checkpoint()
        write_h5(self.out / "results.h5", rec, self.scene_text, self.meta(False, msg))
        write_json(self.out / "summary.json", self.base("interrupted", msg), sync=True)

    def finish(self, failure: NumericalFailure | None, window: float | None) -> dict:
        """Write the results, plots, VTK shapes and the summary (last); the summary."""
        stepping = time.perf_counter() - self.t_step
        stepping_cpu = time.process_time() - self.c_step
        scene, rec, integ, out = self.scene, self.rec, self.integ, self.out
        summary = self.base(
            "complete" if failure is None else "failed", None if failure is None else str(failure)
        )
        summary["stepping_time_s"] = stepping
        summary["stepping_cpu_time_s"] = stepping_cpu
        summary["resolution_warning"] = integ.resolution_warning
        summary["newton"] = integ.newton_stats()
        if integ.resolution_warning:
            self.log(integ.resolution_warning["message"])
        summary["lines"] = summarize(rec, window)
        if scene.bodies or scene.analysis.points:
            from .report import leg_summary

            summary.update(leg_summary(scene, rec))
        write_h5(out / "results.h5", rec, self.scene_text,
                 self.meta(failure is None, summary["failure"] or ""))  # fmt: skip
        plot(out / "tensions.png", rec)
        if scene.bodies:
            from .report import plot_leg

            plot_leg(out / "leg.png", scene, rec)
        write_vtk(out / "vtk", rec)
        summary["wall_time_s"] = self.wall()
        write_json(out / "summary.json", summary, sync=True)  # last: complete means all written
        return summary
