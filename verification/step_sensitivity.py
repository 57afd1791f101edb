"""Why the guards: runs past a snap at two or three step sizes, with the guards off.

    python -m verification.step_sensitivity --json results/step_sensitivity.json

Each experiment runs one scene of the stability matrix (``verification/extremes_cells``)
with the unresolved-front guard off (and the energy guard on or off as stated), at CFL
numbers 0.5 and 0.25 (and 0.125), and reports the largest difference of the end-tension
histories between successive step sizes, before and after given times, with the energy
growth and the peak tension of each run (``docs/stability.md`` §1 and §3).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

OUTPUT_DT = 0.01  # [s]


def _drop(rule: int | None):
    from verification.extremes_cells import EA_ROPE, single_line

    disc = {"limiter": "viscosity"}
    if rule is not None:
        disc["quadrature_degree"] = rule
    return single_line(
        length=100.0,
        start=[0.0, 0.0, -86.0],
        end={"type": "fixed", "position": [80.0, 0.0, -86.0]},
        law={"law": "linear", "EA": EA_ROPE},
        terms=["gravity", "added_mass", "drag", "seabed"],
        elements=10,
        degree=2,
        statics=False,
        discretisation=disc,
    )


def experiments() -> dict:
    """name -> (scene builder, t_end [s], CFL numbers, checkpoints [s], energy guard)."""
    from verification.extremes_cells import all_cells, leg

    by_label = {c.label: c for c in all_cells()}
    unstretched = by_label["exactly unstretched, with gravity"]
    return {
        "leg D0, T_p = 4 s, a = 1 m": (leg(1.0), 16.0, (0.5, 0.25), (10, 12, 14, 16), True),
        "line at its unstretched length, gravity": (
            unstretched.scene,
            8.5,
            (0.5, 0.25, 0.125),
            (7.0, 8.5),
            True,
        ),
        "dropped slack line, viscosity, volume rule 2P + 2": (
            _drop(6),
            20.0,
            (0.5, 0.25),
            (7.0, 20.0),
            False,
        ),
        "dropped slack line, viscosity, nodal rule 2P + 1": (
            _drop(None),
            20.0,
            (0.5, 0.25),
            (7.0, 20.0),
            False,
        ),
    }


def run(scene, t_end: float, cfl: float, energy_guard: bool) -> dict:
    """One run with the front guard off; end tensions at every output."""
    from fem_mooring import energy as energy_mod
    from fem_mooring.timestepping import Integrator
    from verification.extremes import Trace, _build
    from verification.extremes_cells import Cell, straight_slack

    initial = None if scene(t_end).statics else straight_slack
    cell = Cell("x", "x", scene, t_end, initial=initial, output_dt=OUTPUT_DT)
    sc, dyn, x0 = _build(cell, t_end)
    integ = Integrator(dyn, cfl=cfl, energy_guard=energy_guard, resolution_guard=False)
    balance = energy_mod.EnergyBalance(dyn, 0.0, x0)

    def monitor(ts, step, t, X):
        if step > 0:
            balance.step(t, X.getArray(readonly=True))

    integ.ts.setMonitor(monitor)
    trace = Trace(dyn)
    failure = None
    try:
        integ.run(x0, 0.0, np.arange(OUTPUT_DT, t_end + 1e-9, OUTPUT_DT), trace)
    except Exception as exc:  # noqa: BLE001 - a failure is a result here
        failure = f"{type(exc).__name__}: {exc}"
    return {
        "cfl": cfl,
        "times": trace.times,
        "ends": np.asarray(trace.ends),
        "peak": trace.peak,
        "energy_growth": balance.relative_growth,
        "failure": failure,
    }


def compare(a: dict, b: dict, checkpoints) -> dict:
    """Largest end-tension difference [N] up to each checkpoint time, and over b's peak."""
    n = min(len(a["times"]), len(b["times"]))
    d = np.max(np.abs(a["ends"][:n] - b["ends"][:n]), axis=1)
    t = np.asarray(b["times"][:n])
    out = {}
    for c in checkpoints:
        sel = t <= c + 1e-9
        m = float(d[sel].max(initial=0.0))
        out[f"{c:g}"] = {"difference_N": m, "relative_to_peak": m / b["peak"]}
    return out


def main(argv: list[str] | None = None) -> int:
    """Run every experiment; print and write the results."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--json", type=Path, default=None)
    p.add_argument("--only", default="")
    args = p.parse_args(argv)
    import logging

    logging.getLogger().setLevel(logging.WARNING)
    results = {}
    for name, (scene, t_end, cfls, checks, eguard) in experiments().items():
        if args.only and args.only not in name:
            continue
        runs = [run(scene, t_end, c, eguard) for c in cfls]
        rec = {
            "runs": [{k: r[k] for k in ("cfl", "peak", "energy_growth", "failure")} for r in runs],
            "differences": {
                f"CFL {a['cfl']:g} vs {b['cfl']:g}": compare(a, b, checks)
                for a, b in zip(runs, runs[1:])
            },
        }
        results[name] = rec
        print(name)
        for r in rec["runs"]:
            print(
                f"  CFL {r['cfl']:g}: peak {r['peak'] / 1e3:.4g} kN, energy growth "
                f"{r['energy_growth']:.2e}" + (f", {r['failure']}" if r["failure"] else "")
            )
        for pair, d in rec["differences"].items():
            cells = ", ".join(
                f"t ≤ {c} s: {v['difference_N'] / 1e3:.3g} kN ({v['relative_to_peak']:.1e})"
                for c, v in d.items()
            )
            print(f"  {pair}: {cells}", flush=True)
        if args.json:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
