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
        scene.lines, degree=scene.degree, env=Environment(g=e.g, rho=e.rho, depth=e.depth),
        fluid=scene.fluid(), quadrature_degree=scene.quadrature_degree,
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
            "T0_start": float(T[0, 0]), "T0_end": float(T[0, 1]),
            "tension_range_start": float(np.ptp(T[sel, 0])),
            "tension_range_end": float(np.ptp(T[sel, 1])),
            "tension_min": float(T[sel].min()), "tension_max": float(T[sel].max()),
            "strain_min": eps_min, "slack": bool(eps_min <= 0.0),
        }
    return out


def run_scene(scene: Scene, out: Path, scene_text: str = "", window: float | None = None,
              log=print) -> dict:
    """Run a scene and write ``results.h5``, ``summary.json``, ``tensions.png``, VTK shapes.

    On a numerical failure the results computed so far are written with
    ``complete = false`` and the failure is re-raised.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    system = build_system(scene)
    log(f"{scene.name}: {len(system.lines)} line(s), P = {system.degree}, {system.size} dofs")
    if scene.statics:
        static = StaticSolver(system)
        x0 = static.solve()
        log(f"statics: {static.iterations} Newton iterations, "
            f"{static.continuation_steps} continuation steps")
    else:
        x0 = initial_guess(system)
    ts = scene.time
    integ = Integrator(system, ts_type=ts.ts_type, cfl=ts.cfl, dt=ts.dt, options=ts.petsc)
    rec = Recorder(system)
    n_out = int(round(ts.t_end / ts.output_dt))
    times = np.linspace(0.0, ts.t_end, n_out + 1)[1:]
    failure = None
    try:
        integ.run(x0, 0.0, times, rec)
    except NumericalFailure as exc:
        failure = exc
    wall = time.perf_counter() - t_start
    summary = {
        "scene": scene.name, "complete": failure is None,
        "failure": None if failure is None else str(failure),
        "t_end": rec.times[-1], "steps": integ.steps, "rhs_calls": integ.rhs_calls,
        "dofs": system.size, "degree": system.degree, "ts_type": integ.ts_type,
        "wall_time_s": wall, "lines": summarize(rec, window),
    }
    meta = {"complete": failure is None, "failure": summary["failure"] or "",
            "ts_type": integ.ts_type, "degree": system.degree}
    write_h5(out / "results.h5", rec, scene_text, meta)
    write_json(out / "summary.json", summary)
    plot(out / "tensions.png", rec)
    write_vtk(out / "vtk", rec)
    if failure is not None:
        raise failure
    return summary
