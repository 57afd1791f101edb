"""Cost per degree of freedom and step as the system grows: k copies of the seed leg.

For each k of ``--legs`` the scene (default the seed leg ``cases/leg_D0_cyclic.toml``)
is replicated k times into one system (:func:`fem_mooring.replicate.replicate`: copy j
moved by j · 500 m in y, nothing shared), built, and started from the static state;
then ``--steps`` steps of the scene's integrator (its TS type, CFL control and guards)
are timed, ``--repeats`` times, interleaved across k round by round.  The copies are
independent and identical, so the static state of one leg, solved once, is the static
state of every copy (:func:`fem_mooring.replicate.tile_state`); the coupled statics of
k bodies at once would cost O(k²) line solves (a finite-difference Jacobian of 5k
columns), which is not what is measured here.

Each record holds ``legs``, ``dofs`` (the size of the integrated state), ``steps``,
``wall_time_s`` and ``cpu_time_s`` (medians over the repeats; ``perf_counter`` and
``process_time``), ``us_per_dof_step`` (wall; ``us_per_dof_step_cpu`` from the CPU
time), and, untimed in the steps, ``build_s`` (the system, bodies and integrator) and
``statics_s`` (the shared one-leg statics plus the tiling).

Usage: ``fem-mooring bench scale [--legs 1,4,16,64] [--steps 200] [--backend compiled]
[--repeats 3] [--json PATH]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

try:
    import fem_mooring  # noqa: F401
except ImportError:  # running from a source checkout without installation
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from fem_mooring import runner
from fem_mooring.backend import BACKENDS, DEFAULT
from fem_mooring.errors import NumericalFailure, SceneError
from fem_mooring.output import write_json
from fem_mooring.replicate import replicate, tile_state
from fem_mooring.scene import Scene, load

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "cases" / "leg_D0_cyclic.toml"
LEGS = "1,4,16,64"
STEPS = 200
REPEATS = 3
SPACING = 500.0  # [m] between copies, in y
TARGET = 1.5  # largest k's cost per dof-step over the smallest k's


def _clock() -> tuple[float, float]:
    return time.perf_counter(), time.process_time()


def _since(t0: tuple[float, float]) -> tuple[float, float]:
    w, c = _clock()
    return w - t0[0], c - t0[1]


def parse_legs(text: str) -> list[int]:
    """``1,4,16`` as [1, 4, 16] (distinct positive integers).

    Raises:
        SceneError: naming ``--legs``.
    """
    try:
        legs = [int(v) for v in str(text).split(",") if v.strip()]
    except ValueError:
        legs = []
    if not legs or any(k < 1 for k in legs) or len(set(legs)) != len(legs):
        raise SceneError("--legs", f"expected distinct positive integers like 1,4,16, got {text!r}")
    return legs


def _positive(value: int, option: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise SceneError(option, f"expected a positive integer, got {value!r}")
    return value


def time_steps(prep: runner.Prepared, x0, steps: int) -> tuple[float, float]:
    """(wall, CPU) [s] of ``steps`` steps of the integrator from ``x0`` at t = 0.

    Raises:
        NumericalFailure: the run ended before ``steps`` steps (its end time came first).
    """
    integ = prep.integ
    integ.step_count = integ.rhs_calls = 0
    integ.ts.setMaxSteps(steps)
    try:
        t0 = _clock()
        integ.run(x0, 0.0, [prep.scene.time.t_end])
        w, c = _since(t0)
    finally:
        integ.ts.setMaxSteps(10**9)
    if integ.step_count != steps:
        raise NumericalFailure(f"{integ.step_count} steps instead of {steps}: t_end came first")
    return w, c


def prepare_legs(
    scene: Scene, legs: int, single: runner.Prepared, x1: np.ndarray, statics_s: float
) -> dict:
    """The k-leg system ready to step: ``prep``, ``x0`` and its record's build fields.

    Args:
        scene: the one-leg scene.  legs: k.  single: the one-leg system and ``x1`` its
            initial state.  statics_s: the time of the one-leg statics [s].
    """
    t0 = _clock()
    prep = runner.prepare(replicate(scene, legs, SPACING))
    build_s, build_cpu_s = _since(t0)
    t0 = _clock()
    x0 = tile_state(single.dynamic, x1, prep.dynamic, legs, SPACING)
    tile_s, _ = _since(t0)
    time_steps(prep, x0, 2)  # warm-up: first calls, caches, the compiled backend's load
    rec = {
        "legs": legs,
        "dofs": int(prep.dynamic.size),
        "build_s": build_s,
        "build_cpu_s": build_cpu_s,
        "statics_s": statics_s + tile_s,
    }
    return {"prep": prep, "x0": x0, "record": rec}


def bench(legs: list[int], steps: int, repeats: int, backend: str, log=print) -> dict:
    """Time ``steps`` steps of the k-leg system for every k in ``legs`` (see the module).

    Args:
        legs: numbers of copies k.  steps: timed steps per run.  repeats: timed runs per k
            (the records hold their medians).  backend: ``time.backend``.  log: progress.

    Returns:
        ``scene``, ``backend``, ``spacing_m`` [m], ``repeats``, ``cpus``, ``load_average``
        (1, 5 and 15 min, before and after), ``records`` (one per k; times [s], costs
        [µs per dof and step]) and ``ratio`` (:func:`_ratio`).
    """
    scene = load(SCENE, [f"time.backend={backend!r}"])
    load_before = os.getloadavg()
    single = runner.prepare(replicate(scene, 1, SPACING))
    t0 = _clock()
    x1 = runner.initial_state(single, log=lambda *a: None)
    statics_s, _ = _since(t0)
    cases = {}
    for k in legs:
        cases[k] = prepare_legs(scene, k, single, x1, statics_s)
        r = cases[k]["record"]
        log(f"  {k} legs: {r['dofs']} dofs, built in {r['build_s']:.1f} s")
    raw = {k: ([], []) for k in legs}
    for rnd in range(repeats):
        for k in legs if rnd % 2 == 0 else legs[::-1]:
            w, c = time_steps(cases[k]["prep"], cases[k]["x0"], steps)
            raw[k][0].append(w)
            raw[k][1].append(c)
        log(f"  round {rnd + 1}/{repeats}")
    records = [_record(cases[k]["record"], raw[k], steps) for k in legs]
    return {
        "scene": SCENE.name,
        "backend": backend,
        "spacing_m": SPACING,
        "repeats": repeats,
        "cpus": os.cpu_count(),
        "load_average": {"before": list(load_before), "after": list(os.getloadavg())},
        "records": records,
        "ratio": _ratio(records),
    }


def _record(rec: dict, raw: tuple[list, list], steps: int) -> dict:
    wall, cpu = statistics.median(raw[0]), statistics.median(raw[1])
    n = rec["dofs"] * steps
    out = dict(rec, steps=steps, wall_time_s=wall, cpu_time_s=cpu)
    out.update(us_per_dof_step=1e6 * wall / n, us_per_dof_step_cpu=1e6 * cpu / n)
    out.update(wall_times_s=raw[0], cpu_times_s=raw[1])
    return out


def _ratio(records: list[dict]) -> dict:
    """The largest k's cost per dof-step over the smallest k's (wall and CPU)."""
    lo = min(records, key=lambda r: r["legs"])
    hi = max(records, key=lambda r: r["legs"])
    wall = hi["us_per_dof_step"] / lo["us_per_dof_step"]
    cpu = hi["us_per_dof_step_cpu"] / lo["us_per_dof_step_cpu"]
    return {
        "legs": [lo["legs"], hi["legs"]],
        "wall": wall,
        "cpu": cpu,
        "target": TARGET,
        "within_target": bool(wall <= TARGET and cpu <= TARGET),
    }


def format_table(result: dict) -> str:
    """Markdown table of the records and the cost ratio."""
    rows = [
        "| legs | dofs | steps | wall [s] | CPU [s] | µs/dof-step wall | µs/dof-step CPU "
        "| build [s] | statics [s] |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in result["records"]:
        rows.append(
            f"| {r['legs']} | {r['dofs']} | {r['steps']} | {r['wall_time_s']:.3f} | "
            f"{r['cpu_time_s']:.3f} | {r['us_per_dof_step']:.3f} | "
            f"{r['us_per_dof_step_cpu']:.3f} | {r['build_s']:.2f} | {r['statics_s']:.2f} |"
        )
    q = result["ratio"]
    verdict = "within" if q["within_target"] else "NOT within"
    rows.append("")
    rows.append(
        f"cost per dof-step, {q['legs'][1]} legs over {q['legs'][0]}: wall {q['wall']:.2f}×, "
        f"CPU {q['cpu']:.2f}× ({verdict} {q['target']}×); backend {result['backend']}, "
        f"median of {result['repeats']}"
    )
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    """Command line: run the study, print the table, write JSON (``--json``)."""
    ap = argparse.ArgumentParser(prog="bench_scale", description=__doc__.split("\n")[0])
    ap.add_argument("--legs", default=LEGS)
    ap.add_argument("--steps", type=int, default=STEPS)
    ap.add_argument("--repeats", type=int, default=REPEATS)
    ap.add_argument("--backend", choices=BACKENDS, default=DEFAULT)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    legs = parse_legs(args.legs)
    steps = _positive(args.steps, "--steps")
    repeats = _positive(args.repeats, "--repeats")
    result = bench(legs, steps, repeats, args.backend)
    table = format_table(result)
    print(table)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        write_json(args.json, result)
        args.json.with_suffix(".md").write_text(table + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
