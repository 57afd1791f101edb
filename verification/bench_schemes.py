"""Implicit time schemes on the seed leg: error against a reference of the same scene vs CPU.

The scene is ``cases/leg_D0_cyclic.toml`` at P = 4 on 3 + 5 elements (the mesh of
``verification/bench_implicit.py``), 10 periods at T_p = 5 s and 4 s. Every configuration
(a TS type with its PETSc options, a fixed Δt, ``time.slack_ramp``) runs the whole scene;
its τ̂_B, τ̂_C, η̂_x and θ̂ are compared as :mod:`verification.bench_trade` compares them
(relative errors, their maximum) with a reference of the same scene: by default SSP-RK3 at
CFL 0.5 on the same mesh, whose step (≈ 1 ms) makes its time error negligible, so that the
errors are those of the time scheme; ``--fine`` adds bench_trade's reference (P = 4 on
10 + 20 elements), whose errors include the mesh's. Times are the stepping wall and CPU
time of one run (``--repeats``: the median of several); the Newton counts (iterations,
failed solves, rejected steps) come from ``summary.json``.

Usage::

    python -m verification.bench_schemes [--periods 5,4] [--repeats 1] [--fine]
        [--only LABEL,...] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
from pathlib import Path

try:
    import fem_mooring  # noqa: F401
except ImportError:  # running from a source checkout without installation
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from verification import bench_trade as bt

MESH = {"degree": 4, "n1": 3, "n2": 5}
REFERENCE = {**MESH, "ts": "ssp", "cfl": 0.5}
RAMP = "time.slack_ramp=1e-4"


def _adaptive(tol: float) -> list[str]:
    """Rosenbrock-W ``ra34pw2``, adaptive with rtol = atol = ``tol``, steps up to 0.1 s,
    a Jacobian kept for up to 20 steps, the outputs from the interpolant."""
    return [
        "time.petsc.ts_rosw_type='ra34pw2'",
        "time.petsc.ts_adapt_type='basic'",
        f"time.petsc.ts_rtol={tol}",
        f"time.petsc.ts_atol={tol}",
        "time.petsc.ts_adapt_dt_max=0.1",
        "time.jacobian_lag=20",
        "time.outputs='interpolate'",
    ]


#: label: (TS type, scene overrides besides the mesh and the step)
SCHEMES = {
    "bdf2": ("bdf", [RAMP]),
    "bdf3": ("bdf", [RAMP, "time.petsc.ts_bdf_order=3"]),
    "bdf4": ("bdf", [RAMP, "time.petsc.ts_bdf_order=4"]),
    "rosw-ra34pw2": ("rosw", ["time.petsc.ts_rosw_type='ra34pw2'"]),
    # a kept Jacobian (rebuilt where a node crosses between slack and taut): BDF2 with its
    # Newton aids, Rosenbrock-W as a W-method with an older Jacobian
    "bdf2-lag20": ("bdf", [RAMP, "time.jacobian_lag=20"]),
    "rosw-ra34pw2-lag5": ("rosw", ["time.petsc.ts_rosw_type='ra34pw2'", "time.jacobian_lag=5"]),
    "rosw-ra34pw2-lag20": ("rosw", ["time.petsc.ts_rosw_type='ra34pw2'", "time.jacobian_lag=20"]),
    "rosw-ra34pw2-lag100": (
        "rosw",
        ["time.petsc.ts_rosw_type='ra34pw2'", "time.jacobian_lag=100"],
    ),
    # adaptive (basic adaptor, rtol = atol, steps up to 0.1 s from 10 ms), a kept Jacobian:
    # the outputs landed on (steps capped by the 20 ms outputs) or interpolated, without
    # and with the step ladder of ratio 2 (docs/scenes.md "Output times from the
    # interpolant; the step ladder")
    "rosw-adapt1e-3-steps": ("rosw", [*_adaptive(1e-3), "time.outputs='steps'"]),
    "rosw-adapt1e-3-interp": ("rosw", _adaptive(1e-3)),
    "rosw-adapt1e-3-ladder2": ("rosw", [*_adaptive(1e-3), "time.step_ratio=2"]),
    "rosw-adapt1e-2-ladder2": ("rosw", [*_adaptive(1e-2), "time.step_ratio=2"]),
    "rosw-adapt3e-4-ladder2": ("rosw", [*_adaptive(3e-4), "time.step_ratio=2"]),
}
#: fixed steps [s] per scheme; the scene's output interval (20 ms) caps every step
STEPS = {
    "bdf2": (0.02, 0.01),
    "bdf3": (0.02, 0.01),
    "bdf4": (0.02,),
    "rosw-ra34pw2": (0.02, 0.01, 0.005),
    "bdf2-lag20": (0.02,),
    "rosw-ra34pw2-lag5": (0.01,),
    "rosw-ra34pw2-lag20": (0.01, 0.005),
    "rosw-ra34pw2-lag100": (0.01,),
    # the adaptive rows: the initial step
    "rosw-adapt1e-3-steps": (0.01,),
    "rosw-adapt1e-3-interp": (0.01,),
    "rosw-adapt1e-3-ladder2": (0.01,),
    "rosw-adapt1e-2-ladder2": (0.01,),
    "rosw-adapt3e-4-ladder2": (0.01,),
}


def run(cfg: dict, period: float, extra: list[str], repeats: int) -> dict:
    """One configuration: its summary quantities, times and Newton counts."""
    import logging

    from fem_mooring import scene as scene_mod
    from fem_mooring.errors import NumericalFailure
    from fem_mooring.runner import run_scene

    logging.getLogger().setLevel(logging.WARNING)
    walls, cpus, s = [], [], None
    for _ in range(repeats):
        sc = scene_mod.load(bt.SCENE, bt.overrides(cfg, period, extra))
        with tempfile.TemporaryDirectory(prefix="fem_mooring_schemes_") as tmp:
            try:
                s = run_scene(sc, Path(tmp), log=lambda *a: None)
            except NumericalFailure as exc:
                return {"failure": str(exc)}
        walls.append(s["stepping_time_s"])
        cpus.append(s["stepping_cpu_time_s"])
    out = {q: float(s[q]) for q in bt.QUANTITIES}
    out.update(
        wall_time_s=statistics.median(walls),
        cpu_time_s=statistics.median(cpus),
        steps=s["steps"],
        newton=s.get("newton"),
    )
    return out


def study(period: float, repeats: int, fine: bool, only: list[str] | None, log=print) -> dict:
    """The reference(s) and every scheme at every step of one period."""
    refs = {"same_mesh": run(REFERENCE, period, [], 1)}
    if fine:
        refs["fine"] = run(bt.REFERENCE, period, [], 1)
    for name, r in refs.items():
        if "failure" in r:
            raise RuntimeError(f"reference {name} failed: {r['failure']}")
        log(
            f"T_p = {period} s reference {name}: " + ", ".join(f"{r[q]:.6g}" for q in bt.QUANTITIES)
        )
    rows = []
    for label, (ts, extra) in SCHEMES.items():
        if only and label not in only:
            continue
        for dt in STEPS[label]:
            r = run({**MESH, "ts": ts, "dt": dt}, period, extra, repeats)
            r.update(scheme=label, dt=dt)
            if "failure" not in r:
                r["error"] = {k: bt.errors(r, ref) for k, ref in refs.items()}
            rows.append(r)
            log(f"  {label} dt {dt}: " + _cells(r, "same_mesh"))
    return {"period": period, "references": refs, "rows": rows}


def _cells(r: dict, ref: str) -> str:
    if "failure" in r:
        return "failed: " + r["failure"][:120]
    e, n = r["error"][ref], r.get("newton") or {}
    return (
        f"CPU {r['cpu_time_s']:.2f} s, wall {r['wall_time_s']:.2f} s, max error {e['max']:.3%}, "
        f"Newton {n.get('iterations', '-')} it / {n.get('failures', '-')} failed"
    )


def markdown(res: dict) -> str:
    refs = list(res["references"])
    head = (
        "| scheme | Δt [s] | steps | Newton it. | failed solves | CPU [s] | wall [s] | "
        + " | ".join(bt.LABELS[q] for q in bt.QUANTITIES)
        + " | max error | "
        + " | ".join(f"max error vs {k}" for k in refs[1:])
    )
    lines = [head.rstrip(" |") + " |", "|" + "---|" * (head.count("|") - 1)]
    for r in res["rows"]:
        if "failure" in r:
            lines.append(f"| {r['scheme']} | {r['dt']} | failed: {r['failure'][:100]} |")
            continue
        e, n = r["error"]["same_mesh"], r.get("newton") or {}
        cells = [r["scheme"], f"{r['dt']}", f"{r['steps']}", f"{n.get('iterations', '–')}"]
        cells += [f"{n.get('failures', '–')}", f"{r['cpu_time_s']:.1f}", f"{r['wall_time_s']:.1f}"]
        cells += [f"{e[q]:.3%}" for q in bt.QUANTITIES] + [f"{e['max']:.3%}"]
        cells += [f"{r['error'][k]['max']:.3%}" for k in refs[1:]]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--periods", default="5,4")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--fine", action="store_true", help="also bench_trade's P4 N10/20 reference")
    ap.add_argument("--only", default="", help="comma-separated scheme labels")
    ap.add_argument("--json", type=Path)
    a = ap.parse_args(argv)
    only = [s for s in a.only.split(",") if s] or None
    out = []
    for p in (float(x) for x in a.periods.split(",")):
        res = study(p, a.repeats, a.fine, only)
        out.append(res)
        print(f"\nT_p = {p:g} s\n" + markdown(res))
        if a.json:
            a.json.parent.mkdir(parents=True, exist_ok=True)
            a.json.write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
