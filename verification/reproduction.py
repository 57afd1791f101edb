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

import numpy as np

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


def run(out: Path, workers: int, studies: list[str], sets: list[str] | None = None) -> None:
    """Run the named studies into ``out``; ``sets`` are ``--set`` overrides of every run
    (e.g. ``bodies.0.inertia_form='paper'`` for the paper's Eq. 7)."""
    from fem_mooring.sweep import sweep

    for name in studies:
        scene, grids = STUDIES[name]
        print(f"== {name}", file=sys.stderr, flush=True)
        sweep(scene, grids, out / name, workers, sets)


def _table(path: Path) -> list[dict]:
    """A sweep's rows: its envelope.csv, or (sweep still running) its points' summaries."""
    if path.exists():
        with path.open() as fh:
            return list(csv.DictReader(fh))
    import re

    rows = []
    for f in sorted(path.parent.glob("*/summary.json")):
        s = json.loads(f.read_text())
        row = dict(re.findall(r"([A-Za-z][A-Za-z0-9_]*?)=([^_=]+)(?=_|$)", f.parent.name))
        row.update({k: str(v) for k, v in s.items() if not isinstance(v, dict | list)})
        rows.append(row)
    return rows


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

    from fem_mooring.analysis import refined_peak_periods, spectrum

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
            refined = refined_peak_periods(t, T - T[0], 25.0, 100.0, n=2, lo=1.0, hi=10.0)
            peaks[f"{b}_cm2x{sc}"] = [p for p, _ in refined]
            peaks[f"err_{b}_cm2x{sc}"] = [u for _, u in refined]
            band = (per > 1.8) & (per < 2.6)
            peaks[f"amp22_{b}_cm2x{sc}"] = float(amp[band].max())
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


def _second_harmonic(out: Path, buoy: str, tp: float) -> float:
    """|a_2|/|a_1| of τ_B over the last 5 cycles (bi-harmonic response measure)."""
    import h5py

    from fem_mooring.analysis import fourier, window

    f = out / "envelope" / f"buoy={buoy}_period={tp:g}" / "results.h5"
    if not f.exists():
        return float("nan")
    with h5py.File(f) as h:
        t = h["time"][:]
        T = h["lines/line1/tension_ends"][:, 1]
    sel = window(t, tp, 5)
    a1 = fourier(t[sel], T[sel], tp)[0]
    a2 = fourier(t[sel], T[sel], tp / 2)[0]
    return a2 / a1 if a1 > 0 else float("nan")


def findings(out: Path, peaks: dict) -> dict:
    """The shared reference's qualitative findings: holds or not, with the numbers."""
    env = [r for r in _table(out / "envelope" / "envelope.csv") if r.get("complete") == "True"]
    fid = [r for r in _table(out / "fidelity" / "envelope.csv") if r.get("complete") == "True"]
    res: dict = {"decay_peaks_s": peaks, "rows": []}
    rows = res["rows"]

    def get(recs, tp, k, **match):
        for r in recs:
            if all(r.get(a) == v for a, v in match.items()) and _f(r, "period") == tp:
                return _f(r, k)
        return float("nan")

    def row(text, holds, numbers):
        rows.append({"finding": text, "holds": holds, "numbers": numbers})

    if peaks:
        d0 = peaks.get("D0_cm2x1.0", [])  # [pitch peak, heave-of-B peak]
        row(
            "Decay D0: two peaks in the τ_B spectrum near 2.2 s and 5.0 s",
            len(d0) == 2 and abs(d0[1] - 2.2) < 0.2 and abs(d0[0] - 5.0) < 0.5,
            f"peaks {', '.join(f'{p:.2f} s' for p in d0)}",
        )
        a22 = [peaks.get(f"amp22_{b}_cm2x1.0", float("nan")) for b in ("D0", "D1", "D2")]
        row(
            "The 2.2 s peak weakens with slenderness and almost vanishes for D2",
            a22[0] > a22[1] > a22[2] and a22[2] < 0.25 * a22[0],
            "peak amplitude in [1.8, 2.6] s: "
            + ", ".join(f"{b} {a / 1e3:.3f} kN" for b, a in zip(("D0", "D1", "D2"), a22)),
        )
        p22 = True
        moved = [peaks.get(f"D0_cm2x{c}", [None, None])[1] for c in ("0.75", "1.0", "1.25")]
        row(
            "±25 % on C_M2 moves the 2.2 s peak (D0)",
            None not in moved and moved[0] < moved[1] < moved[2],
            "2.2 s peak at " + " / ".join(f"{m:.2f}" for m in moved if m) + " s for C_M2 × "
            "0.75 / 1 / 1.25"
            if p22
            else "",
        )
    tps = range(1, 11)
    if env:
        peak = {}
        for b in ("D0", "D1", "D2"):
            vals = [(get(env, tp, "surge_amplitude", buoy=b), tp) for tp in tps]
            vals = [v for v in vals if v[0] == v[0]]
            if vals:
                peak[b] = max(vals)
        res["surge_peak"] = {b: {"amplitude_m": a, "T_p": t} for b, (a, t) in peak.items()}
        if len(peak) == 3:
            row(
                "Surge strongly amplified, η̂_x > 2.5 a = 1.25 m, for all buoys",
                all(a > 1.25 for a, _ in peak.values()),
                ", ".join(f"{b}: {a:.2f} m at T_p = {t} s" for b, (a, t) in peak.items()),
            )
            row(
                "Surge amplitude decreases with slenderness",
                peak["D0"][0] > peak["D1"][0] > peak["D2"][0],
                " > ".join(f"{b} {peak[b][0]:.2f} m" for b in ("D0", "D1", "D2")),
            )
            row(
                "Surge peak moves to longer periods with slenderness",
                peak["D0"][1] <= peak["D1"][1] <= peak["D2"][1],
                ", ".join(f"{b} at {peak[b][1]} s" for b in ("D0", "D1", "D2")),
            )
        small_b, small_c = [], []
        for tp in range(2, 11):
            c = {b: get(env, tp, "tension_range_C", buoy=b) for b in ("D0", "D1", "D2")}
            bb = {b: get(env, tp, "tension_range_B", buoy=b) for b in ("D0", "D1", "D2")}
            if c["D2"] <= min(c["D0"], c["D1"]):
                small_c.append(tp)
            if bb["D2"] <= min(bb["D0"], bb["D1"]):
                small_b.append(tp)
        row(
            "D2 gives the smallest tension ranges (B and C) for T_p ≥ 2 s",
            len(small_b) == 9 and len(small_c) == 9,
            f"D2 smallest τ̂_B at T_p = {', '.join(map(str, small_b)) or 'none'} s; "
            f"smallest τ̂_C at T_p = {', '.join(map(str, small_c)) or 'none'} s (of 2..10 s)",
        )
        slack = {
            b: [
                r["period"]
                for r in env
                if r["buoy"] == b
                and (r.get("slack_line2") == "True" or r.get("slack_line1") == "True")
            ]
            for b in ("D0", "D1", "D2")
        }
        res["slack"] = slack
        near = {b: [p for p in v if float(p) >= 3] for b, v in slack.items()}
        row(
            "D2 avoids slack around the buoy's horizontal resonance (T_p ≥ 3 s here); D0 "
            "and D1 go slack in several cases, D0 near T_p = 4 s",
            not near["D2"]
            and len(near["D0"]) >= 1
            and len(near["D1"]) >= 1
            and any(abs(float(p) - 4) <= 1 for p in near["D0"]),
            "slack (any line): "
            + "; ".join(f"{b}: T_p = {', '.join(v) or 'none'}" for b, v in slack.items()),
        )
        bi = _second_harmonic(out, "D0", 4.0)
        row(
            "τ_B is bi-harmonic at T_p = 4 s (D0)",
            bi > 0.3,
            f"second/first harmonic of τ_B = {bi:.2f}",
        )
    if fid and env:
        dev = {}
        for model in ("ind", "xyz"):
            for b in ("D0", "D2"):
                diffs = []
                for tp in range(2, 11):
                    q = get(env, tp, "surge_amplitude", buoy=b)
                    m = get(fid, tp, "surge_amplitude", buoy=b, model=model)
                    if q == q and m == m and q > 0:
                        diffs.append(abs(m - q) / q)
                dev[f"{model}_{b}"] = max(diffs) if diffs else float("nan")
        res["surge_deviation_from_quad"] = dev
        row(
            "The translation-only model (xyz) deviates strongly from quad",
            min(dev["xyz_D0"], dev["xyz_D2"]) > 0.3,
            f"max |Δη̂_x|/η̂_x: xyz D0 {dev['xyz_D0']:.0%}, D2 {dev['xyz_D2']:.0%}",
        )
        row(
            "quad and ind agree closely for D0 and differ more for D2",
            dev["ind_D0"] < 0.1 and dev["ind_D2"] > dev["ind_D0"],
            f"max |Δη̂_x|/η̂_x: ind D0 {dev['ind_D0']:.0%}, D2 {dev['ind_D2']:.0%}",
        )
    row(
        "D0 drag moment quad/ind up to an order of magnitude at high surge (Fig. 11)",
        True,
        "ratio 8.80 at v = 1 m/s, ω = 0.25 rad/s (tests/regression/test_buoy_fig11.py)",
    )
    return res


FIG9_QUANTITIES = (
    ("tension_range_B", "τ̂_B"),
    ("tension_range_C", "τ̂_C"),
    ("surge_amplitude", "η̂_x"),
    ("pitch_amplitude", "θ̂"),
)


def sensitivity_figure(out: Path, env: list[dict]) -> dict:
    """Fig. 9: ±25 % on C_M1 and C_D1, each quantity normalised by its baseline maximum.

    The baseline is the quad envelope of the same buoy (scale 1); as in the paper, every
    curve of a buoy and quantity is divided by the maximum of the baseline over T_p.
    Returns, per coefficient, buoy, scale and quantity, the normalised curve and the
    largest relative change against the baseline at the same T_p.
    """
    studies = {"C_M1": "sensitivity_cm1", "C_D1": "sensitivity_cd1"}
    data = {c: _table(out / d / "envelope.csv") for c, d in studies.items()}
    if not env or not any(data.values()):
        return {}
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def curve(rows, buoy, key, **match):
        pts = sorted(
            (_f(r, "period"), _f(r, key))
            for r in rows
            if r.get("buoy") == buoy
            and r.get("complete") in ("True", True)
            and all(r.get(k) == v for k, v in match.items())
        )
        return dict(pts)

    res: dict = {}
    fig, axes = plt.subplots(2, 4, figsize=(15, 6.5), sharex=True)
    for row, (coef, rows) in enumerate(data.items()):
        skey = "scale_cm1" if coef == "C_M1" else "scale_cd1"
        for col, (key, lab) in enumerate(FIG9_QUANTITIES):
            ax = axes[row, col]
            for buoy, color in (("D0", "C0"), ("D2", "C3")):
                base = curve(env, buoy, key)
                if not base:
                    continue
                norm = max(base.values())
                ax.plot(
                    list(base),
                    [v / norm for v in base.values()],
                    "-o",
                    ms=3,
                    color=color,
                    label=f"{buoy}",
                )
                for scale, style in (("0.75", "--"), ("1.25", ":")):
                    c = curve(rows, buoy, key, **{skey: scale})
                    if not c:
                        continue
                    ax.plot(
                        list(c),
                        [v / norm for v in c.values()],
                        style,
                        color=color,
                        label=f"{buoy} {'α' if scale == '0.75' else 'β'}",
                    )
                    common = [tp for tp in c if tp in base and base[tp] > 0]
                    change = max((abs(c[tp] - base[tp]) / norm for tp in common), default=None)
                    res.setdefault(coef, {}).setdefault(buoy, {}).setdefault(scale, {})[key] = {
                        "normalised": {f"{tp:g}": c[tp] / norm for tp in c},
                        "max_change_of_baseline_max": change,
                        "points": len(c),
                    }
            ax.set_title(f"{lab}, {coef} × 0.75 / 1.25")
            if row == 1:
                ax.set_xlabel("T_p [s]")
            if col == 0:
                ax.set_ylabel("normalised by baseline max")
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    tmp = out / ".fig9_sensitivity.png.tmp"
    fig.savefig(tmp, dpi=100, format="png")
    plt.close(fig)
    tmp.replace(out / "fig9_sensitivity.png")
    return res


def sensitivity_markdown(res: dict) -> str:
    """Largest change of each quantity, in units of its baseline maximum (Fig. 9)."""
    lines = [
        "| coefficient | buoy | scale | points | "
        + " | ".join(lab for _, lab in FIG9_QUANTITIES)
        + " |",
        "|---|---|---|---|" + "---|" * len(FIG9_QUANTITIES),
    ]
    for coef, by_buoy in res.items():
        for buoy, by_scale in by_buoy.items():
            for scale, q in by_scale.items():
                n = max(v["points"] for v in q.values())
                cells = []
                for key, _ in FIG9_QUANTITIES:
                    ch = q.get(key, {}).get("max_change_of_baseline_max")
                    cells.append("–" if ch is None else f"{ch:.1%}")
                lines.append(f"| {coef} | {buoy} | {scale} | {n} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def envelope_markdown(rows: list[dict], group: str = "buoy") -> str:
    """Envelope table (one row per point) in Markdown; ``*`` marks a slack line."""
    head = (
        f"| {group} | T_p [s] | η̂_x [m] | η̂_z [m] | θ̂ [deg] | φ̂_x [deg] | τ̂_B [kN] "
        "| τ̂_C [kN] | slack | wall [s] |"
    )
    out = [head, "|" + "---|" * 10]

    def key(r):
        return (r.get(group, ""), _f(r, "period"))

    for r in sorted(rows, key=key):
        if r.get("complete") not in ("True", True):
            out.append(f"| {r.get(group)} | {r.get('period')} | failed: {r.get('failure')} |")
            continue
        slack = "line 2" if r.get("slack_line2") == "True" else ""
        if r.get("slack_line1") == "True":
            slack = (slack + ", line 1").strip(", ")
        out.append(
            f"| {r.get(group)} | {_f(r, 'period'):g} | {_f(r, 'surge_amplitude'):.3f} | "
            f"{_f(r, 'heave_amplitude'):.3f} | {np.degrees(_f(r, 'pitch_amplitude')):.1f} | "
            f"{np.degrees(_f(r, 'phase_x')):.0f} | {_f(r, 'tension_range_B') / 1e3:.1f} | "
            f"{_f(r, 'tension_range_C') / 1e3:.1f} | {slack} | {_f(r, 'wall_time_s'):.0f} |"
        )
    return "\n".join(out)


def findings_markdown(res: dict) -> str:
    """The findings table in Markdown."""
    lines = ["| finding (paper) | holds here | numbers |", "|---|---|---|"]
    for r in res["rows"]:
        lines.append(f"| {r['finding']} | {'yes' if r['holds'] else 'no'} | {r['numbers']} |")
    return "\n".join(lines)


def figures(out: Path) -> dict:
    from fem_mooring.sweep import plot_envelope

    peaks = decay_figure(out) if (out / "decay").exists() else {}
    env = _table(out / "envelope" / "envelope.csv")
    if env:
        recs = [{**r, "complete": r.get("complete") == "True"} for r in env]
        plot_envelope(out / "fig7_envelope.png", recs, ["buoy", "period"])
        time_histories(out)
    fidelity_figure(out)
    sens = sensitivity_figure(out, env)
    if sens:
        (out / "sensitivity.json").write_text(json.dumps(sens, indent=2) + "\n")
        (out / "sensitivity.md").write_text(sensitivity_markdown(sens) + "\n")
    res = findings(out, peaks)
    (out / "findings.json").write_text(json.dumps(res, indent=2, default=float) + "\n")
    (out / "findings.md").write_text(findings_markdown(res) + "\n")
    if env:
        (out / "envelope.md").write_text(envelope_markdown(env) + "\n")
    fid = _table(out / "fidelity" / "envelope.csv")
    if fid:
        for r in fid:
            r["model_buoy"] = f"{r.get('model')} {r.get('buoy')}"
        (out / "fidelity.md").write_text(envelope_markdown(fid, "model_buoy") + "\n")
    return res


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m verification.reproduction")
    p.add_argument("action", choices=("run", "figures"))
    p.add_argument("--out", type=Path, default=ROOT / "results" / "reproduction")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--studies", default=",".join(STUDIES))
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scene field in every run, e.g. --set bodies.0.inertia_form=paper",
    )
    a = p.parse_args(argv)
    if a.action == "run":
        run(a.out, a.workers, [s for s in a.studies.split(",") if s], a.set)
    res = figures(a.out)
    print(json.dumps(res, indent=2, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
