"""Per-part CPU profile of an implicit step of the seed leg (the configuration of
:mod:`verification.bench_implicit`: BDF2 at Δt = 20 ms, P = 4 on 3 + 5 elements).

After an untimed warm-up, ``--window`` seconds from the static state run ``--rounds``
times with the calls of each part timed in CPU time (``time.process_time``; a wrapper per
callable, not ``cProfile``, whose cost per Python call would inflate the Python-heavy
parts); each part's inclusive time per step is the median over the rounds. The LU is
PETSc's event log (``MatLUFactorNum`` + ``MatSolve``), in wall time only, so it is shown
apart; "rest" is the step's CPU minus the Jacobian's and the residuals': the LU, TS and
SNES bookkeeping, the guards, glue.

Usage: ``python -m verification.profile_implicit [--rounds 3] [--window 0.4]
[--set KEY=VALUE ...] [--json PATH]``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

try:
    import fem_mooring  # noqa: F401
except ImportError:  # running from a source checkout without installation
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from petsc4py import PETSc

from verification import bench_implicit as bi

#: part: (owner, attribute) of the callable whose calls are timed; the owner is "dynamic"
#: (the coupled system), "backend" (the cable's implicit backend), "linear"
#: (:mod:`buoy.linear`) or "integrator".
PARTS = {
    "coupled Jacobian": ("dynamic", "ijacobian"),
    "  cable block (compiled, into the CSR values)": ("backend", "add_jacobian"),
    "  body rows and columns": ("dynamic", "_body_parts"),
    "    ∂F_cable/∂v_b (cable residuals)": ("dynamic", "_end_data_sensitivity"),
    "    end-force derivatives": ("dynamic", "_force_sensitivity"),
    "    body rhs derivatives": ("linear", "rhs_jacobian"),
    "    attachment kinematics derivatives": ("linear", "attachment_jacobian"),
    "coupled residuals (TS)": ("dynamic", "ifunction"),
}


def profile(prep, x0, window: float) -> dict:
    """Per-step CPU [s] of every part over one run of ``window`` seconds: each part's
    calls timed by a wrapper (two clock reads per call), inclusive of the parts inside."""
    from buoy import linear

    integ, dyn = prep.integ, prep.dynamic
    owners = {"dynamic": dyn, "backend": dyn.cable.implicit_backend, "linear": linear}
    acc = {k: [0.0, 0.0] for k in PARTS}
    saved = []
    for k, (o, attr) in PARTS.items():
        obj = owners[o]
        saved.append((obj, attr, obj.__dict__.get(attr) if o != "linear" else getattr(obj, attr)))
        setattr(obj, attr, bi._Timed(getattr(obj, attr), acc[k]))
    integ.step_count = integ.jacobian_builds = 0
    integ._jac_step = None  # the step count restarts: a kept Jacobian's age with it
    ev0 = bi._events()
    try:
        c0 = time.process_time()
        integ.run(x0, 0.0, [window])
        step = time.process_time() - c0
    finally:
        for obj, attr, old in saved:
            if old is None:
                delattr(obj, attr)
            else:
                setattr(obj, attr, old)
    ev1 = bi._events()
    n = max(integ.step_count, 1)
    out = {k: v[1] / n for k, v in acc.items()}
    out["LU (wall, PETSc log)"] = (
        sum(ev1[e]["time"] - ev0[e]["time"] for e in ("MatLUFactorNum", "MatSolve")) / n
    )
    out["step"] = step / n
    out["rest: LU, TS, SNES, guards"] = (
        step / n - out["coupled Jacobian"] - out["coupled residuals (TS)"]
    )
    out["steps"] = integ.step_count
    out["jacobians"] = integ.jacobian_builds
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--window", type=float, default=0.4)
    ap.add_argument("--set", action="append", default=[], help="further scene overrides")
    ap.add_argument("--json", type=Path)
    a = ap.parse_args(argv)
    PETSc.Log.begin()
    prep = bi.build("compiled", None, a.set)
    x0 = bi.runner.initial_state(prep, log=lambda *a: None)
    prep.integ.run(x0, 0.0, [2 * prep.integ.dt_nominal])  # warm-up: compilation, first LU
    prep.integ.jacobian_builds = 0
    runs = []
    for _ in range(a.rounds):
        prep.integ.jacobian_builds = 0
        runs.append(profile(prep, x0, a.window))
    med = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
    print(f"{med['steps']:.0f} steps, {med['jacobians'] / med['steps']:.2f} Jacobians per step")
    print("| part | CPU per step [ms] |\n|---|---|")
    for k, v in med.items():
        if k not in ("steps", "jacobians"):
            print(f"| {k} | {v * 1e3:.2f} |")
    if a.json:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps({"rounds": runs, "median": med}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
