"""Paper Table 4 against the CFD iteration's converged state (docs/cfd.md, "Table 4").

The paper compares its Morison runs with its CFD-coupled run at a buoy's surge-peak period
by ε (Eq. 37, the phase-compensated relative difference) and Ψ (Eq. 38, the phase lag of
the cross-correlation) of η_x, θ, τ_B and τ_C. Here the reference is the leg of a
converged ``fem-mooring cfd iterate`` (its folder ``ITERATION``): the quad model with the
coefficients that the CFD loads on its own motion reproduce, which is the loosely coupled
periodic state of docs/cfd.md, not the paper's two-way coupling. Against it, leg runs at
the same period with:

- ``quad`` and ``ind`` with DNV's coefficients (Table 3, D^DNV);
- ``quad`` with the first iteration's coefficients (the inverse model on the CFD loads of
  the DNV leg's motion: one CFD run, no iteration; of the start's motion for a study begun
  with ``cfd iterate --start``, whose start is then a row of its own);
- ``ind`` with the ``ind`` inverse model on the last iteration's CFD loads (the same data
  as the converged coefficients, the other drag model);
- ``quad`` and ``ind`` with the paper's Table 3 coefficients (its CFD-identified means).

Command (the iteration's options for its period, cycles and pre-roll)::

    python -m verification.cfd_table4 results/cfd/iterate_D0_T7_up --buoy D0 --period 7 \\
        --cycles 3 --preroll 1 --leg-set lines.line2.end.period=7 --out results/cfd/table4_D0_T7

It writes every leg run under ``OUT/<row>/`` (a complete run is kept), ``table4.json`` and
``table4.md``; ε and Ψ over the last ``--compare-cycles`` periods (default 5).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

try:
    import fem_mooring  # noqa: F401
except ImportError:  # running from a source checkout without installation
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from verification.bestfit_study import QUANTITIES, TABLE3

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "cases" / "leg_D0_cyclic.toml"
KEYS = ("C_M1", "C_M2", "C_D1", "C_D2")


def last_cfd(iteration: Path) -> tuple[dict, int]:
    """The iteration's record (``iterations.json``) and its last iteration number; refuses
    one that has not converged."""
    path = Path(iteration) / "iterations.json"
    if not path.exists():
        raise SystemExit(f"error: no iterations.json in {iteration}")
    rec = json.loads(path.read_text())
    if not rec.get("converged"):
        raise SystemExit(f"error: {path}: the iteration has not converged")
    return rec, int(rec["iterations"])


def check_buoy(iteration: Path, k: int, buoy: str, leg_set: list[str]) -> None:
    """--buoy must be the buoy of the iteration's legs and of the scene with --leg-set (the
    runs compared must be of the buoy the reference is of)."""
    from fem_mooring.cfd import trajectory
    from fem_mooring.errors import SceneError
    from fem_mooring.scene import load

    name = load(SCENE, leg_set).bodies[0].buoy
    try:
        if name != buoy:
            raise SceneError(
                "--buoy",
                f"{buoy}, but the scene with --leg-set runs buoy {name!r}: add --leg-set "
                f"bodies.0.buoy='{buoy}'",
            )
        trajectory.check_buoy(Path(iteration) / f"it{k}" / "leg", buoy)
    except SceneError as exc:
        raise SystemExit(f"error: {exc}") from None


def ind_fit(iteration: Path, k: int, period: float, cycles: int, preroll: float) -> dict:
    """The ``ind`` inverse model on iteration k's CFD loads, with the window and the moment
    reference the iteration's ``quad`` fit used (``cfd iterate``)."""
    from fem_mooring.cfd import results, trajectory
    from fem_mooring.cfd.inverse import identify_cfd

    h5 = Path(iteration) / f"it{k}" / "leg" / "results.h5"
    traj = trajectory.from_results(h5, last_periods=(cycles, period))
    if preroll:
        traj = trajectory.upright(traj, preroll)
    end = float(traj.time[-1])
    window = (end - (cycles - 1) * period, end)
    loads = results.read_loads(Path(iteration) / f"it{k}" / "cfd")
    kw = {"start": traj.start, "window": window, "origin_time": traj.start + traj.preroll}
    return {m: identify_cfd(h5, loads, model=m, **kw) for m in ("quad", "ind")}


def rows(rec: dict, fits: dict, buoy: str) -> dict[str, tuple[str, dict]]:
    """Row name: (model, coefficients) of every leg run; ``reference`` first."""
    from fem_mooring.cfd.iterate import dnv

    coef = {m: {k: float(fits[m]["coefficients"][k]) for k in KEYS} for m in fits}
    first = {k: float(rec["rows"][0]["coefficients_out"][k]) for k in KEYS}
    table3 = {m: dict(zip(KEYS, TABLE3[buoy, m], strict=True)) for m in ("quad", "ind")}
    ref = dnv(buoy)
    start = rec["rows"][0].get("coefficients_in") or ref
    start = {k: float(start[k]) for k in KEYS}
    # a study begun with `cfd iterate --start`: its start is a row (its first fit is then
    # the CFD run on the start's motion, not on the DNV leg's)
    given = any(abs(start[k] - ref[k]) > 1e-12 * abs(ref[k]) for k in KEYS)
    return {
        "reference": ("quad", {k: float(rec["coefficients"][k]) for k in KEYS}),
        "quad DNV": ("quad", ref),
        "ind DNV": ("ind", ref),
        **({"quad, the iteration's start": ("quad", start)} if given else {}),
        "quad, first iteration": ("quad", first),
        "ind, inverse model on the last CFD loads": ("ind", coef["ind"]),
        "quad, paper Table 3": ("quad", table3["quad"]),
        "ind, paper Table 3": ("ind", table3["ind"]),
    }


def folder(name: str) -> str:
    """The run folder of a row: its name with ``_`` for the spaces, no punctuation."""
    return re.sub(r"[^A-Za-z0-9_.-]", "", name.replace(", ", "_").replace(" ", "_"))


def study(a) -> dict:
    """Run the legs and compare them with the reference."""
    from fem_mooring.cfd.iterate import run_leg, scale_sets
    from fem_mooring.comparison import compare
    from fem_mooring.timeseries import read

    rec, k = last_cfd(a.iteration)
    check_buoy(a.iteration, k, a.buoy, a.leg_set)
    fits = ind_fit(a.iteration, k, a.period, a.cycles, a.preroll)
    out = {"iteration": str(a.iteration), "period": a.period, "fits": fits, "rows": {}}
    recs = {}
    for name, (model, c) in rows(rec, fits, a.buoy).items():
        sets = [*a.leg_set, f"bodies.0.model={model!r}", *scale_sets(a.buoy, c)]
        h5 = run_leg(SCENE, a.out / folder(name), sets)
        recs[name] = read(h5, period=a.period)
        out["rows"][name] = {"model": model, "coefficients": c}
        if name != "reference":
            ref = recs["reference"]
            res = compare(
                ref.time, ref.signals, recs[name].time, recs[name].signals, QUANTITIES,
                a.period, a.compare_cycles,
            )  # fmt: skip
            out["rows"][name]["comparison"] = res
        print(_line(name, out["rows"][name]), flush=True)
    return out


def _line(name: str, row: dict) -> str:
    c = ", ".join(f"{row['coefficients'][k]:.3g}" for k in KEYS)
    if "comparison" not in row:
        return f"| {name} | {c} |" + " – |" * (2 * len(QUANTITIES) + 1)
    r = row["comparison"]
    cells = "".join(f" {r[q]['epsilon']:.3f} | {r[q]['psi_deg']:.1f} |" for q in QUANTITIES)
    return f"| {name} | {c} |{cells} {r['mean_epsilon']:.3f} |"


def markdown(res: dict) -> str:
    head = "| run | C_M1, C_M2, C_D1, C_D2 |" + "".join(
        f" ε({q}) | Ψ({q}) [deg] |" for q in QUANTITIES
    )
    lines = [head + " Ē |", "|---|---|" + "---|" * (2 * len(QUANTITIES) + 1)]
    lines += [_line(n, r) for n, r in res["rows"].items()]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("iteration", type=Path, help="a converged cfd iterate folder")
    ap.add_argument("--buoy", default="D0", choices=sorted({b for b, _ in TABLE3}))
    ap.add_argument("--period", type=float, required=True)
    ap.add_argument("--cycles", type=int, default=3, help="the iteration's --cycles")
    ap.add_argument("--preroll", type=float, default=0.0, help="the iteration's --preroll")
    ap.add_argument("--leg-set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--compare-cycles", type=int, default=5)
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    print(markdown({"rows": {}}).splitlines()[0], flush=True)
    res = study(a)
    (a.out / "table4.json").write_text(json.dumps(res, indent=1) + "\n")
    (a.out / "table4.md").write_text(markdown(res))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
