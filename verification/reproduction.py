"""Reproduce the paper's Sections 5–6 (Morison models) on the seed leg.

    python -m verification.reproduction run --workers 2 --out results/reproduction
    python -m verification.reproduction figures --out results/reproduction

``run`` executes the sweeps below (each resumable: rerun to continue a killed study);
``figures`` writes the figures and ``findings.json`` from whatever has completed.

| study | sweep | paper |
|---|---|---|
| decay | buoy D0, D1, D2 × C_M2 scale 0.75, 1, 1.25 (decay scene, 100 s) | Fig. 6 |
| envelope | buoy D0, D1, D2 × T_p = 1..10 s, quad | Fig. 7, Fig. 8 |
| fidelity | model ind, xyz × buoy D0, D2 × T_p = 2..10 s | Fig. 12 (Morison rows) |
| sensitivity | buoy D0, D2 × C_M1 or C_D1 scale 0.75, 1.25 × T_p = 1..10 s | Fig. 9 |
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CYCLIC = ROOT / "cases" / "leg_D0_cyclic.toml"
DECAY = ROOT / "cases" / "leg_D0_decay.toml"
PERIODS = ",".join(str(p) for p in range(1, 11))
PERIODS_FID = ",".join(str(p) for p in range(2, 11))

STUDIES = {
    "decay": (DECAY, ["bodies.0.buoy=D0,D1,D2", "bodies.0.scale_cm2=0.75,1.0,1.25"]),
    "envelope": (CYCLIC, ["bodies.0.buoy=D0,D1,D2", f"lines.line2.end.period={PERIODS}"]),
    "fidelity": (
        CYCLIC,
        ["bodies.0.model=ind,xyz", "bodies.0.buoy=D0,D2", f"lines.line2.end.period={PERIODS_FID}"],
    ),
    "sensitivity_cm1": (
        CYCLIC,
        [
            "bodies.0.buoy=D0,D2",
            "bodies.0.scale_cm1=0.75,1.25",
            f"lines.line2.end.period={PERIODS}",
        ],
    ),
    "sensitivity_cd1": (
        CYCLIC,
        [
            "bodies.0.buoy=D0,D2",
            "bodies.0.scale_cd1=0.75,1.25",
            f"lines.line2.end.period={PERIODS}",
        ],
    ),
}


def run(out: Path, workers: int, studies: list[str]) -> None:
    from fem_mooring.sweep import sweep

    for name in studies:
        scene, grids = STUDIES[name]
        print(f"== {name}", file=sys.stderr, flush=True)
        sweep(scene, grids, out / name, workers)


def _table(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with path.open() as fh:
        return list(csv.DictReader(fh))


def _f(r, k):
    try:
        return float(r[k])
    except (KeyError, TypeError, ValueError):
        return float("nan")


def decay_figure(out: Path) -> dict:
    """Spectra of τ_B for D0, D1, D2 with C_M2 × 0.75, 1, 1.25 (paper Fig. 6b–d)."""
    import h5py
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from fem_mooring.analysis import peak_periods, spectrum

    peaks = {}
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), sharey=True)
    for ax, b in zip(axes, ("D0", "D1", "D2"), strict=True):
        for sc in ("0.75", "1.0", "1.25"):
            f = out / "decay" / f"buoy={b}_scale_cm2={sc}" / "results.h5"
            if not f.exists():
                continue
            with h5py.File(f) as h:
                if not bool(h.attrs["complete"]):
                    continue
                t = h["time"][:]
                T = h["lines/line1/tension_ends"][:, 1]
            per, amp = spectrum(t, T - T[0], 25.0, 100.0)
            sel = (per > 1.0) & (per < 10.0)
            ax.plot(per[sel], amp[sel] / 1e3, label=f"C_M2 × {sc}")
            peaks[f"{b}_cm2x{sc}"] = peak_periods(per, amp, n=2, lo=1.0, hi=10.0)
        ax.set(title=f"{b}: spectrum of τ_B, t ∈ [25, 100] s", xlabel="period [s]")
        ax.legend(fontsize=8)
    axes[0].set_ylabel("amplitude [kN]")
    fig.tight_layout()
    fig.savefig(out / "fig6_decay_spectra.png", dpi=110)
    plt.close(fig)
    return peaks


def time_histories(out: Path) -> None:
    """τ_B and τ_C over the last cycles at T_p = 2, 4, 6 s for D0, D1, D2 (paper Fig. 8)."""
    import h5py
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 2, figsize=(11, 8))
    for row, tp in enumerate((2, 4, 6)):
        for b in ("D0", "D1", "D2"):
            f = out / "envelope" / f"buoy={b}_period={tp}" / "results.h5"
            if not f.exists():
                continue
            with h5py.File(f) as h:
                t = h["time"][:]
                tb = h["lines/line1/tension_ends"][:, 1]
                tc = h["lines/line2/tension_ends"][:, 1]
            sel = t >= t[-1] - 2 * tp
            axes[row, 0].plot(t[sel] - t[sel][0], (tb[sel] - tb[0]) / 1e3, label=b)
            axes[row, 1].plot(t[sel] - t[sel][0], (tc[sel] - tc[0]) / 1e3, label=b)
        axes[row, 0].set(ylabel=f"τ_B [kN], T_p = {tp} s")
        axes[row, 1].set(ylabel=f"τ_C [kN], T_p = {tp} s")
    for ax in axes.ravel():
        ax.legend(fontsize=7)
    axes[-1, 0].set_xlabel("t − t_0 [s] (last two cycles)")
    axes[-1, 1].set_xlabel("t − t_0 [s] (last two cycles)")
    fig.tight_layout()
    fig.savefig(out / "fig8_time_histories.png", dpi=110)
    plt.close(fig)


def fidelity_figure(out: Path) -> None:
    """quad / ind / xyz envelopes for D0 and D2 (paper Fig. 12, Morison rows)."""
    from fem_mooring.sweep import plot_envelope

    recs = []
    for r in _table(out / "envelope" / "envelope.csv"):
        if r.get("buoy") in ("D0", "D2") and _f(r, "period") >= 2:
            recs.append({**r, "model": "quad", "complete": r.get("complete") == "True"})
    for r in _table(out / "fidelity" / "envelope.csv"):
        recs.append({**r, "complete": r.get("complete") == "True"})
    if recs:
        plot_envelope(out / "fig12_fidelity.png", recs, ["model", "buoy", "period"])


def findings(out: Path, peaks: dict) -> dict:
    """The shared reference's qualitative findings with the measured numbers."""
    env = [r for r in _table(out / "envelope" / "envelope.csv") if r.get("complete") == "True"]
    res: dict = {"decay_peaks_s": peaks}

    def get(b, tp, k):
        for r in env:
            if r["buoy"] == b and _f(r, "period") == tp:
                return _f(r, k)
        return float("nan")

    surge_max = {
        b: max((get(b, tp, "surge_amplitude"), tp) for tp in range(1, 11))
        for b in ("D0", "D1", "D2")
    }
    res["surge_peak"] = {b: {"amplitude_m": v[0], "T_p": v[1]} for b, v in surge_max.items()}
    res["surge_amplified_all"] = all(v[0] > 2.5 * 0.5 for v in surge_max.values())
    res["slack_points"] = [
        f"{r['buoy']} T_p={r['period']}"
        for r in env
        if r.get("slack_line1") == "True" or r.get("slack_line2") == "True"
    ]
    ranges = {}
    for b in ("D0", "D1", "D2"):
        ranges[b] = [get(b, tp, "tension_range_C") for tp in range(2, 11)]
    res["D2_smallest_tau_C_for_Tp_ge_2"] = [
        bool(ranges["D2"][i] <= min(ranges["D0"][i], ranges["D1"][i])) for i in range(9)
    ]
    return res


def figures(out: Path) -> dict:
    from fem_mooring.sweep import plot_envelope

    peaks = decay_figure(out) if (out / "decay").exists() else {}
    env = _table(out / "envelope" / "envelope.csv")
    if env:
        recs = [{**r, "complete": r.get("complete") == "True"} for r in env]
        plot_envelope(out / "fig7_envelope.png", recs, ["buoy", "period"])
        time_histories(out)
    fidelity_figure(out)
    for name in ("sensitivity_cm1", "sensitivity_cd1"):
        rs = _table(out / name / "envelope.csv")
        if rs:
            recs = [{**r, "complete": r.get("complete") == "True"} for r in rs]
            key = "scale_cm1" if name.endswith("cm1") else "scale_cd1"
            plot_envelope(out / f"fig9_{name}.png", recs, ["buoy", key, "period"])
    res = findings(out, peaks)
    (out / "findings.json").write_text(json.dumps(res, indent=2, default=float) + "\n")
    return res


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m verification.reproduction")
    p.add_argument("action", choices=("run", "figures"))
    p.add_argument("--out", type=Path, default=ROOT / "results" / "reproduction")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--studies", default=",".join(STUDIES))
    a = p.parse_args(argv)
    if a.action == "run":
        run(a.out, a.workers, [s for s in a.studies.split(",") if s])
    res = figures(a.out)
    print(json.dumps(res, indent=2, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
