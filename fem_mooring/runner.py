"""Run a scene: build the system, solve the statics, integrate, write the results."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from .errors import NumericalFailure
from .output import Recorder, plot, write_h5, write_json, write_vtk
from .scene import Scene
from .statics import StaticSolver, initial_guess
from .system import CableSystem, Environment
from .timestepping import Integrator


def build_system(scene: Scene) -> CableSystem:
    """The cable system of a scene."""
    e = scene.environment
    return CableSystem(
        scene.lines,
        degree=scene.degree,
        env=Environment(g=e.g, rho=e.rho, depth=e.depth),
        fluid=scene.fluid(),
        quadrature_degree=scene.quadrature_degree,
        viscosity=scene.viscosity,
    )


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
    return out


def build_bodies(scene: Scene):
    """RigidBody objects of the scene's bodies (``buoy`` library)."""
    import buoy

    out = []
    for b in scene.bodies:
        cyl = buoy.named_buoy(b.buoy, **b.scales)
        out.append(
            buoy.RigidBody.from_cylinder(
                cyl,
                b.model,
                n_points=b.n_points,
                rho=scene.environment.rho,
                gravity=scene.environment.g,
            )
        )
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


def run_scene(
    scene: Scene, out: Path, scene_text: str = "", window: float | None = None, log=print
) -> dict:
    """Run a scene and write ``results.h5``, ``summary.json``, ``tensions.png``, VTK shapes.

    On a numerical failure the results computed so far are written with
    ``complete = false`` and the failure is re-raised.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    system = build_system(scene)
    log(f"{scene.name}: {len(system.lines)} line(s), P = {system.degree}, {system.size} dofs")
    dynamic = system
    if scene.bodies:
        from .coupling import Attachment, CoupledStatics, CoupledSystem

        dynamic = CoupledSystem(
            system, build_bodies(scene), [Attachment(*a) for a in scene.attachments]
        )
        x0 = initial_coupled_state(scene, dynamic, initial_guess(system))
        dynamic.set_end_data(x0)
        if scene.statics:
            cs = CoupledStatics(dynamic, StaticSolver(system))
            x0 = cs.solve(x0)
            log(
                f"statics: lines and {len(dynamic.bodies)} body(ies), "
                f"{cs.iterations} outer Newton iterations"
            )
        set_initial_velocities(scene, dynamic, x0)
    elif scene.statics:
        static = StaticSolver(system)
        x0 = static.solve()
        log(
            f"statics: {static.iterations} Newton iterations, "
            f"{static.continuation_steps} continuation steps"
        )
    else:
        x0 = initial_guess(system)
    ts = scene.time
    integ = Integrator(
        dynamic,
        ts_type=ts.ts_type,
        cfl=ts.cfl,
        dt=ts.dt,
        options=ts.petsc,
        force_cfl=ts.force_cfl,
        resolution_guard=scene.resolution_guard,
    )
    rec = Recorder(dynamic)
    n_out = int(round(ts.t_end / ts.output_dt))
    times = np.linspace(0.0, ts.t_end, n_out + 1)[1:]
    failure = None
    try:
        integ.run(x0, 0.0, times, rec)
    except NumericalFailure as exc:
        failure = exc
    wall = time.perf_counter() - t_start
    summary = {
        "scene": scene.name,
        "complete": failure is None,
        "failure": None if failure is None else str(failure),
        "t_end": rec.times[-1],
        "steps": integ.steps,
        "rhs_calls": integ.rhs_calls,
        "dofs": system.size,
        "degree": system.degree,
        "ts_type": integ.ts_type,
        "wall_time_s": wall,
        "lines": summarize(rec, window),
    }
    if scene.bodies or scene.analysis.points:
        from .report import leg_summary

        summary.update(leg_summary(scene, rec))
    meta = {
        "complete": failure is None,
        "failure": summary["failure"] or "",
        "ts_type": integ.ts_type,
        "degree": system.degree,
        "body_names": [b.name for b in scene.bodies],
    }
    write_h5(out / "results.h5", rec, scene_text, meta)
    write_json(out / "summary.json", summary)
    plot(out / "tensions.png", rec)
    if scene.bodies:
        from .report import plot_leg

        plot_leg(out / "leg.png", scene, rec)
    write_vtk(out / "vtk", rec)
    if failure is not None:
        raise failure
    return summary
