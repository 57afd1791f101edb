"""Cost of the explicit right-hand side and of an explicit step, per backend.

For each scene (default: the seed leg ``cases/leg_D0_cyclic.toml`` and Line 2 alone,
``cases/line2_cyclic.toml``) the statics is solved once per backend (it also sets the
static balance of each system) and the DOLFINx state is the start of both; then, for each backend of
:mod:`fem_mooring.backend`, in the same invocation and interleaved round by round:

* ``rhs``: the whole right-hand side the TS calls (coupled lines and bodies for the leg)
  at the static state, ``--calls`` calls per round;
* ``step``: the integrator (the scene's TS type, CFL control and guards) from the static
  state over ``--window`` seconds of simulated time, steps counted;
* ``guard``: the part of ``step`` spent in the guards (:func:`time_steps`), per step,
  and its share of the step's CPU time;
* ``kernel`` (compiled backend): the FFCx kernels of the cable's explicit forms over all
  cells and facets in the compiled loops (``loops.assemble``, one call per form, summed),
  the floor of a right-hand side; the table gives the right-hand side's ratio to it;
* ``parts`` (a coupled scene on the compiled backend, the fused call of
  :mod:`fem_mooring.backend.fused`): CPU time per right-hand side of the compiled call
  alone, of the prescribed end motions evaluated in Python, and of packing every constant
  from its ``fem.Constant`` (what the fused call avoids per call).

Wall time (``perf_counter``) and CPU time (``process_time``) are both recorded; the
table shows medians over ``--rounds`` rounds and the ratio of the medians.  The largest
relative difference of the two backends' right-hand sides is recorded too, at a state
near the static one (:func:`rhs_difference`).  The first call of the compiled backend
(numba compilation or its cache load) is timed separately as ``first_call_s``.

Usage: ``fem-mooring bench rhs [--scenes A,B] [--rounds 5] [--json PATH]``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

try:
    import fem_mooring  # noqa: F401
except ImportError:  # running from a source checkout without installation
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from fem_mooring import runner
from fem_mooring.backend import BACKENDS
from fem_mooring.scene import load

ROOT = Path(__file__).resolve().parents[1]
SCENES = ("leg_D0_cyclic.toml", "line2_cyclic.toml")


def _clock():
    return time.perf_counter(), time.process_time()


def _since(t0) -> tuple[float, float]:
    w, c = _clock()
    return w - t0[0], c - t0[1]


def prepare(path: Path) -> dict:
    """Both backends' prepared scenes and the static state (solved once)."""
    preps = {b: runner.prepare(load(path, [f"time.backend={b!r}"])) for b in BACKENDS}
    # each backend's own statics: initial_state also sets the system's static balance
    xs = {b: runner.initial_state(preps[b], log=lambda *a: None) for b in BACKENDS}
    return {"preps": preps, "x0": xs["dolfinx"]}


def first_call(prep, x0) -> float:
    out = np.zeros(prep.dynamic.size)
    t0 = time.perf_counter()
    prep.dynamic.rhs(0.0, x0, out)
    return time.perf_counter() - t0


def time_rhs(prep, x0, calls: int) -> tuple[float, float]:
    """(wall, CPU) per right-hand side [s] over ``calls`` calls."""
    out = np.zeros(prep.dynamic.size)
    f = prep.dynamic.rhs
    t0 = _clock()
    for i in range(calls):
        f(1e-3 * i, x0, out)
    w, c = _since(t0)
    return w / calls, c / calls


def time_kernels(prep, x0, calls: int) -> tuple[float, float]:
    """(wall, CPU) [s] of the cable forms' kernels in the compiled loops per right-hand
    side (NaN on the DOLFINx backend)."""
    be = prep.system.rhs_backend
    if be.name != "compiled":
        return float("nan"), float("nan")
    out = np.zeros(prep.dynamic.size)
    prep.dynamic.rhs(0.0, x0, out)  # W, the packed constants and u_t as in a call
    L, W, shared = be.loops, be.store.W, be.shared
    parts = [(be.R if i == 0 else be.R2, f) for i, f in enumerate(be.forms)]
    t0 = _clock()
    for _ in range(calls):
        for R, f in parts:
            L.assemble(R, f.fsum, *f.data, f.consts, W, *shared)
    w, c = _since(t0)
    return w / calls, c / calls


def fused_parts(prep, x0, calls: int) -> dict[str, float]:
    """CPU time [s] per right-hand side of the fused call's parts (empty when the scene
    does not use it)."""
    fused = getattr(prep.dynamic, "fused", None)
    if fused is None:
        return {}
    out = np.zeros(prep.dynamic.size)
    prep.dynamic.rhs(0.0, x0, out)
    parts = {
        "call": lambda i: fused.loops.coupled_rhs(x0, out, *fused._args),
        "motions": lambda i: fused.timed.write(1e-3 * i),
        "pack_all": lambda i: (fused.refresh(), fused._pack()),
    }
    res = {}
    for name, f in parts.items():
        t0 = time.process_time()
        for i in range(calls):
            f(i)
        res[name] = (time.process_time() - t0) / calls
    return res


class _Timed:
    """A callable that adds the wall and CPU time of every call of ``func`` to ``acc``."""

    def __init__(self, func, acc: list):
        self.func, self.acc = func, acc

    def __call__(self, *args):
        t0 = _clock()
        try:
            return self.func(*args)
        finally:
            w, c = _since(t0)
            self.acc[0] += w
            self.acc[1] += c


def time_steps(prep, x0, window: float) -> tuple[float, float, int, float, float]:
    """(wall, CPU) per step [s], steps, and (wall, CPU) per step [s] of the guards over
    ``window`` seconds from ``x0``.  The guards are the step control's limits
    (``StepGuard.cfl_step`` or ``check_fixed``, once before every step) and the checks
    after it (the energy balance and the front check, ``Integrator._guards``)."""
    integ = prep.integ
    integ.step_count = integ.rhs_calls = 0
    acc = [0.0, 0.0]
    g = integ.guard
    for obj, name in ((g, "cfl_step"), (g, "check_fixed"), (integ, "_guards")):
        setattr(obj, name, _Timed(getattr(obj, name), acc))
    try:
        t0 = _clock()
        integ.run(x0, 0.0, [window])
        w, c = _since(t0)
    finally:
        for obj, name in ((g, "cfl_step"), (g, "check_fixed"), (integ, "_guards")):
            del obj.__dict__[name]
    n = max(integ.step_count, 1)
    return w / n, c / n, integ.step_count, acc[0] / n, acc[1] / n


def rhs_difference(preps, x0) -> float:
    """Largest relative difference of the backends' right-hand sides at t = 0.37 s, at a
    state moved off the static one by 1e-3 sin(i) in component i (at rest the right-hand
    side is round-off of a balanced state, and so is its relative difference)."""
    x = x0 + 1e-3 * np.sin(np.arange(x0.size))
    outs = []
    for b in BACKENDS:
        o = np.zeros(preps[b].dynamic.size)
        preps[b].dynamic.rhs(0.37, x, o)
        outs.append(o)
    a, b = outs
    return float(np.max(np.abs(a - b)) / np.max(np.abs(a)))


def bench_scene(path: Path, rounds: int, calls: int, window: float, log=print) -> dict:
    d = prepare(path)
    preps, x0 = d["preps"], d["x0"]
    rec = {"scene": path.name, "dofs": int(preps["dolfinx"].dynamic.size), "window_s": window}
    rec["first_call_s"] = {b: first_call(preps[b], x0) for b in BACKENDS}
    rec["rhs_max_rel_diff"] = rhs_difference(preps, x0)
    keys = ("rhs_wall", "rhs_cpu", "step_wall", "step_cpu", "guard_wall", "guard_cpu")
    keys += ("kernel_wall", "kernel_cpu")
    raw = {b: {k: [] for k in keys} for b in BACKENDS}
    for r in range(rounds):
        for b in BACKENDS if r % 2 == 0 else BACKENDS[::-1]:
            w, c = time_rhs(preps[b], x0, calls)
            raw[b]["rhs_wall"].append(w)
            raw[b]["rhs_cpu"].append(c)
            w, c, steps, gw, gc = time_steps(preps[b], x0, window)
            raw[b]["step_wall"].append(w)
            raw[b]["step_cpu"].append(c)
            raw[b]["guard_wall"].append(gw)
            raw[b]["guard_cpu"].append(gc)
            raw[b]["steps"] = steps
            w, c = time_kernels(preps[b], x0, calls)
            raw[b]["kernel_wall"].append(w)
            raw[b]["kernel_cpu"].append(c)
            for k, v in fused_parts(preps[b], x0, calls).items():
                raw[b].setdefault(f"fused_{k}_cpu", []).append(v)
        log(f"  {path.name}: round {r + 1}/{rounds}")
    rec["raw"] = raw
    rec["median_us"] = {
        b: {k: 1e6 * float(np.median(v)) for k, v in raw[b].items() if k != "steps"}
        for b in BACKENDS
    }
    rec["steps"] = {b: raw[b]["steps"] for b in BACKENDS}
    return rec


def format_table(records: list[dict]) -> str:
    rows = [
        "| scene | dofs | quantity | dolfinx wall [µs] | dolfinx CPU [µs] | compiled wall [µs] "
        "| compiled CPU [µs] | ratio wall | ratio CPU |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in records:
        m = r["median_us"]
        for q, label in (
            ("rhs", "right-hand side"),
            ("step", "explicit step"),
            ("guard", "guards per step"),
        ):
            d, c = m["dolfinx"], m["compiled"]
            rw = d[f"{q}_wall"] / c[f"{q}_wall"]
            rc = d[f"{q}_cpu"] / c[f"{q}_cpu"]
            rows.append(
                f"| {r['scene']} | {r['dofs']} | {label} | {d[f'{q}_wall']:.0f} | "
                f"{d[f'{q}_cpu']:.0f} | {c[f'{q}_wall']:.0f} | {c[f'{q}_cpu']:.0f} | "
                f"{rw:.1f}× | {rc:.1f}× |"
            )
    notes = [
        f"- {r['scene']}: guards {_share(r, 'dolfinx')} (dolfinx), "
        f"{_share(r, 'compiled')} (compiled) of the CPU time of a step; "
        f"RHS max relative difference {r['rhs_max_rel_diff']:.1e}; "
        f"compiled first call {r['first_call_s']['compiled']:.2f} s; "
        f"compiled kernels {r['median_us']['compiled']['kernel_cpu']:.0f} µs CPU per "
        f"right-hand side, the right-hand side {_kernel_ratio(r)} of it; "
        + _parts(r)
        + f"{r['steps']['dolfinx']} steps per window of {r['window_s']} s"
        for r in records
    ]
    return "\n".join(rows + [""] + notes)


def _parts(rec: dict) -> str:
    m = rec["median_us"]["compiled"]
    if "fused_call_cpu" not in m:
        return ""
    return (
        f"fused call {m['fused_call_cpu']:.0f} µs, prescribed motions "
        f"{m['fused_motions_cpu']:.1f} µs, packing every constant {m['fused_pack_all_cpu']:.1f} "
        "µs CPU (not done per call); "
    )


def _kernel_ratio(rec: dict) -> str:
    m = rec["median_us"]["compiled"]
    return f"{m['rhs_cpu'] / m['kernel_cpu']:.2f}×"


def _share(rec: dict, backend: str) -> str:
    m = rec["median_us"][backend]
    return f"{100.0 * m['guard_cpu'] / m['step_cpu']:.1f} %"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="bench_rhs", description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", default=",".join(SCENES))
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--calls", type=int, default=500)
    ap.add_argument("--window", type=float, default=0.5, help="simulated time per step run [s]")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    records = []
    for name in args.scenes.split(","):
        p = Path(name) if Path(name).exists() else ROOT / "cases" / name
        records.append(bench_scene(p, args.rounds, args.calls, args.window))
    table = format_table(records)
    print(table)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"records": records}, indent=1))
        args.json.with_suffix(".md").write_text(table + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
