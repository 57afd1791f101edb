"""The error of the adaptive Rosenbrock-W configuration of :mod:`verification.bench_trade`
against the tolerance: P = 4 on ``--n1`` + ``--n2`` elements, ``ra34pw2`` with PETSc's
``basic`` adaptor at rtol = atol = tol, the step ladder and the interpolated outputs (the
study's ``adapt`` rows), one run per tolerance; ``--no-slack-refresh`` keeps the Jacobian
through the slack–taut crossings (``time.slack_refresh = false``, the study's rows that say
so).

The errors are against the reference of a ``bench trade`` JSON (``--reference``, its
converged run at that period), so a tolerance is judged by the study's own yardstick.
This is how ``make demo``'s tolerance is chosen: the largest error of the four summary
quantities is not monotone in the tolerance (where the adaptive steps fall moves the snap
peaks), so a tolerance is taken from inside a band of tolerances that all meet the level.

Usage: ``python -m verification.tolerance_sweep --period 5 --tols 3e-3,2e-3,1.5e-3,1e-3
[--n1 2 --n2 4] [--no-slack-refresh] [--reference results/trade5/bench_trade.json] [--json PATH]``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

try:
    import fem_mooring  # noqa: F401
except ImportError:  # running from a source checkout without installation
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from verification import bench_trade as bt


def sweep(
    period: float, tols: list[float], n1: int, n2: int, ref: dict, slack_refresh: bool = True
) -> list[dict]:
    """One run per tolerance: its steps, CPU time and errors (or its failure)."""
    rows = []
    for tol in tols:
        cfg = {"degree": 4, "n1": n1, "n2": n2, "ts": "rosw", "dt": 0.01, "lag": 20}
        cfg["adapt"] = tol
        if not slack_refresh:
            cfg["slack"] = False
        r = bt.run_ours(cfg, period, 1)
        row = {"tol": tol, "label": bt.label(cfg)}
        if "failure" in r:
            row["failure"] = r["failure"]
        else:
            row.update(steps=r["steps"], cpu_time_s=r["cpu_time_s"], errors=bt.errors(r, ref))
        rows.append(row)
        print(_line(row), flush=True)
    return rows


def _line(row: dict) -> str:
    if "failure" in row:
        return f"| {row['tol']:g} | failed: {row['failure'][:120]} | | | |"
    e = row["errors"]
    each = ", ".join(f"{100 * e[q]:.3f}" for q in bt.QUANTITIES)
    return (
        f"| {row['tol']:g} | {row['steps']} | {row['cpu_time_s']:.2f} | "
        f"{100 * e['max']:.3f} % | {each} |"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--period", type=float, default=5.0)
    ap.add_argument("--tols", default="3e-3,2e-3,1.5e-3,1e-3")
    ap.add_argument("--n1", type=int, default=2)
    ap.add_argument("--n2", type=int, default=4)
    ap.add_argument("--no-slack-refresh", action="store_true")
    ap.add_argument("--reference", type=Path, help="a bench trade JSON of this period")
    ap.add_argument("--json", type=Path)
    a = ap.parse_args(argv)
    path = a.reference or Path(f"results/trade{a.period:g}/bench_trade.json")
    if not path.exists():
        print(f"error: no bench trade results at {path} (--reference)", file=sys.stderr)
        return 2
    rows = [r for r in json.loads(path.read_text())["results"] if r["period"] == a.period]
    if not rows:
        print(f"error: {path} has no results at T_p = {a.period:g} s", file=sys.stderr)
        return 2
    try:
        tols = [float(t) for t in a.tols.split(",")]
    except ValueError:
        print(f"error: --tols must be numbers separated by commas; got {a.tols!r}", file=sys.stderr)
        return 2
    print("| tol | steps | CPU [s] | max error | τ̂_B, τ̂_C, η̂_x, θ̂ [%] |\n|---|---|---|---|---|")
    out = sweep(a.period, tols, a.n1, a.n2, rows[0]["reference"], not a.no_slack_refresh)
    if a.json:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps({"period": a.period, "rows": out}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
