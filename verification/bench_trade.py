"""Work–precision of the seed leg: fem_mooring configurations and MoorDyn side by side.

The scene is ``cases/leg_D0_cyclic.toml`` (buoy D0, quadrature drag, fairlead circle
a = 0.5 m, 10 periods) at T_p = 5 s and 4 s.  For every configuration (P, elements per
line, integrator, CFL or Δt) the run's τ̂_B, τ̂_C, η̂_x and θ̂ are compared with the
project's own finest run (the *reference*), and the stepping wall time (and, next to it,
the CPU time) is the median of ``--repeats`` runs made in the same invocation (one core).
The statics and the form compilation are excluded from the time of both codes (MoorDyn:
its initial-condition solve).

MoorDyn v2 (optional extra, :mod:`verification.peer_moordyn`) runs the same scene with
5–80 segments per line and dtM up to its stability limit; its errors are measured twice:
against fem_mooring's reference (this includes the difference between the two models —
the model-difference floor) and against MoorDyn's own finest run (its self-convergence).

Usage::

    fem-mooring bench trade [--periods 5,4] [--repeats 3] [--quick] [--json PATH]

Writes the JSON table and ``trade_T<p>.png`` (log–log error against wall time, one curve
per code and integrator family) next to it.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import statistics
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "cases" / "leg_D0_cyclic.toml"
QUANTITIES = ("tension_range_B", "tension_range_C", "surge_amplitude", "pitch_amplitude")
LABELS = {
    "tension_range_B": "τ̂_B",
    "tension_range_C": "τ̂_C",
    "surge_amplitude": "η̂_x",
    "pitch_amplitude": "θ̂",
}

#: The reference: the paper's P = 4 on twice its elements (docs/performance.md says why
#: not P = 6: at P = 6 the slack–snap ranges move by about 20 % away from every P ≤ 4 run).
REFERENCE = {"degree": 4, "n1": 10, "n2": 20, "ts": "ssp", "cfl": 0.5}
#: Its self-convergence check: the same P on 8 + 16 elements.
REFERENCE_CHECK = {"degree": 4, "n1": 8, "n2": 16, "ts": "ssp", "cfl": 0.5}

#: the fields of the rows without the slack refresh (below)
_KEPT = {"degree": 4, "ts": "rosw", "dt": 0.01, "slack": False}

CONFIGS = [
    {"degree": 2, "n1": 3, "n2": 5, "ts": "ssp", "cfl": 0.5},
    {"degree": 4, "n1": 3, "n2": 5, "ts": "ssp", "cfl": 0.5},
    {"degree": 4, "n1": 5, "n2": 10, "ts": "ssp", "cfl": 0.5},
    {"degree": 2, "n1": 3, "n2": 5, "ts": "bdf", "dt": 0.02},
    {"degree": 2, "n1": 5, "n2": 10, "ts": "bdf", "dt": 0.01},
    {"degree": 4, "n1": 5, "n2": 10, "ts": "bdf", "dt": 0.01},
    {"degree": 4, "n1": 5, "n2": 10, "ts": "bdf", "dt": 0.005},
    # BDF that retries a step whose Newton solve failed, at a quarter of the step
    # (PETSc -ts_max_snes_failures -1): without it BDF stops in the first slack-snap
    {"degree": 4, "n1": 3, "n2": 5, "ts": "bdf", "dt": 0.02, "retry": True},
    {"degree": 4, "n1": 3, "n2": 5, "ts": "bdf", "dt": 0.01, "retry": True},
    # BDF with its Newton aids: the ramped rate term and a kept Jacobian (rebuilt where a
    # node crosses between slack and taut)
    {"degree": 4, "n1": 3, "n2": 5, "ts": "bdf", "dt": 0.02, "lag": 20, "ramp": 1e-4},
    # Rosenbrock-W ra34pw2 (one linear solve per stage, no Newton) with a kept Jacobian
    {"degree": 4, "n1": 2, "n2": 4, "ts": "rosw", "dt": 0.01, "lag": 20},
    {"degree": 4, "n1": 3, "n2": 5, "ts": "rosw", "dt": 0.01, "lag": 20},
    {"degree": 4, "n1": 5, "n2": 10, "ts": "rosw", "dt": 0.01, "lag": 20},
    # the same, adaptive (basic adaptor, rtol = atol = ``adapt``, steps up to 0.1 s on a
    # ladder of ratio 2 from 10 ms), the outputs from its interpolant
    {"degree": 4, "n1": 2, "n2": 4, "ts": "rosw", "dt": 0.01, "lag": 20, "adapt": 1e-2},
    {"degree": 4, "n1": 2, "n2": 4, "ts": "rosw", "dt": 0.01, "lag": 20, "adapt": 3e-3},
    {"degree": 4, "n1": 3, "n2": 5, "ts": "rosw", "dt": 0.01, "lag": 20, "adapt": 1e-3},
    {"degree": 4, "n1": 3, "n2": 5, "ts": "rosw", "dt": 0.01, "lag": 20, "adapt": 3e-4},
    # the same with the kept Jacobian not rebuilt where a node crosses between slack and
    # taut (``time.slack_refresh = false``: kept to its age; a W-method's order holds)
    *(
        {**_KEPT, "n1": n1, "n2": n2, "lag": lag, "adapt": tol}
        for n1, n2, lag, tol in (
            (2, 4, 20, 1e-2),
            (2, 4, 50, 1e-2),
            (2, 4, 20, 3e-3),
            (3, 5, 20, 1e-3),
            (3, 5, 20, 7e-4),
            (3, 5, 20, 5e-4),
            (3, 5, 20, 3e-4),
        )
    ),
    # and with steps up to 0.2 s (the ladder's 0.16 s) instead of 0.1 s (0.08 s)
    {**_KEPT, "n1": 2, "n2": 4, "lag": 20, "adapt": 1e-2, "dt_max": 0.2},
    {**_KEPT, "n1": 2, "n2": 4, "lag": 20, "adapt": 3e-3, "dt_max": 0.2},
]
#: the adaptive rows' largest step [s] (a row's ``dt_max`` wins) and ladder ratio
#: (``time.step_ratio``)
ADAPT_DT_MAX, ADAPT_RATIO = 0.1, 2.0
#: the Rosenbrock-W tableau of the ``rosw`` rows (docs/performance.md "Implicit schemes")
ROSW_TYPE = "ra34pw2"
#: the plot's families of fem_mooring rows, by TS type
FAMILIES = {
    "ssp": "fem_mooring explicit",
    "bdf": "fem_mooring BDF2",
    "rosw": "fem_mooring Rosenbrock-W",
}
#: ``--quick``: a smoke run of the whole harness (3 periods, 1 analysed cycle, coarse
#: reference); its numbers say nothing about accuracy.
QUICK = {
    "sets": ["time.periods=3", "analysis.cycles=1"],
    "reference": {"degree": 3, "n1": 3, "n2": 5, "ts": "ssp", "cfl": 0.5},
    "reference_check": {"degree": 2, "n1": 3, "n2": 5, "ts": "ssp", "cfl": 0.5},
    "configs": [
        {"degree": 1, "n1": 3, "n2": 5, "ts": "ssp", "cfl": 0.5},
        {"degree": 2, "n1": 2, "n2": 3, "ts": "bdf", "dt": 0.02},
    ],
    "md_segments": (5, 10),
    "md_fractions": (1.0,),
    "md_reference": {"segments": 20, "dt": 5e-4},
}
FULL = {
    "sets": [],
    "reference": REFERENCE,
    "reference_check": REFERENCE_CHECK,
    "configs": CONFIGS,
}

#: MoorDyn: segments per line and dtM as a fraction of the axial transit time of the
#: shortest segment (the explicit stability scale of a lumped-mass line).
MD_SEGMENTS = (5, 10, 20, 40, 80)
MD_DT_FRACTIONS = (1.0, 0.5, 0.25)
MD_REFERENCE = {"segments": 80, "dt": 1e-4}
AXIAL_WAVE_SPEED = 985.0  # [m/s], sqrt(EA_max / γ0) of the Table 1 rope near 2 % strain
FULL.update(md_segments=MD_SEGMENTS, md_fractions=MD_DT_FRACTIONS, md_reference=MD_REFERENCE)


def label(cfg: dict) -> str:
    step = f"CFL {cfg['cfl']}" if "cfl" in cfg else f"dt {cfg['dt']} s"
    if cfg.get("adapt"):
        step = f"adaptive tol {cfg['adapt']:g} (dt0 {cfg['dt']} s)"
        if "dt_max" in cfg:
            step += f" dt_max {cfg['dt_max']:g} s"
    retry = " retry" if cfg.get("retry") else ""
    lag = f" lag {cfg['lag']}" if cfg.get("lag", 1) > 1 else ""
    ramp = f" ramp {cfg['ramp']:g}" if cfg.get("ramp") else ""
    kept = " no slack refresh" if cfg.get("slack") is False else ""
    return f"P{cfg['degree']} N{cfg['n1']}/{cfg['n2']} {cfg['ts']}{retry}{lag}{kept}{ramp} {step}"


def overrides(cfg: dict, period: float, extra: list[str] = ()) -> list[str]:
    sets = [
        *extra,
        f"lines.line2.end.period={period}",
        f"discretisation.degree={cfg['degree']}",
        f"lines.line1.elements={cfg['n1']}",
        f"lines.line2.elements={cfg['n2']}",
        f"time.ts_type={cfg['ts']}",
    ]
    if "cfl" in cfg:
        sets.append(f"time.cfl={cfg['cfl']}")
    else:
        sets.append(f"time.dt={cfg['dt']}")
    if cfg.get("retry"):
        sets.append("time.petsc.ts_max_snes_failures=-1")
    if cfg["ts"] == "rosw":
        sets.append(f"time.petsc.ts_rosw_type={ROSW_TYPE!r}")
    if cfg.get("lag", 1) > 1:
        sets.append(f"time.jacobian_lag={cfg['lag']}")
    if cfg.get("ramp"):
        sets.append(f"time.slack_ramp={cfg['ramp']}")
    if cfg.get("slack") is False:
        sets.append("time.slack_refresh=false")
    if cfg.get("adapt"):
        tol = cfg["adapt"]
        sets += [
            "time.petsc.ts_adapt_type='basic'",
            f"time.petsc.ts_rtol={tol}",
            f"time.petsc.ts_atol={tol}",
            f"time.petsc.ts_adapt_dt_max={cfg.get('dt_max', ADAPT_DT_MAX)}",
            f"time.step_ratio={ADAPT_RATIO}",
            "time.outputs='interpolate'",
        ]
    return sets


def run_ours(cfg: dict, period: float, repeats: int, extra: list[str] = ()) -> dict:
    """Run one configuration ``repeats`` times; summary of the last plus timings."""
    import logging

    from fem_mooring import scene as scene_mod
    from fem_mooring.errors import NumericalFailure
    from fem_mooring.runner import run_scene

    logging.getLogger().setLevel(logging.WARNING)  # the FFCx JIT logs at INFO
    times, cpu_times, summary = [], [], None
    for _ in range(repeats):
        sc = scene_mod.load(SCENE, overrides(cfg, period, extra))
        with tempfile.TemporaryDirectory(prefix="fem_mooring_trade_") as tmp:
            try:
                summary = run_scene(sc, Path(tmp), log=lambda *a: None)
            except NumericalFailure as exc:  # diagnosed: recorded, the study goes on
                return {"failure": str(exc), "times_s": times}
        times.append(summary["stepping_time_s"])
        cpu_times.append(summary["stepping_cpu_time_s"])
    out = {q: float(summary[q]) for q in QUANTITIES}
    out.update(
        times_s=times,
        wall_time_s=statistics.median(times),
        cpu_times_s=cpu_times,
        cpu_time_s=statistics.median(cpu_times),
        steps=summary["steps"],
        dofs=summary["dofs"],
        rhs_calls=summary["rhs_calls"],
        resolution_warning=summary.get("resolution_warning"),
    )
    return out


def run_moordyn(
    segments: int, dt: float, period: float, repeats: int, extra: list[str] = ()
) -> dict:
    from fem_mooring import scene as scene_mod

    from . import peer_moordyn as pm

    sc = scene_mod.load(SCENE, [*extra, f"lines.line2.end.period={period}"])
    segs = {ln.name: segments for ln in sc.lines}
    times, cpu_times, s = [], [], None
    for _ in range(repeats):
        try:
            s = pm.summary(sc, pm.run(sc, segments=segs, dt=dt))
        except Exception as exc:  # MoorDyn reports instability as an exception or NaN
            return {"failure": f"{type(exc).__name__}: {exc}"}
        if not all(math.isfinite(s[q]) for q in QUANTITIES):
            return {"failure": "non-finite result (unstable step)"}
        times.append(s["wall_time_s"])
        cpu_times.append(s["cpu_time_s"])
    out = {q: float(s[q]) for q in QUANTITIES}
    out.update(times_s=times, wall_time_s=statistics.median(times))
    out.update(cpu_times_s=cpu_times, cpu_time_s=statistics.median(cpu_times))
    return out


def errors(rec: dict, ref: dict) -> dict:
    """Relative errors |q − q_ref| / |q_ref| and their maximum over the four quantities."""
    e = {q: abs(rec[q] - ref[q]) / abs(ref[q]) for q in QUANTITIES}
    e["max"] = max(e.values())
    return e


def cheapest(rows: list[dict], key: str, tol: float) -> dict | None:
    ok = [r for r in rows if key in r and r[key]["max"] <= tol]
    return min(ok, key=lambda r: r["wall_time_s"]) if ok else None


def study(
    period: float,
    repeats: int,
    plan: dict,
    log=print,
    save=lambda res: None,
    previous: dict | None = None,
) -> dict:
    """The work-precision study at one period.

    ``previous``: an earlier result of the same study (same period and plan); its
    reference and the runs it has are kept, only the configurations it lacks are run.
    """
    from . import peer_moordyn as pm

    extra = plan["sets"]
    log(f"== T_p = {period} s: reference {label(plan['reference'])}")
    if previous is not None:
        ref = {k: v for k, v in previous["reference"].items() if k != "config"}
        chk = {k: v for k, v in previous["reference_check"].items() if k not in ("config", "error")}
        log("  reference and runs kept from the previous result")
    else:
        ref = run_ours(plan["reference"], period, 1, extra)
    if "failure" in ref:
        raise RuntimeError(f"reference run failed: {ref['failure']}")
    log("  reference: " + ", ".join(f"{LABELS[q]} = {ref[q]:.6g}" for q in QUANTITIES))
    if previous is None:
        chk = run_ours(plan["reference_check"], period, 1, extra)
    self_conv = errors(chk, ref) if "failure" not in chk else None
    done = {r["label"]: r for r in (previous or {}).get("fem_mooring", [])}
    rows = []
    for cfg in plan["configs"]:
        if label(cfg) in done:
            rows.append(done[label(cfg)])
            continue
        r = run_ours(cfg, period, repeats, extra)
        r.update(code="fem_mooring", label=label(cfg), config=cfg)
        r["family"] = FAMILIES.get(cfg["ts"], f"fem_mooring {cfg['ts']}")
        if cfg.get("adapt"):
            r["family"] += " adaptive"
        if "failure" not in r:
            r["error"] = errors(r, ref)
        log(f"  {r['label']}: {_fmt(r)}")
        rows.append(r)
        save({"period": period, "reference": ref, "fem_mooring": rows, "partial": True})
    md_rows, md_ref = [], None
    if previous is not None and previous.get("moordyn_available"):
        md_rows, md_ref = previous["moordyn"], previous["moordyn_reference"]
    elif pm.available():
        mref = plan["md_reference"]
        md_ref = run_moordyn(mref["segments"], mref["dt"], period, 1, extra)
        md_ref["config"] = mref
        for n in plan["md_segments"]:
            l_seg = 57.81 / n  # Line 1 has the shortest segments
            for frac in plan["md_fractions"]:
                dt = float(f"{frac * l_seg / AXIAL_WAVE_SPEED:.2g}")
                r = run_moordyn(n, dt, period, repeats, extra)
                r.update(code="moordyn", family="MoorDyn RK2", label=f"MD {n} seg dt {dt:g} s")
                r["config"] = {"segments": n, "dt": dt}
                if "failure" not in r:
                    r["error"] = errors(r, ref)
                    if "failure" not in md_ref:
                        r["error_self"] = errors(r, md_ref)
                log(f"  {r['label']}: {_fmt(r)}")
                md_rows.append(r)
    else:
        log(pm.MISSING)
    out = {
        "period": period,
        "overrides": extra,
        "reference": {"config": plan["reference"], **ref},
        "reference_check": {"config": plan["reference_check"], **chk, "error": self_conv},
        "fem_mooring": rows,
        "moordyn_reference": md_ref,
        "moordyn": md_rows,
        "moordyn_available": bool(md_rows) or pm.available(),
    }
    out["targets"] = targets(rows, md_rows)
    return out


def targets(rows: list[dict], md_rows: list[dict]) -> dict:
    """Cheapest configurations at 1 % and 0.1 % and the cost ratios to MoorDyn."""
    res = {}
    for tol in (0.01, 0.001):
        ours = cheapest(rows, "error", tol)
        md = cheapest(md_rows, "error", tol)
        md_self = cheapest(md_rows, "error_self", tol)
        res[f"{tol:g}"] = {
            "fem_mooring": ours and {"label": ours["label"], "wall_time_s": ours["wall_time_s"]},
            "moordyn_vs_our_reference": md
            and {"label": md["label"], "wall_time_s": md["wall_time_s"]},
            "moordyn_vs_own_reference": md_self
            and {"label": md_self["label"], "wall_time_s": md_self["wall_time_s"]},
            "ratio_to_moordyn_own": (
                ours["wall_time_s"] / md_self["wall_time_s"] if ours and md_self else None
            ),
        }
    return res


def _fmt(r: dict) -> str:
    if "failure" in r:
        return f"failed: {r['failure']}"
    e = r.get("error", {})
    return f"{r['wall_time_s']:.2f} s, max error {e.get('max', float('nan')):.2%}"


def plot(path: Path, res: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), sharey=True)
    groups: dict[str, list] = {}
    for r in res["fem_mooring"] + res["moordyn"]:
        if "error" in r:
            groups.setdefault(r["family"], []).append(r)
    for ax, key, title in (
        (axes[0], "error", "error against fem_mooring's reference"),
        (axes[1], "error_self", "error against each code's own reference"),
    ):
        for fam, rs in groups.items():
            rs = [r for r in rs if key in r or (key == "error_self" and r["code"] != "moordyn")]
            if not rs:
                continue
            k = key if rs[0]["code"] == "moordyn" else "error"
            pts = sorted((r["wall_time_s"], max(r[k]["max"], 1e-6)) for r in rs)
            ax.loglog(*zip(*pts, strict=True), "o-", label=fam)
        for tol in (0.01, 0.001):
            ax.axhline(tol, color="0.6", lw=0.8, ls="--")
        ax.set(xlabel="stepping wall time [s]", title=title)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("max relative error of τ̂_B, τ̂_C, η̂_x, θ̂")
    axes[0].legend(fontsize=8)
    fig.suptitle(f"Seed leg D0, T_p = {res['period']} s, 10 periods")
    fig.tight_layout()
    tmp = path.with_name(f".{path.name}.tmp")
    fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    tmp.replace(path)


def markdown(res: dict) -> str:
    lines = [
        f"### T_p = {res['period']} s",
        "",
        f"Reference: {label(res['reference']['config'])}: "
        + ", ".join(f"{LABELS[q]} = {res['reference'][q]:.5g}" for q in QUANTITIES)
        + f" ({res['reference']['wall_time_s']:.0f} s).",
    ]
    if res["reference"].get("resolution_warning"):
        w = res["reference"]["resolution_warning"]
        lines.append(f"The reference met a slack–taut front at t = {w['time']:.4g} s (warning).")
    chk = res["reference_check"]
    if chk.get("error"):
        lines.append(
            f"Self-convergence: {label(chk['config'])} differs from it by "
            + ", ".join(f"{LABELS[q]} {chk['error'][q]:.2%}" for q in QUANTITIES)
            + "."
        )
    lines += [
        "",
        "| code | configuration | wall [s] | "
        + " | ".join(LABELS[q] for q in QUANTITIES)
        + " | max error | max error vs own ref. |",
        "|---|---|---|" + "---|" * len(QUANTITIES) + "---|---|",
    ]
    for r in res["fem_mooring"] + res["moordyn"]:
        if "failure" in r:
            lines.append(f"| {r['code']} | {r['label']} | – | failed: {r['failure']} |")
            continue
        e = r["error"]
        own = r.get("error_self", e)
        mark = " (front warning)" if r.get("resolution_warning") else ""
        lines.append(
            f"| {r['code']} | {r['label']}{mark} | {r['wall_time_s']:.3g} | "
            + " | ".join(f"{r[q]:.4g} ({e[q]:.1%})" for q in QUANTITIES)
            + f" | {e['max']:.2%} | {own['max']:.2%} |"
        )
    lines.append("")
    if any(r.get("resolution_warning") for r in res["fem_mooring"]):
        lines += [
            "(front warning): the run met a slack–taut front its mesh may not resolve "
            "(`resolution_warning` in its summary, docs/stability.md §1).",
            "",
        ]
    for tol, t in res["targets"].items():
        lines.append(
            f"- at {float(tol):.1%}: fem_mooring {_target(t['fem_mooring'])}; MoorDyn against "
            f"fem_mooring's reference {_target(t['moordyn_vs_our_reference'])}; MoorDyn against "
            f"its own reference {_target(t['moordyn_vs_own_reference'])}; cost ratio "
            + (
                f"{t['ratio_to_moordyn_own']:.3g}"
                if t["ratio_to_moordyn_own"] is not None
                else "not defined (a side does not reach it)"
            )
        )
    return "\n".join(lines)


def _target(t) -> str:
    return "does not reach it" if not t else f"{t['label']} ({t['wall_time_s']:.3g} s)"


def main(argv: list[str] | None = None) -> int:
    import logging

    logging.getLogger().setLevel(logging.WARNING)
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--periods", default="5,4")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--quick", action="store_true", help="two configurations per code")
    p.add_argument("--json", type=Path, default=ROOT / "results" / "bench_trade.json")
    p.add_argument(
        "--resume",
        action="store_true",
        help="keep the reference and the runs already in --json; run only the missing ones",
    )
    args = p.parse_args(argv)
    periods = [float(x) for x in args.periods.split(",") if x]
    t0 = time.perf_counter()
    results = []
    args.json.parent.mkdir(parents=True, exist_ok=True)
    before = {}
    if args.resume and args.json.exists():
        before = {r["period"]: r for r in json.loads(args.json.read_text())["results"]}
    for tp in periods:
        partial = args.json.with_name(args.json.stem + f"_T{tp:g}.partial.json")

        def save(r, partial=partial):
            partial.write_text(json.dumps(r, indent=2, default=float) + "\n")

        res = study(
            tp, args.repeats, QUICK if args.quick else FULL, save=save, previous=before.get(tp)
        )
        results.append(res)
        plot(args.json.with_name(f"trade_T{tp:g}.png"), res)
        doc = {
            "machine": platform.platform(),
            "repeats": args.repeats,
            "wall_time_s": time.perf_counter() - t0,
            "results": results,
        }
        args.json.write_text(json.dumps(doc, indent=2, default=float) + "\n")
        args.json.with_suffix(".md").write_text("\n\n".join(markdown(r) for r in results) + "\n")
        print(markdown(res), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
