"""Runs with the paper's best-fit coefficients (Table 3) next to the DNV ones (paper §6.3).

The paper fits C = [C_M1, C_M2, C_D1, C_D2] to its CFD reference per period and reports
the mean over T_p = 4..10 s (Table 3); runs with those means are then compared with the
reference (Table 4, ε and Ψ of Eqs. 37–38 at D0 T_p = 5.5 s and D2 T_p = 7 s).  Without a
CFD reference here, this study runs the seed leg with Table 3's coefficients for D0 and D2,
models ``quad`` and ``ind``, over T_p = 2..10 s, and compares each best-fit run with the
DNV run of the same model at the Table 4 periods: how far the choice of coefficients
alone moves the response.

Commands::

    python -m verification.bestfit_study run --out results/bestfit --workers 2
    python -m verification.bestfit_study figures --out results/bestfit \\
        --dnv results/reproduction

``run`` writes one sweep per (buoy, model), ``bestfit_<buoy>_<model>/`` (T_p = 2..10 s,
and the Table 4 period), and the DNV runs at the Table 4 periods, ``table4_dnv/``
(resumable, as every sweep).  ``figures`` writes ``fig12_bestfit.png`` (the layout of
paper Fig. 12: the best-fit envelopes beside the DNV ones of the reproduction's
``envelope`` and ``fidelity`` studies; no CFD curves), ``bestfit.md`` (the best-fit
envelope), ``table4.md`` and ``table4.json``.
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

ROOT = Path(__file__).resolve().parents[1]
CYCLIC = ROOT / "cases" / "leg_D0_cyclic.toml"
#: Paper Table 3, the mean best-fit coefficients (C_M1, C_M2, C_D1, C_D2) [-].
TABLE3 = {
    ("D0", "quad"): (0.66, 0.57, 0.73, 6.50),
    ("D0", "ind"): (0.65, 0.57, 0.69, 6.50),
    ("D2", "quad"): (0.74, 0.19, 0.46, 7.67),
    ("D2", "ind"): (0.74, 0.19, 0.58, 7.67),
}
#: Paper Table 4's periods [s].
TABLE4_PERIOD = {"D0": 5.5, "D2": 7.0}
PERIODS = tuple(float(p) for p in range(2, 11))
QUANTITIES = ("eta_x", "theta", "tau_B", "tau_C")
SCALES = ("scale_cm1", "scale_cm2", "scale_cd1", "scale_cd2")


def scales(buoy: str, model: str) -> dict[str, float]:
    """Table 3's coefficients as scale factors of the buoy's DNV coefficients [-]."""
    from buoy.geometry import NAMED_BUOYS

    b = NAMED_BUOYS[buoy]
    dnv = (b.c_m1, b.c_m2, b.c_d1, b.c_d2)
    return {k: fit / ref for k, fit, ref in zip(SCALES, TABLE3[buoy, model], dnv, strict=True)}


def _periods(buoy: str) -> str:
    ps = sorted({*PERIODS, TABLE4_PERIOD[buoy]})
    return ",".join(f"{p:g}" for p in ps)


def run(out: Path, workers: int, sets: list[str] | None = None) -> None:
    """The best-fit sweeps and the DNV runs at the Table 4 periods into ``out``."""
    from fem_mooring.sweep import sweep

    base = list(sets or [])
    for (buoy, model), _ in TABLE3.items():
        fixed = [f"bodies.0.buoy={buoy!r}", f"bodies.0.model={model!r}"]
        fixed += [f"bodies.0.{k}={v!r}" for k, v in scales(buoy, model).items()]
        print(f"== bestfit {buoy} {model}", file=sys.stderr, flush=True)
        grids = [f"lines.line2.end.period={_periods(buoy)}"]
        sweep(CYCLIC, grids, out / f"bestfit_{buoy}_{model}", workers, base + fixed)
    for buoy, tp in TABLE4_PERIOD.items():
        print(f"== DNV {buoy} at T_p = {tp:g} s", file=sys.stderr, flush=True)
        grids = ["bodies.0.model=quad,ind", f"lines.line2.end.period={tp:g}"]
        sweep(CYCLIC, grids, out / "table4_dnv" / buoy, workers, base + [f"bodies.0.buoy={buoy!r}"])


def _rows(path: Path) -> list[dict]:
    import csv

    if not path.exists():
        return []
    with path.open() as fh:
        return list(csv.DictReader(fh))


def figure(out: Path, dnv: Path) -> None:
    """``fig12_bestfit.png``: DNV (envelope, fidelity) and best-fit envelopes, D0 and D2."""
    from fem_mooring.sweep import plot_envelope

    recs = []
    for r in _rows(dnv / "envelope" / "envelope.csv"):
        if r.get("buoy") in ("D0", "D2") and float(r["period"]) >= 2:
            recs.append({**r, "coefficients": "DNV", "model": "quad"})
    for r in _rows(dnv / "fidelity" / "envelope.csv"):
        if r.get("model") == "ind":
            recs.append({**r, "coefficients": "DNV"})
    for buoy, model in TABLE3:
        for r in _rows(out / f"bestfit_{buoy}_{model}" / "envelope.csv"):
            if float(r["period"]) in PERIODS:
                recs.append({**r, "coefficients": "Table 3", "buoy": buoy, "model": model})
    if recs:
        plot_envelope(out / "fig12_bestfit.png", recs, ["coefficients", "model", "buoy", "period"])


def envelope_table(out: Path) -> str:
    """The best-fit runs' envelope as Markdown (one row per run, the reproduction's
    layout)."""
    from verification.reproduction import envelope_markdown

    rows = []
    for buoy, model in TABLE3:
        for r in _rows(out / f"bestfit_{buoy}_{model}" / "envelope.csv"):
            rows.append({**r, "run": f"{model} {buoy}"})
    return envelope_markdown(rows, "run")


def table4(out: Path) -> list[dict]:
    """ε and Ψ (Eqs. 37–38) of each best-fit run against the DNV run of its model, over
    the last 5 cycles, at the Table 4 periods."""
    from fem_mooring.comparison import compare
    from fem_mooring.timeseries import read

    rows = []
    for (buoy, model), _ in TABLE3.items():
        tp = TABLE4_PERIOD[buoy]
        ref = out / "table4_dnv" / buoy / f"model={model}_period={tp:g}"
        fit = out / f"bestfit_{buoy}_{model}" / f"period={tp:g}"
        if not (ref / "results.h5").exists() or not (fit / "results.h5").exists():
            continue
        a, b = read(ref), read(fit)
        res = compare(a.time, a.signals, b.time, b.signals, QUANTITIES, tp, cycles=5)
        rows.append({"buoy": buoy, "model": model, "period": tp, **res})
    return rows


def table4_markdown(rows: list[dict]) -> str:
    head = " | ".join(f"ε {q} | Ψ {q} [deg]" for q in QUANTITIES)
    out = [
        f"| buoy | model | T_p [s] | {head} | Ē |",
        "|" + "---|" * (4 + 2 * len(QUANTITIES)),
    ]
    for r in rows:
        cells = " | ".join(f"{r[q]['epsilon']:.3f} | {r[q]['psi_deg']:.1f}" for q in QUANTITIES)
        out.append(
            f"| {r['buoy']} | {r['model']} | {r['period']:g} | {cells} | {r['mean_epsilon']:.3f} |"
        )
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m verification.bestfit_study")
    p.add_argument("action", choices=("run", "figures"))
    p.add_argument("--out", type=Path, default=ROOT / "results" / "bestfit")
    p.add_argument("--dnv", type=Path, default=ROOT / "results" / "reproduction")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    a = p.parse_args(argv)
    if a.action == "run":
        run(a.out, a.workers, a.set)
    figure(a.out, a.dnv)
    (a.out / "bestfit.md").write_text(envelope_table(a.out) + "\n")
    rows = table4(a.out)
    (a.out / "table4.json").write_text(json.dumps(rows, indent=2) + "\n")
    (a.out / "table4.md").write_text(table4_markdown(rows) + "\n")
    print(table4_markdown(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
