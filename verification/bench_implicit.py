"""Cost of an implicit step and of its parts, per backend and LU ordering.

The seed leg (``cases/leg_D0_cyclic.toml``) with an implicit TS type (default BDF2 at a
fixed Δt of 20 ms, P = 4 on 3 + 5 elements, the cheapest 1 % configuration of
docs/performance.md) is prepared once per (backend, ordering) and its statics solved once
per backend; then, round after round in alternating order, the integrator runs
``--window`` seconds of simulated time from the static state.  Per step, in wall time
(``perf_counter``) and CPU time (``process_time``):

* ``step``: the whole step (TS, Newton, guards);
* ``jacobian``: the coupled Jacobian (``CoupledSystem.ijacobian``: cable block, body
  columns and rows);
* ``ifunction``: the residuals the TS asks for;
* ``lu``: PETSc's LU, numeric factorisation plus the triangular solves (from PETSc's
  event log, ``MatLUFactorNum`` and ``MatSolve``; wall time only).

The counts of PETSc's ``MatLUFactorSym`` (symbolic factorisation) and
``MatLUFactorNum`` events are recorded per round and over the integrator's whole life
(its untimed warm-up run included): it factors symbolically once and then only
numerically, the sparsity being kept.

Then the cable system's own Jacobian (assembled into its own matrix) and residual are
timed per backend at the static state, and, on the compiled backend, one numeric LU
factorisation plus one solve of the
coupled Jacobian at the static state is timed per ordering (wall and CPU, 200 calls), with
the nonzeros of the factors.

Usage: ``python -m verification.bench_implicit [--rounds 5] [--window 0.4]
[--orderings nd,rcm] [--json PATH]``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

try:
    import fem_mooring  # noqa: F401
except ImportError:  # running from a source checkout without installation
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from petsc4py import PETSc

from fem_mooring import runner
from fem_mooring.scene import load

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "cases" / "leg_D0_cyclic.toml"
CONFIG = [
    "time.ts_type=bdf",
    "time.dt=0.02",
    "discretisation.degree=4",
    "lines.line1.elements=3",
    "lines.line2.elements=5",
]
EVENTS = ("MatLUFactorSym", "MatLUFactorNum", "MatSolve")


def _clock() -> tuple[float, float]:
    return time.perf_counter(), time.process_time()


class _Timed:
    """A callable adding the wall and CPU time of each call of ``func`` to ``acc``."""

    def __init__(self, func, acc: list):
        self.func, self.acc = func, acc

    def __call__(self, *args):
        t0 = _clock()
        try:
            return self.func(*args)
        finally:
            t1 = _clock()
            self.acc[0] += t1[0] - t0[0]
            self.acc[1] += t1[1] - t0[1]


def _events() -> dict[str, dict]:
    return {e: PETSc.Log.Event(e).getPerfInfo() for e in EVENTS}


def build(backend: str, ordering: str | None, extra: list[str]):
    """The prepared scene of one configuration."""
    sets = [*CONFIG, *extra, f"time.backend={backend!r}"]
    if ordering:
        sets.append(f"time.petsc.pc_factor_mat_ordering_type={ordering!r}")
    return runner.prepare(load(SCENE, sets))


def time_window(prep, x0: np.ndarray, window: float) -> dict:
    """Per-step costs [s] of one run over ``window`` seconds from ``x0``."""
    integ, dyn = prep.integ, prep.dynamic
    integ.step_count = integ.rhs_calls = integ.jacobian_builds = 0
    integ.rhs_time = 0.0
    jac, fun = [0.0, 0.0], [0.0, 0.0]
    dyn.ijacobian = _Timed(type(dyn).ijacobian.__get__(dyn), jac)
    dyn.ifunction = _Timed(type(dyn).ifunction.__get__(dyn), fun)
    ev0 = _events()
    try:
        t0 = _clock()
        integ.run(x0, 0.0, [window])
        t1 = _clock()
    finally:
        del dyn.__dict__["ijacobian"], dyn.__dict__["ifunction"]
    ev1 = _events()
    n = max(integ.step_count, 1)
    lu = sum(ev1[e]["time"] - ev0[e]["time"] for e in ("MatLUFactorNum", "MatSolve"))
    return {
        "steps": integ.step_count,
        "jacobians": integ.jacobian_builds,
        "step_wall": (t1[0] - t0[0]) / n,
        "step_cpu": (t1[1] - t0[1]) / n,
        "jacobian_wall": jac[0] / n,
        "jacobian_cpu": jac[1] / n,
        "ifunction_wall": fun[0] / n,
        "ifunction_cpu": fun[1] / n,
        "lu_wall": lu / n,
        "sym_factorisations": ev1["MatLUFactorSym"]["count"] - ev0["MatLUFactorSym"]["count"],
        "num_factorisations": ev1["MatLUFactorNum"]["count"] - ev0["MatLUFactorNum"]["count"],
    }


def bench(configs: list[tuple[str, str | None]], rounds: int, window: float, extra, log=print):
    """Medians over ``rounds`` alternating rounds of every configuration."""
    PETSc.Log.begin()
    preps = {c: build(*c, extra) for c in configs}
    x0s: dict[str, np.ndarray] = {}
    for (backend, _), prep in preps.items():  # each backend's statics (and balance) once
        if backend not in x0s:
            x0s[backend] = runner.initial_state(prep, log=lambda *a: None)
        elif prep.scene.static_balance:
            prep.dynamic.set_end_data(x0s[backend])
            prep.system.set_balance(x0s[backend][: prep.system.size])
    x0 = x0s[configs[0][0]]
    dt = preps[configs[0]].integ.dt_nominal
    # warm-up, not timed: numba's compilation or cache load, PETSc's first factorisation
    warm = {c: time_window(preps[c], x0, 2 * dt) for c in configs}
    runs: dict[tuple, list[dict]] = {c: [] for c in configs}
    for r in range(rounds):
        order = configs if r % 2 == 0 else configs[::-1]
        for c in order:
            runs[c].append(time_window(preps[c], x0, window))
            log(f"round {r + 1}/{rounds} {c}: {runs[c][-1]['step_wall'] * 1e3:.2f} ms/step")
    out = []
    for c, rs in runs.items():
        rec = {"backend": c[0], "ordering": c[1] or "default (rcm)", "rounds": rounds}
        for k in rs[0]:
            vals = [x[k] for x in rs]
            rec[k] = statistics.median(vals) if k.endswith(("wall", "cpu")) else vals
        for k in ("sym_factorisations", "num_factorisations"):  # the integrator's whole life
            rec[k + "_total"] = warm[c][k] + sum(rec[k])
        out.append(rec)
    return out


def lu_cost(prep, x0: np.ndarray, orderings: list[str], calls: int = 200) -> list[dict]:
    """CPU and wall time [s] of one numeric LU factorisation plus one solve of the coupled
    Jacobian at ``x0`` per ordering (the matrix's state advanced before each, as after a
    Jacobian), and the factor's nonzeros."""
    dyn = prep.dynamic
    P = dyn.create_jacobian()
    dyn.ijacobian(0.0, x0, np.zeros_like(x0), 1.5 / prep.integ.dt_nominal, P)
    b, y = P.createVecLeft(), P.createVecRight()
    b.getArray()[:] = np.sin(np.arange(b.getSize()))
    out = []
    for o in orderings:
        ksp = PETSc.KSP().create(PETSc.COMM_SELF)
        ksp.setType("preonly")
        pc = ksp.getPC()
        pc.setType("lu")
        pc.setFactorOrdering("rcm" if o == "default" else o)  # the integrator's default
        ksp.setOperators(P)
        ksp.solve(b, y)  # symbolic and first numeric factorisation
        t0 = _clock()
        for _ in range(calls):
            P.assemble()
            ksp.setOperators(P)
            ksp.solve(b, y)
        t1 = _clock()
        nz = pc.getFactorMatrix().getInfo()["nz_used"]
        out.append(
            {
                "ordering": o,
                "lu_solve_wall": (t1[0] - t0[0]) / calls,
                "lu_solve_cpu": (t1[1] - t0[1]) / calls,
                "factor_nonzeros": int(nz),
                "matrix_nonzeros": int(P.getInfo()["nz_used"]),
            }
        )
    return out


def cable_parts(preps: dict, x0: np.ndarray, calls: int = 200) -> list[dict]:
    """Per backend, wall and CPU time [s] of the cable system's own Jacobian (into its own
    matrix, assembled) and residual at the static state, and of the coupled residual (the
    fused call where the backend has one, and the Python path), ``calls`` calls each."""
    out = []
    for backend, prep in preps.items():
        s, dyn = prep.system, prep.dynamic
        dyn.set_end_data(x0)
        ib = s.implicit_backend
        xc, zero = x0[: s.size], np.zeros(s.size)
        A, F = ib.create_matrix(), np.zeros(s.size)
        Fc, zc = np.zeros(dyn.size), np.zeros(dyn.size)
        dyn.ifunction(0.0, x0, zc, Fc)  # decides (and builds) the fused residual
        rec = {"backend": backend, "fused": getattr(dyn, "fused_implicit", None) is not None}
        for name, call in (
            ("cable_jacobian", lambda: ib.ijacobian(xc, zero, 75.0, A)),
            ("cable_ifunction", lambda: ib.ifunction(xc, zero, F)),
            ("coupled_ifunction", lambda: dyn.ifunction(0.0, x0, zc, Fc)),
            ("coupled_ifunction_python", lambda: dyn.ifunction_python(0.0, x0, zc, Fc)),
        ):
            call()
            t0 = _clock()
            for _ in range(calls):
                call()
            t1 = _clock()
            rec[name + "_wall"] = (t1[0] - t0[0]) / calls
            rec[name + "_cpu"] = (t1[1] - t0[1]) / calls
        out.append(rec)
    return out


def table(records: list[dict]) -> str:
    cols = ("step", "jacobian", "ifunction")
    head = "| backend | LU ordering | " + " | ".join(f"{c} wall [ms] | {c} CPU [ms]" for c in cols)
    head += " | LU wall [ms] | symbolic / numeric LU factorisations, whole run |"
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in records:
        cells = [r["backend"], r["ordering"]]
        for c in cols:
            cells += [f"{r[c + '_wall'] * 1e3:.2f}", f"{r[c + '_cpu'] * 1e3:.2f}"]
        cells.append(f"{r['lu_wall'] * 1e3:.2f}")
        cells.append(f"{r['sym_factorisations_total']} / {r['num_factorisations_total']}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--window", type=float, default=0.4, help="simulated seconds per round")
    ap.add_argument("--backends", default="dolfinx,compiled")
    ap.add_argument("--orderings", default="", help="LU orderings besides the default")
    ap.add_argument("--set", action="append", default=[], help="further scene overrides")
    ap.add_argument("--json", type=Path)
    a = ap.parse_args(argv)
    configs = [(b, None) for b in a.backends.split(",")]
    for o in filter(None, a.orderings.split(",")):
        configs.append(("compiled", o))
    recs = bench(configs, a.rounds, a.window, a.set)
    print(table(recs))
    preps = {b: build(b, None, a.set) for b in a.backends.split(",")}
    x0 = runner.initial_state(preps["compiled"], log=lambda *a: None)
    parts = cable_parts(preps, x0)
    names = ("cable_jacobian", "cable_ifunction", "coupled_ifunction", "coupled_ifunction_python")
    print(
        "| backend | cable Jacobian | cable residual | coupled residual (fused where used) "
        "| coupled residual, Python path |  (wall / CPU [µs])"
    )
    print("|---|---|---|---|---|")
    for r in parts:
        cells = [f"{r[n + '_wall'] * 1e6:.0f} / {r[n + '_cpu'] * 1e6:.0f}" for n in names]
        fused = "" if r["fused"] else " (Python)"
        print(f"| {r['backend']} | {cells[0]} | {cells[1]} | {cells[2]}{fused} | {cells[3]} |")
    prep = preps["compiled"]
    orders = ["default", *filter(None, a.orderings.split(","))]
    lus = lu_cost(prep, x0, orders)
    print("| LU ordering | factor + solve wall [ms] | CPU [ms] | nonzeros of the factors |")
    print("|---|---|---|---|")
    for r in lus:
        print(
            f"| {r['ordering']} | {r['lu_solve_wall'] * 1e3:.2f} | {r['lu_solve_cpu'] * 1e3:.2f} "
            f"| {r['factor_nonzeros']} (matrix {r['matrix_nonzeros']}) |"
        )
    if a.json:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps({"steps": recs, "lu": lus, "cable": parts}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
