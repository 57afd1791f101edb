"""Per-part CPU time of a whole run of the seed leg in one configuration of
:mod:`verification.bench_trade` (``--degree``, ``--n1``, ``--n2``, ``--ts``, ``--dt``,
``--lag``, ``--adapt``, ``--dt-max``: the keys of its configurations).

Each run is timed whole (the summary's stepping CPU time) and by parts, with a wrapper per
callable measuring CPU time (``time.process_time``; not ``cProfile``, whose cost per Python
call would inflate the Python-heavy parts): the coupled residuals and Jacobians as the TS
calls them (the Jacobian part includes the calls that keep the last one), the recorder at
the output times, the interpolation of the output states (``time.outputs =
"interpolate"``), the partial writes of ``results.h5``, the guards after each step; "rest"
is the stepping time minus these: the LU factorisations and solves, PETSc's TS and
adaptor, the step callbacks. Medians over ``--rounds`` runs, after one untimed run that
fills the caches.

``--set KEY=VALUE`` adds scene overrides (e.g. ``time.recombine=false``); ``--compare
KEY=VALUE`` runs the configuration with and without that override in alternating rounds
in the same process and prints both (an A/B of one option).

Usage: ``python -m verification.profile_run [--period 4] [--degree 4 --n1 2 --n2 4]
[--ts rosw] [--dt 0.01] [--lag 20] [--adapt 0.01] [--dt-max 0.2] [--rounds 3] [--set KEY=VALUE ...]
[--compare KEY=VALUE] [--json PATH]``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

try:
    import fem_mooring  # noqa: F401
except ImportError:  # running from a source checkout without installation
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from verification import bench_trade as bt

#: part: (module, class, method) of the callable whose calls are timed
PARTS = {
    "coupled residuals": ("fem_mooring.timestepping", "Integrator", "_ifunction"),
    "coupled Jacobians (built or kept)": ("fem_mooring.timestepping", "Integrator", "_ijacobian"),
    "recorder at the outputs": ("fem_mooring.output", "Recorder", "__call__"),
    "interpolated output states": ("fem_mooring.timestepping", "Integrator", "_interpolate"),
    "partial writes of results.h5": ("fem_mooring.flush", "PeriodicWriter", "_safely"),
    "guards after each step": ("fem_mooring.timestepping", "Integrator", "_guards"),
}


#: the summary's counts of the Jacobian's stored entries and of its LU factors
ENTRIES = ("jacobian_entries", "lu_factor_entries")


def _instrument(totals: Counter, calls: Counter) -> list:
    """Wrap every part's callable; returns what :func:`_restore` puts back."""
    import importlib

    saved = []
    for part, (mod, cls, name) in PARTS.items():
        owner = getattr(importlib.import_module(mod), cls)
        func = getattr(owner, name)
        saved.append((owner, name, func))

        def timed(*a, _f=func, _p=part, **k):
            t0 = time.process_time()
            try:
                return _f(*a, **k)
            finally:
                totals[_p] += time.process_time() - t0
                calls[_p] += 1

        setattr(owner, name, timed)
    return saved


def _restore(saved: list) -> None:
    for owner, name, func in saved:
        setattr(owner, name, func)


def run_once(cfg: dict, period: float, extra: list[str] = ()) -> dict:
    """One run: its stepping CPU time, steps, Jacobians and the CPU time of every part."""
    import logging

    from fem_mooring import scene as scene_mod
    from fem_mooring.runner import run_scene

    logging.getLogger().setLevel(logging.WARNING)
    totals, calls = Counter(), Counter()
    saved = _instrument(totals, calls)
    try:
        sc = scene_mod.load(bt.SCENE, bt.overrides(cfg, period, extra))
        with tempfile.TemporaryDirectory(prefix="fem_mooring_profile_") as tmp:
            s = run_scene(sc, Path(tmp), log=lambda *a: None)
    finally:
        _restore(saved)
    cpu = float(s["stepping_cpu_time_s"])
    parts = {p: totals[p] for p in PARTS}
    parts["rest: LU, TS, adaptor, callbacks"] = cpu - sum(parts.values())
    return {
        "stepping_cpu_s": cpu,
        "steps": s["steps"],
        "jacobians": (s.get("newton") or {}).get("jacobians"),
        "jacobian_reasons": (s.get("newton") or {}).get("jacobian_reasons"),
        "jacobian_reshifts": (s.get("newton") or {}).get("jacobian_reshifts"),
        "matrix_entries": [(s.get("newton") or {}).get(k) for k in ENTRIES],
        "outputs": calls["recorder at the outputs"],
        "summary": {q: float(s[q]) for q in bt.QUANTITIES},
        "parts_s": parts,
    }


def profile(
    cfg: dict, period: float, rounds: int, extra: list[str] = (), compare: str | None = None
) -> list[dict]:
    """Medians over ``rounds`` runs after an untimed one; with ``compare``, the same for the
    configuration with that override too, the two in alternating rounds."""
    variants = [list(extra)] + ([[*extra, compare]] if compare else [])
    for v in variants:
        run_once(cfg, period, v)
    runs = [[] for _ in variants]
    for _ in range(rounds):
        for i, v in enumerate(variants):
            runs[i].append(run_once(cfg, period, v))
    return [_medians(cfg, period, r, v) for r, v in zip(runs, variants, strict=True)]


def _medians(cfg: dict, period: float, runs: list[dict], extra: list[str]) -> dict:
    med = {p: statistics.median(r["parts_s"][p] for r in runs) for p in runs[0]["parts_s"]}
    return {
        "config": cfg,
        "label": bt.label(cfg) + "".join(f" --set {e}" for e in extra),
        "period": period,
        "stepping_cpu_s": statistics.median(r["stepping_cpu_s"] for r in runs),
        "steps": runs[0]["steps"],
        "jacobians": runs[0]["jacobians"],
        "jacobian_reasons": runs[0]["jacobian_reasons"],
        "jacobian_reshifts": runs[0]["jacobian_reshifts"],
        "matrix_entries": runs[0]["matrix_entries"],
        "outputs": runs[0]["outputs"],
        "summary": runs[0]["summary"],
        "parts_s": med,
        "runs": runs,
    }


def markdown(res: dict) -> str:
    cpu, n = res["stepping_cpu_s"], res["outputs"]
    entries = res.get("matrix_entries") or (None, None)
    lines = [
        f"{res['label']}, T_p = {res['period']} s: stepping {cpu:.3f} s CPU, {res['steps']} "
        f"steps, {res['jacobians']} Jacobians built ({res.get('jacobian_reasons')}), "
        f"{res.get('jacobian_reshifts')} recombined for a new shift, {n} outputs; the "
        f"Jacobian's matrix stores {entries[0]} entries, its LU factors {entries[1]}",
        "",
        "summary: " + ", ".join(f"{bt.LABELS[q]} {v:.6g}" for q, v in res["summary"].items()),
        "",
        "| part | CPU [s] | share | per call |",
        "|---|---|---|---|",
    ]
    for p, v in res["parts_s"].items():
        per = ""
        if p == "recorder at the outputs" and n:
            per = f"{1e6 * v / n:.0f} µs per output"
        lines.append(f"| {p} | {v:.3f} | {100 * v / cpu:.0f} % | {per} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--period", type=float, default=4.0)
    ap.add_argument("--degree", type=int, default=4)
    ap.add_argument("--n1", type=int, default=2)
    ap.add_argument("--n2", type=int, default=4)
    ap.add_argument("--ts", default="rosw")
    ap.add_argument("--dt", type=float, default=0.01)
    ap.add_argument("--lag", type=int, default=20)
    ap.add_argument("--adapt", type=float, default=0.01, help="0: a fixed step")
    ap.add_argument("--dt-max", type=float, help="the adaptive steps' largest [s]")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--compare", metavar="KEY=VALUE", help="an override to A/B against")
    ap.add_argument("--json", type=Path)
    a = ap.parse_args(argv)
    cfg = {"degree": a.degree, "n1": a.n1, "n2": a.n2, "ts": a.ts, "dt": a.dt, "lag": a.lag}
    if a.adapt:
        cfg["adapt"] = a.adapt
        if a.dt_max:
            cfg["dt_max"] = a.dt_max
    res = profile(cfg, a.period, a.rounds, a.set, a.compare)
    print("\n\n".join(markdown(r) for r in res))
    if a.json:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps(res if a.compare else res[0], indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
