"""Shock capturing on the snap of the seed leg: peak tensions under refinement.

    python -m verification.snap_study --json results/snap_study.json [--amplitude 5]

The leg with buoy D0, fairlead circle at T_p = 4 s of amplitude a (the circle of the paper
at a = 0.5 m does not go slack at T_p = 4 s, see ``docs/stability.md``), SSP-RK3 at CFL
0.5, P = 4, for ``T_END`` s (the two-period ramp and the first slack–snap cycles).  Each
run is at (N_1, N_2) = k (5, 10) elements for k in :data:`LEVELS`, without and with
``limiter = "viscosity"``; the finest unlimited run is the reference.  The unlimited runs
have the unresolved-front guard off (it would stop them: measuring them is the point);
the energy guard stays on.  Reported per run: the peak tension at B (end of Line 1), at C
(the fairlead, end of Line 2) and at any node, the energy balance, the wall time.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

LEVELS = (1, 2, 4)
"""Refinement factors k of (N_1, N_2) = k (5, 10); the finest unlimited run is the reference."""
T_END = 11.0  # [s]
OUTPUT_DT = 0.01  # [s] tension sampling


def run(amplitude: float, level: int, limiter: bool, t_end: float = T_END) -> dict:
    """One leg run; returns its peaks [N], energy balance and cost."""
    from verification.extremes import Trace, _build
    from verification.extremes_cells import Cell, leg

    sets = [f"lines.line1.elements={5 * level}", f"lines.line2.elements={10 * level}"]
    if limiter:
        sets.append('discretisation.limiter="viscosity"')
    cell = Cell("snap", "study", leg(amplitude, sets), t_end, output_dt=OUTPUT_DT)
    from fem_mooring.timestepping import Integrator

    t0, c0 = time.perf_counter(), time.process_time()
    sc, dyn, x0 = _build(cell, t_end)
    integ = Integrator(dyn, cfl=0.5, resolution_guard=False)
    trace = Trace(dyn)
    failure = None
    try:
        integ.run(x0, 0.0, np.arange(OUTPUT_DT, t_end + 1e-9, OUTPUT_DT), trace)
    except Exception as exc:  # noqa: BLE001 - a failed run is a result of the study
        failure = f"{type(exc).__name__}: {exc}"
    ends = np.asarray(trace.ends)  # (n_t, 4): line1 start, line1 end (B), line2 start, C
    b = integ.balance
    return {
        "amplitude": amplitude,
        "level": level,
        "elements": [5 * level, 10 * level],
        "limiter": "viscosity" if limiter else "none",
        "peak_B": float(ends[:, 1].max()),
        "peak_C": float(ends[:, 3].max()),
        "peak_any": trace.peak,
        "min_tension": trace.t_min,
        "energy_growth": None if b is None else b.relative_growth,
        "energy_drift": None if b is None else b.drift,
        "steps": integ.steps,
        "failure": failure,
        "t_end": t_end,
        "wall_time_s": time.perf_counter() - t0,
        "cpu_time_s": time.process_time() - c0,
    }


def add_errors(records: list[dict]) -> list[dict]:
    """Relative errors of the peaks against the finest unlimited run."""
    ref = max((r for r in records if r["limiter"] == "none"), key=lambda r: r["level"])
    for r in records:
        for k in ("peak_B", "peak_C", "peak_any"):
            r[f"error_{k}"] = abs(r[k] - ref[k]) / ref[k]
    return records


def markdown(records: list[dict]) -> str:
    """The study as a Markdown table."""
    ref = max((r for r in records if r["limiter"] == "none"), key=lambda r: r["level"])
    out = [
        f"Leg D0, T_p = 4 s, a = {ref['amplitude']:g} m, P = 4, SSP-RK3 at CFL 0.5, "
        f"t = 0..{ref['t_end']:g} s; reference: unlimited, (N_1, N_2) = "
        f"({ref['elements'][0]}, {ref['elements'][1]}).\n",
        "| limiter | (N_1, N_2) | peak T_B [kN] (error) | peak T_C [kN] (error) | "
        "peak T any node [kN] (error) | energy growth / drift | wall [s] |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in sorted(records, key=lambda r: (r["limiter"], r["level"])):
        cells = [
            f"{r[k] / 1e3:.4g} ({100 * r['error_' + k]:.1f} %)"
            for k in ("peak_B", "peak_C", "peak_any")
        ]
        en = (
            "–"
            if r["energy_growth"] is None
            else f"{r['energy_growth']:.1e} / {r['energy_drift']:.1e}"
        )
        fail = f" — {r['failure']}" if r["failure"] else ""
        out.append(
            f"| {r['limiter']} | ({r['elements'][0]}, {r['elements'][1]}) | "
            + " | ".join(cells)
            + f" | {en} | {r['wall_time_s']:.0f}{fail} |"
        )
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    """Command line: run the study, print and write the table."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--amplitude", type=float, default=5.0, help="fairlead amplitude a [m]")
    p.add_argument("--levels", default=",".join(str(k) for k in LEVELS))
    p.add_argument("--json", type=Path, default=None)
    p.add_argument(
        "--limiters", default="none,viscosity", help="which runs per level: none, viscosity"
    )
    p.add_argument(
        "--append",
        action="store_true",
        help="add to the runs already in --json (same amplitude), replacing equal ones",
    )
    args = p.parse_args(argv)
    import logging

    logging.getLogger().setLevel(logging.WARNING)
    levels = [int(v) for v in args.levels.split(",")]
    which = [v.strip() for v in args.limiters.split(",") if v.strip()]
    bad = set(which) - {"none", "viscosity"}
    if bad:
        p.error(f"--limiters: {sorted(bad)} not allowed; allowed: none, viscosity")
    records = []
    if args.append and args.json and args.json.exists():
        records = [r for r in json.loads(args.json.read_text()) if r["amplitude"] == args.amplitude]
    for k in levels:
        for lim in (name == "viscosity" for name in which):
            lname = "viscosity" if lim else "none"
            records = [r for r in records if (r["level"], r["limiter"]) != (k, lname)]
            r = run(args.amplitude, k, lim)
            print(
                f"  {r['limiter']:9s} k={k}: B {r['peak_B'] / 1e3:.4g} kN, "
                f"C {r['peak_C'] / 1e3:.4g} kN, any {r['peak_any'] / 1e3:.4g} kN, "
                f"{r['wall_time_s']:.0f} s" + (f" — {r['failure']}" if r["failure"] else ""),
                flush=True,
            )
            records.append(r)
            if args.json:
                args.json.parent.mkdir(parents=True, exist_ok=True)
                args.json.write_text(json.dumps(records, indent=2))
    add_errors(records)
    if args.json:
        args.json.write_text(json.dumps(records, indent=2))
    print(markdown(records))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
