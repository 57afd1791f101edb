"""Stability at the extremes: run the matrix of :mod:`verification.extremes_cells`.

    fem-mooring verify extremes [--fast] [--only TEXT] [--json PATH] [--markdown PATH]

Each cell ends in one of three outcomes:

* ``valid``: the run completed and passed every check that applies to it —
  a finite state at every output; tensions finite and ≥ 0 at every node and end; where
  the scene can only lose energy (a cable-only scene in still water,
  :func:`fem_mooring.energy.applicable`), the balance E − W_in never above its start by
  more than :data:`TOL_ENERGY` of the motion's energy scale; where the cell has a
  reference (the same cell at half the step), the peak tension within
  :data:`TOL_PEAK` and the end-tension histories within :data:`TOL_HISTORY` (of the peak)
  of the reference's.
* ``diagnosed``: the run stopped with a :class:`fem_mooring.errors.NumericalFailure` or
  :class:`fem_mooring.errors.SceneError`, whose message names the cause.
* ``undetected``: anything else — a failed check on a completed run, or any other
  exception (a crash without a diagnosis).  Each one is a bug.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from fem_mooring import energy as energy_mod
from fem_mooring.errors import NumericalFailure, SceneError
from fem_mooring.guards import ENERGY_GROWTH_TOL

from .extremes_cells import Cell, all_cells

TOL_ENERGY = ENERGY_GROWTH_TOL
"""Largest growth of E − W_in over the energy scale of a valid run [-]: the integrator's
own guard, so that no explicit run it lets through can fail this check by design."""
TOL_PEAK = 1e-2
"""Largest relative difference of the peak tension from the half-step reference [-]."""
TOL_HISTORY = 5e-2
"""Largest difference of the end-tension histories from the half-step reference, over the
reference's peak tension [-]."""


class Trace:
    """Output-time record of a run: end tensions, extreme nodal tensions, finiteness."""

    def __init__(self, system):
        self.system = getattr(system, "cable", system)
        self.times: list[float] = []
        self.ends: list[np.ndarray] = []
        self.t_max = 0.0
        self.t_min = math.inf
        self.finite = True

    def __call__(self, t: float, x: np.ndarray) -> None:
        s = self.system
        self.finite &= bool(np.all(np.isfinite(x)))
        x = x[: s.size]
        ends, tmax, tmin = [], 0.0, math.inf
        for k, line in enumerate(s.lines):
            ends += [s.end_tension(k, 0, x), s.end_tension(k, 1, x)]
            T = line.spec.law.tension_np(s.strain(k, x))
            tmax, tmin = max(tmax, float(np.max(T))), min(tmin, float(np.min(T)))
        e = np.asarray(ends)
        self.times.append(float(t))
        self.ends.append(e)
        self.t_max = max(self.t_max, tmax, float(np.max(e)))
        self.t_min = min(self.t_min, tmin, float(np.min(e)))

    @property
    def peak(self) -> float:
        """Largest tension [N] at any node or end, any output time."""
        return self.t_max


def _build(cell: Cell, t_end: float):
    """Scene, dynamic system and initial state of a cell."""
    from fem_mooring.coupling import Attachment, CoupledStatics, CoupledSystem
    from fem_mooring.runner import (
        build_bodies,
        build_system,
        initial_coupled_state,
        set_initial_velocities,
    )
    from fem_mooring.statics import StaticSolver, initial_guess

    sc = cell.scene(t_end)
    cab = build_system(sc)
    if sc.bodies:
        dyn = CoupledSystem(cab, build_bodies(sc), [Attachment(*a) for a in sc.attachments])
        x0 = initial_coupled_state(sc, dyn, initial_guess(cab))
        dyn.set_end_data(x0)
        x0 = CoupledStatics(dyn, StaticSolver(cab)).solve(x0)
        set_initial_velocities(sc, dyn, x0)
        return sc, dyn, x0
    if cell.initial is not None:
        return sc, cab, cell.initial(cab)
    return sc, cab, (StaticSolver(cab).solve() if sc.statics else initial_guess(cab))


def simulate(cell: Cell, t_end: float, step_scale: float = 1.0) -> dict:
    """Run one cell (with its step scaled by ``step_scale``); returns the raw record."""
    from fem_mooring.timestepping import Integrator

    t0, c0 = time.perf_counter(), time.process_time()
    rec: dict = {"failure": None, "error": None}
    trace = None
    balance = None
    try:
        sc, dyn, x0 = _build(cell, t_end)
        dt = None if cell.dt is None else cell.dt * step_scale
        integ = Integrator(
            dyn,
            ts_type=cell.ts_type,
            cfl=cell.cfl * step_scale,
            dt=dt,
            options=dict(cell.options),
            force_cfl=cell.force_cfl,
            # the matrix counts a warned front as a diagnosis: "warn" runs stop here
            resolution_guard="stop" if sc.resolution_guard == "warn" else sc.resolution_guard,
        )
        trace = Trace(dyn)
        if energy_mod.applicable(dyn) is None:
            balance = energy_mod.EnergyBalance(
                dyn, 0.0, x0, work_theta(cell), bdf2=cell.ts_type == "bdf"
            )

            def monitor(ts, step, t, X):
                if step > 0:
                    balance.step(t, X.getArray(readonly=True))

            integ.ts.setMonitor(monitor)
        n_out = int(round(t_end / cell.output_dt))
        times = np.linspace(0.0, t_end, n_out + 1)[1:]
        rec["steps"] = None
        try:
            integ.run(x0, 0.0, times, trace)
        finally:
            integ.ts.cancelMonitor()
            rec["steps"] = integ.steps
        rec["dofs"] = getattr(dyn, "size", None)
    except (NumericalFailure, SceneError) as exc:
        rec["failure"] = f"{type(exc).__name__}: {exc}"
    except Exception as exc:  # noqa: BLE001 - an undiagnosed crash is an outcome here
        rec["error"] = f"{type(exc).__name__}: {exc}"
    rec["wall_time_s"] = time.perf_counter() - t0
    rec["cpu_time_s"] = time.process_time() - c0
    rec["trace"] = trace
    rec["balance"] = balance
    return rec


def work_theta(cell: Cell) -> float:
    """End-work quadrature weight θ matching the integrator (see ``EnergyBalance``)."""
    if cell.ts_type == "beuler":
        return 1.0
    if cell.ts_type == "theta":
        o = dict(cell.options)
        return float(o.get("ts_theta_theta", 0.5))
    return 0.5


def _history_difference(a: Trace, b: Trace) -> float:
    """max |T_a − T_b| over the common output times and ends, over b's peak [-]."""
    tb = {round(t, 9): e for t, e in zip(b.times, b.ends, strict=True)}
    diffs = [np.max(np.abs(e - tb[round(t, 9)])) for t, e in zip(a.times, a.ends, strict=True)]
    diffs = [d for d, t in zip(diffs, a.times, strict=True) if round(t, 9) in tb]
    return float(max(diffs, default=0.0) / max(b.peak, 1e-300))


def classify(cell: Cell, run: dict, ref: dict | None) -> dict:
    """Outcome of a cell from its run and (optional) reference run."""
    out = {
        "group": cell.group,
        "label": cell.label,
        "integrator": cell.integrator,
        "steps": run.get("steps"),
        "dofs": run.get("dofs"),
        "wall_time_s": run["wall_time_s"] + (ref["wall_time_s"] if ref else 0.0),
        "cpu_time_s": run["cpu_time_s"] + (ref["cpu_time_s"] if ref else 0.0),
        "message": run["failure"] or run["error"] or "",
        "checks": [],
        "peak_tension": None,
        "min_tension": None,
        "energy_growth": None,
        "energy_drift": None,
        "energy_scale": None,
        "reference_peak_difference": None,
        "reference_history_difference": None,
    }
    tr, bal = run["trace"], run["balance"]
    if tr is not None and tr.times:
        out["peak_tension"], out["min_tension"] = tr.peak, tr.t_min
    if bal is not None:
        out["energy_growth"] = bal.growth / bal.scale
        out["energy_drift"], out["energy_scale"] = bal.drift, bal.scale
    if run["error"]:
        out["outcome"] = "undetected"
        out["checks"].append("crashed without a diagnosis")
        return _finite(out)
    if run["failure"]:
        out["outcome"] = "diagnosed"
        return _finite(out)
    bad = out["checks"]
    if not tr.finite:
        bad.append("non-finite state at an output")
    if not (math.isfinite(tr.t_max) and math.isfinite(tr.t_min) and tr.t_min >= 0.0):
        bad.append(f"tension not finite or negative (min {tr.t_min:.3g} N)")
    if bal is not None and not out["energy_growth"] <= TOL_ENERGY:
        bad.append(f"energy grew by {out['energy_growth']:.2e} of its scale (> {TOL_ENERGY:g})")
    if ref is not None:
        if ref["failure"] or ref["error"]:
            bad.append(f"half-step reference failed: {ref['failure'] or ref['error']}")
        else:
            rt = ref["trace"]
            dp = abs(tr.peak - rt.peak) / max(rt.peak, 1e-300)
            dh = _history_difference(tr, rt)
            out["reference_peak_difference"] = dp
            out["reference_history_difference"] = dh
            if not dp <= TOL_PEAK:
                bad.append(f"peak tension {dp:.2e} from the half-step reference (> {TOL_PEAK:g})")
            if not dh <= TOL_HISTORY:
                bad.append(
                    f"tension history {dh:.2e} from the half-step reference (> {TOL_HISTORY:g})"
                )
    out["outcome"] = "undetected" if bad else "valid"
    return _finite(out)


def _finite(rec: dict) -> dict:
    """Non-finite numbers as None (JSON has no NaN); the checks say what happened."""
    return {
        k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in rec.items()
    }


def run_cell(cell: Cell, fast: bool = False) -> dict:
    """Run, reference and classify one cell."""
    t_end = cell.fast_t_end if fast else cell.t_end
    run = simulate(cell, t_end)
    ref = None
    if cell.reference and not (run["failure"] or run["error"]):
        ref = simulate(cell, t_end, step_scale=0.5)
    rec = classify(cell, run, ref)
    rec["t_end"] = t_end
    return rec


def select(fast: bool = False, only: str = "") -> list[Cell]:
    """The cells of the full matrix or of the fast subset, optionally filtered by text."""
    cells = [c for c in all_cells() if not fast or c.fast_t_end is not None]
    if only:
        cells = [c for c in cells if only.lower() in f"{c.group} {c.label}".lower()]
    return cells


def run_matrix(
    fast: bool = False, only: str = "", progress: Callable[[dict], None] | None = None
) -> dict:
    """Run every selected cell; returns ``{"cells": [...], "summary": {...}}``."""
    t0, c0 = time.perf_counter(), time.process_time()
    records = []
    for cell in select(fast, only):
        rec = run_cell(cell, fast)
        records.append(rec)
        if progress:
            progress(rec)
    counts = {k: sum(r["outcome"] == k for r in records) for k in ("valid", "diagnosed")}
    counts["undetected"] = sum(r["outcome"] == "undetected" for r in records)
    return {
        "fast": fast,
        "cells": records,
        "summary": {
            **counts,
            "cells": len(records),
            "wall_time_s": time.perf_counter() - t0,
            "cpu_time_s": time.process_time() - c0,
        },
        "tolerances": {"energy": TOL_ENERGY, "peak": TOL_PEAK, "history": TOL_HISTORY},
    }


GROUPS = {
    "cfl": "Explicit SSP-RK3 (4 stages) at CFL numbers, Line 2 alone (P = 4, N = 10)",
    "implicit": "Implicit integrators at fixed Δt, Line 2 alone (P = 4, N = 10)",
    "degree": "Degree P at about 50 nodes, Line 2 alone, SSP-RK3 at CFL 0.5",
    "stiffness": "Linear law EA, Line 2 geometry (P = 2, N = 5), SSP-RK3 at CFL 0.5",
    "snap": "Slack–snap, SSP-RK3 at CFL 0.5",
    "long": "Long runs without damping or drag (flux dissipation only)",
    "pretension": "Pretension near zero, fairlead circle a = 0.5 m, T_p = 5 s",
    "bound": "The computed CFL bound against runs just below and just above it",
}


SCHEMES = {
    "ssp/rks3, 4 stages (default)": ("ssp", (("ts_ssp_type", "rks3"), ("ts_ssp_nstages", "4"))),
    "ssp/rks3, 9 stages": ("ssp", (("ts_ssp_type", "rks3"), ("ts_ssp_nstages", "9"))),
    "ssp/rks2, 5 stages": ("ssp", (("ts_ssp_type", "rks2"), ("ts_ssp_nstages", "5"))),
    "rk/3bs": ("rk", (("ts_rk_type", "3bs"),)),
    "rk/4": ("rk", (("ts_rk_type", "4"),)),
    "rk/5dp": ("rk", (("ts_rk_type", "5dp"),)),
    "euler": ("euler", ()),
}
"""Explicit PETSc schemes of the bound table."""


def bounds_markdown(degrees=range(1, 9)) -> str:
    """Table of the computed CFL bounds and stability intervals of the explicit schemes."""
    from fem_mooring.stability import Scheme, axis_intervals, cfl_bound

    out = [
        "| scheme | " + " | ".join(f"P = {p}" for p in degrees) + " | real interval | "
        "imaginary interval |",
        "|---|" + "---|" * (len(list(degrees)) + 2),
    ]
    for label, (ts_type, opts) in SCHEMES.items():
        sch = Scheme(ts_type, opts)
        r_real, r_imag = axis_intervals(sch)
        cells = " | ".join(f"{cfl_bound(sch, p):.3g}" for p in degrees)
        out.append(f"| {label} | {cells} | {r_real:.3g} | {r_imag:.3g} |")
    return "\n".join(out)


def _fmt(v, f: str, scale: float = 1.0) -> str:
    if v is None:
        return "–"
    return format(v * scale, f) if math.isfinite(v) else "non-finite"


def markdown(result: dict) -> str:
    """The matrix as Markdown tables, one per group, after the table of bounds."""
    out = [
        "**Linear stability bounds: largest CFL number λ Δt (2P + 1)/h, and the intervals "
        "of Δt × (damping rate) and Δt × (frequency) on the axes**\n",
        bounds_markdown(),
        "",
    ]
    cells = result["cells"]
    for g, title in GROUPS.items():
        rows = [r for r in cells if r["group"] == g]
        if not rows:
            continue
        out.append(f"**{title}**\n")
        out.append(
            "| cell | integrator | t_end [s] | outcome | energy growth / drift | "
            "peak T [kN] | Δ peak vs Δt/2 | Δ history | wall [s] | diagnosis / failed check |"
        )
        out.append("|---|---|---|---|---|---|---|---|---|---|")
        for r in rows:
            en = (
                "–"
                if r["energy_growth"] is None
                else f"{_fmt(r['energy_growth'], '.1e')} / {_fmt(r['energy_drift'], '.1e')}"
            )
            note = r["message"] or "; ".join(r["checks"])
            note = note.replace("|", "\\|")
            out.append(
                f"| {r['label']} | {r['integrator']} | {r['t_end']:g} | {r['outcome']} | {en} | "
                f"{_fmt(r['peak_tension'], '.4g', 1e-3)} | "
                f"{_fmt(r['reference_peak_difference'], '.1e')} | "
                f"{_fmt(r['reference_history_difference'], '.1e')} | "
                f"{r['wall_time_s']:.1f} | {note} |"
            )
        out.append("")
    s = result["summary"]
    out.append(
        f"{s['cells']} cells: {s['valid']} valid, {s['diagnosed']} diagnosed failures, "
        f"{s['undetected']} undetected failures; wall time {s['wall_time_s']:.0f} s "
        f"(CPU time of the process {s['cpu_time_s']:.0f} s)."
    )
    return "\n".join(out)


def show(rec: dict) -> None:
    """One progress line per cell."""
    note = rec["message"] or "; ".join(rec["checks"])
    print(
        f"  [{rec['outcome']:>10s}] {rec['group']}: {rec['label']} ({rec['integrator']}) "
        f"peak {_fmt(rec['peak_tension'], '.4g', 1e-3)} kN, {rec['wall_time_s']:.1f} s"
        + (f" — {note[:300]}" if note else ""),
        flush=True,
    )


__all__ = ["TOL_ENERGY", "TOL_HISTORY", "TOL_PEAK", "classify", "markdown", "run_matrix"]
