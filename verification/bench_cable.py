"""Cost and accuracy of the cable solver on the seed's Line 2 over P × N × integrator.

Line 2 alone: 181.77 m of polyester (γ0 = 4.9 kg/m, d = 0.08 m, ρ_c = 1362 kg/m³, the
polynomial law of paper Table 1 with ξ = 2.38e3 N s; gravity, normal added mass C_Mn = 1,
drag C_Dn = 1, C_Dt = 0.1) from B = (20, 0, −35) m (fixed) to the fairlead C = (200, 0, −5) m
moving on a 0.5 m circle in the x–z plane with period T_p = 5 s (2-period cosine ramp), in
90 m of still water.  Each case solves the static equilibrium, then integrates to ``t_end``:

* ``ssp``: PETSc SSP RK3 (4 stages) with Δt from CFL 0.5, re-evaluated every step;
* ``bdf``: PETSc BDF (order 2) with a **fixed** Δt (0.01 s by default), Newton with LU.

Reported per case: dofs, steps, RHS (or IFunction) calls, wall time (``perf_counter``)
and CPU time (``process_time``) of the integration (output excluded), time per step and
per call, the time spent in the DOLFINx vector and matrix assembly
(``fem_mooring.compat.assemble_vector`` / ``assemble_matrix`` timed during the run) against
the rest (PETSc TS, NumPy work, Python), a cross-check of the assembly share from a loop of
bare ``CableSystem.rhs`` calls against a loop of the bare assembly calls on
the final state, and the range of the fairlead tension over the last five periods.
The cases run on the ``dolfinx`` backend, whose assembly this split measures
(``fem-mooring bench rhs`` compares the backends).

Usage: ``python3 -m verification.bench_cable --json results/bench_cable.json [--quick]``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

try:
    import fem_mooring  # noqa: F401
except ImportError:  # running from a source checkout without installation
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from fem_mooring import compat
from fem_mooring.ends import circle_motion
from fem_mooring.laws import make_law
from fem_mooring.line import EndSpec, LineSpec
from fem_mooring.statics import StaticSolver
from fem_mooring.system import CableSystem, Environment
from fem_mooring.timestepping import Integrator
from fem_mooring.ts_setup import EXPLICIT_TYPES

# --- the case ---------------------------------------------------------------------------

LENGTH = 181.77  # unstretched length [m]
GAMMA0 = 4.9  # mass per unstretched length [kg/m]
DIAMETER = 0.08  # [m]
DENSITY = 1362.0  # material density [kg/m^3]
COEFFICIENTS = (5.8238e6, -66.701e6, 1006.6e6, -1294.2e6, 13367e6)  # C1..C5 [N]
DAMPING = 2.38e3  # internal damping ξ [N s]
ANCHOR = (20.0, 0.0, -35.0)  # B [m]
FAIRLEAD = (200.0, 0.0, -5.0)  # C [m]
AMPLITUDE = 0.5  # fairlead circle radius [m]
PERIOD = 5.0  # fairlead period T_p [s]
RAMP_PERIODS = 2.0
DEPTH = 90.0  # [m]
TERMS = {"gravity": {}, "added_mass": {"cmn": 1.0}, "drag": {"cdn": 1.0, "cdt": 0.1}}

CFL = 0.5  # CFL number of the explicit integrator
DT_IMPLICIT = 0.01  # fixed step of the implicit integrator [s]
SAMPLES_PER_PERIOD = 100  # fairlead-tension output rate
RANGE_PERIODS = 5  # the tension range is taken over the last RANGE_PERIODS periods
LOOP_CALLS = 200  # calls of the RHS / assembly cross-check loops

QUICK = {"degrees": (4,), "elements": (10,), "integrators": ("ssp",), "t_end": 10.0}


def build(degree: int, elements: int) -> CableSystem:
    """The cable system of Line 2 with polynomial degree ``degree`` and ``elements`` elements."""
    law = make_law("polynomial", coefficients=COEFFICIENTS, damping=DAMPING)
    c = np.array(FAIRLEAD)
    spec = LineSpec(
        name="line2",
        length=LENGTH,
        elements=elements,
        law=law,
        gamma0=GAMMA0,
        diameter=DIAMETER,
        density=DENSITY,
        terms={k: dict(v) for k, v in TERMS.items()},
        start=EndSpec("fixed", position=np.array(ANCHOR)),
        end=EndSpec(
            "motion",
            position=c,
            motion=circle_motion(c, AMPLITUDE, PERIOD, ramp_periods=RAMP_PERIODS),
        ),
    )
    return CableSystem(  # the assembler's share is what this study measures: DOLFINx's
        [spec], degree=degree, env=Environment(g=9.81, rho=1025.0, depth=DEPTH), backend="dolfinx"
    )


# --- timing ----------------------------------------------------------------------------


class AssemblyTimer:
    """Times every ``compat.assemble_vector`` and ``compat.assemble_matrix`` call while active.

    The project calls assembly only through :mod:`fem_mooring.compat`, so replacing the two
    module attributes for the duration of a ``with`` block captures the RHS, the IFunction
    and the Jacobian assembly of the integrator.  Set ``paused`` to exclude calls (output).

    Attributes:
        vector_time: seconds in vector assembly.  vector_calls: number of those calls.
        matrix_time: seconds in matrix assembly.  matrix_calls: number of those calls.
    """

    def __init__(self):
        self.vector_time = self.matrix_time = 0.0
        self.vector_calls = self.matrix_calls = 0
        self.paused = False
        self._saved = None

    def _wrap(self, fn: Callable, kind: str) -> Callable:
        def timed(*args, **kwargs):
            if self.paused:
                return fn(*args, **kwargs)
            t0 = time.perf_counter()
            out = fn(*args, **kwargs)
            elapsed = time.perf_counter() - t0
            if kind == "vector":
                self.vector_time += elapsed
                self.vector_calls += 1
            else:
                self.matrix_time += elapsed
                self.matrix_calls += 1
            return out

        return timed

    def __enter__(self) -> AssemblyTimer:
        self._saved = (compat.assemble_vector, compat.assemble_matrix)
        compat.assemble_vector = self._wrap(self._saved[0], "vector")
        compat.assemble_matrix = self._wrap(self._saved[1], "matrix")
        return self

    def __exit__(self, *exc) -> None:
        compat.assemble_vector, compat.assemble_matrix = self._saved

    @property
    def total(self) -> float:
        """Seconds in vector and matrix assembly."""
        return self.vector_time + self.matrix_time


def fairlead_tension(system: CableSystem, t: float, x: np.ndarray, scratch: np.ndarray) -> float:
    """Tension at the fairlead (s = L) [N], strain rate evaluated at the state ``x``.

    ``CableSystem.end_tension`` takes the strain rate of the viscous term from the last RHS
    evaluation; one RHS call at (t, x) first makes it that of ``x`` for every integrator.
    """
    system.rhs(t, x, scratch)
    return system.end_tension(0, 1, x)


def loop_split(system: CableSystem, t: float, x: np.ndarray, calls: int = LOOP_CALLS):
    """Mean time of one ``system.rhs`` call and of its bare assembly calls [s].

    Both loops run on the same state; the assembly loop makes the same ``assemble_vector``
    calls as one RHS (two for a viscous law, one otherwise).
    """
    out = np.empty(system.size)
    system.rhs(t, x, out)
    t0 = time.perf_counter()
    for _ in range(calls):
        system.rhs(t, x, out)
    t_rhs = (time.perf_counter() - t0) / calls
    if system.viscous:
        pairs = [(system.b, system.form_q), (system.b2, system.form_rv)]
    else:
        pairs = [(system.b, system.form_all)]
    t0 = time.perf_counter()
    for _ in range(calls):
        for b, form in pairs:
            compat.assemble_vector(b, form)
    t_asm = (time.perf_counter() - t0) / calls
    return t_rhs, t_asm


# --- one case --------------------------------------------------------------------------


def bench_case(
    degree: int,
    elements: int,
    integrator: str,
    t_end: float,
    *,
    repeats: int = 1,
    dt_implicit: float = DT_IMPLICIT,
) -> dict:
    """Static solve and ``t_end`` seconds of dynamics of Line 2 for one P, N and integrator.

    Args:
        degree: polynomial degree P.
        elements: number of elements N.
        integrator: PETSc TS type (``ssp`` with CFL control; an implicit type such as ``bdf``
            with the fixed step ``dt_implicit``).
        t_end: end time [s].
        repeats: the dynamics is run this many times from the static state; timings are the
            fastest run's.
        dt_implicit: fixed step of implicit integrators [s].

    Returns:
        The case record (see :func:`run`).
    """
    t0 = time.perf_counter()
    system = build(degree, elements)
    t_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    x_static = StaticSolver(system).solve()
    t_static = time.perf_counter() - t0
    explicit = integrator in EXPLICIT_TYPES
    n_out = max(1, int(round(t_end / PERIOD * SAMPLES_PER_PERIOD)))
    out_times = np.linspace(0.0, t_end, n_out + 1)[1:]
    scratch = np.empty(system.size)
    best = None
    for _ in range(max(1, int(repeats))):
        if explicit:
            integ = Integrator(system, ts_type=integrator, cfl=CFL)
        else:
            integ = Integrator(system, ts_type=integrator, dt=dt_implicit)
        times, tension = [], []
        timer = AssemblyTimer()
        output_time = output_cpu = 0.0

        def record(t, x, timer=timer, times=times, tension=tension):
            nonlocal output_time, output_cpu
            c0, p0 = time.perf_counter(), time.process_time()
            timer.paused = True
            times.append(t)
            tension.append(fairlead_tension(system, t, x, scratch))
            timer.paused = False
            output_time += time.perf_counter() - c0
            output_cpu += time.process_time() - p0

        with timer:
            w0, p0 = time.perf_counter(), time.process_time()
            x_end = integ.run(x_static, 0.0, out_times, callback=record)
            wall = time.perf_counter() - w0 - output_time
            cpu = time.process_time() - p0 - output_cpu
        if best is None or wall < best["wall"]:
            best = {
                "wall": wall,
                "cpu": cpu,
                "integ": integ,
                "timer": timer,
                "times": np.array(times),
                "tension": np.array(tension),
                "x_end": x_end,
                "output": output_time,
            }
    integ, timer = best["integ"], best["timer"]
    wall, steps, calls = best["wall"], integ.steps, integ.rhs_calls
    # the Integrator's own RHS/IFunction timer; where it does not time the IFunction
    # (rhs_time stays 0), each IFunction is one residual assembly, timed here instead
    rhs_source = "integrator" if integ.rhs_time > 0.0 else "residual assembly"
    rhs_time = integ.rhs_time if integ.rhs_time > 0.0 else timer.vector_time
    t_rhs_loop, t_asm_loop = loop_split(system, t_end, best["x_end"])
    times, tension = best["times"], best["tension"]
    t_from = max(0.0, t_end - RANGE_PERIODS * PERIOD)
    window = times >= t_from - 1e-9
    return {
        "degree": degree,
        "elements": elements,
        "integrator": integ.ts_type,
        "step_control": f"CFL {CFL}" if explicit else f"fixed dt {dt_implicit} s",
        "dofs": system.size,
        "t_end_s": t_end,
        "build_time_s": t_build,
        "static_time_s": t_static,
        "steps": steps,
        "rhs_calls": calls,
        "mean_dt_s": t_end / steps,
        "wall_time_s": wall,
        "cpu_time_s": best["cpu"],
        "output_time_s": best["output"],
        "time_per_step_s": wall / steps,
        "cpu_time_per_step_s": best["cpu"] / steps,
        "time_per_rhs_s": rhs_time / calls,
        "rhs_time_source": rhs_source,
        "vector_assembly_time_s": timer.vector_time,
        "vector_assembly_calls": timer.vector_calls,
        "matrix_assembly_time_s": timer.matrix_time,
        "matrix_assembly_calls": timer.matrix_calls,
        "assembly_time_s": timer.total,
        "rest_time_s": wall - timer.total,
        "assembly_fraction": timer.total / wall,
        "loop_rhs_time_s": t_rhs_loop,
        "loop_assembly_time_s": t_asm_loop,
        "loop_assembly_fraction": t_asm_loop / t_rhs_loop,
        "tension_window_s": [float(times[window][0]), float(times[window][-1])],
        "tension_min_N": float(tension[window].min()),
        "tension_max_N": float(tension[window].max()),
        "tension_range_N": float(tension[window].max() - tension[window].min()),
        "tension_static_N": float(tension[0]),
    }


# --- the study -------------------------------------------------------------------------


def environment() -> dict:
    """Versions and machine of the run."""
    import dolfinx
    import petsc4py

    return {
        "dolfinx": dolfinx.__version__,
        "petsc4py": petsc4py.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
    }


def run(
    degrees: Iterable[int] = (2, 4, 6),
    elements: Iterable[int] = (5, 10, 20),
    integrators: Iterable[str] = ("ssp", "bdf"),
    t_end: float = 50.0,
    repeats: int = 1,
    *,
    dt_implicit: float = DT_IMPLICIT,
    progress: Callable[[dict], None] | None = None,
) -> dict:
    """Run every P × N × integrator case.

    Args:
        degrees: polynomial degrees P.
        elements: element counts N.
        integrators: PETSc TS types (``ssp`` explicit with CFL 0.5, ``bdf`` implicit with a
            fixed step).
        t_end: simulated time per case [s].
        repeats: runs per case; timings are the fastest.
        dt_implicit: fixed step of the implicit integrators [s].
        progress: optional callable receiving each case record when it is done.

    Returns:
        ``{"case": ..., "environment": ..., "records": [...]}``; each record has ``degree``,
        ``elements``, ``integrator``, ``step_control``, ``dofs``, ``steps``, ``rhs_calls``,
        ``wall_time_s`` and ``cpu_time_s`` (integration only), ``time_per_step_s``,
        ``cpu_time_per_step_s``, ``time_per_rhs_s``,
        ``assembly_time_s``, ``rest_time_s``, ``assembly_fraction``,
        ``vector_assembly_*``/``matrix_assembly_*`` (time [s] and calls), the loop cross-check
        ``loop_rhs_time_s``, ``loop_assembly_time_s``, and the fairlead tension
        ``tension_min_N``, ``tension_max_N``, ``tension_range_N`` over ``tension_window_s``.
    """
    records = []
    for p in degrees:
        for n in elements:
            for integ in integrators:
                rec = bench_case(p, n, integ, t_end, repeats=repeats, dt_implicit=dt_implicit)
                records.append(rec)
                if progress:
                    progress(rec)
    case = {
        "line": "Line 2 (polyester)",
        "length_m": LENGTH,
        "gamma0_kg_m": GAMMA0,
        "diameter_m": DIAMETER,
        "density_kg_m3": DENSITY,
        "coefficients_N": list(COEFFICIENTS),
        "damping_N_s": DAMPING,
        "anchor_m": list(ANCHOR),
        "fairlead_m": list(FAIRLEAD),
        "amplitude_m": AMPLITUDE,
        "period_s": PERIOD,
        "ramp_periods": RAMP_PERIODS,
        "depth_m": DEPTH,
        "terms": TERMS,
        "t_end_s": t_end,
        "cfl": CFL,
        "dt_implicit_s": dt_implicit,
        "repeats": repeats,
        "tension_range_periods": RANGE_PERIODS,
    }
    return {"case": case, "environment": environment(), "records": records}


HEADER = (
    f"{'P':>2} {'N':>3} {'TS':>4} {'dofs':>5} {'steps':>7} {'wall s':>8} {'CPU s':>8} "
    f"{'us/step':>8} "
    f"{'us/rhs':>7} {'asm %':>6} {'loop %':>6} {'Tmin kN':>8} {'Tmax kN':>8} {'range kN':>8}"
)


def format_row(r: dict) -> str:
    """One table row of a case record."""
    return (
        f"{r['degree']:>2} {r['elements']:>3} {r['integrator']:>4} {r['dofs']:>5} "
        f"{r['steps']:>7} {r['wall_time_s']:>8.2f} {r['cpu_time_s']:>8.2f} "
        f"{r['time_per_step_s'] * 1e6:>8.1f} "
        f"{r['time_per_rhs_s'] * 1e6:>7.1f} {100 * r['assembly_fraction']:>6.1f} "
        f"{100 * r['loop_assembly_fraction']:>6.1f} {r['tension_min_N'] / 1e3:>8.3f} "
        f"{r['tension_max_N'] / 1e3:>8.3f} {r['tension_range_N'] / 1e3:>8.3f}"
    )


def format_table(result: dict) -> str:
    """The readable table of a :func:`run` result."""
    c = result["case"]
    lines = [
        f"Line 2, t_end = {c['t_end_s']} s; ssp: CFL {c['cfl']}; bdf: fixed dt "
        f"{c['dt_implicit_s']} s; tension at C over the last {c['tension_range_periods']} "
        "periods",
        "us/rhs: one RHS (ssp) or IFunction (bdf) call, see rhs_time_source in the JSON; "
        "asm %: share of the integration wall time in DOLFINx vector + matrix assembly; "
        "loop %: assembly share of one bare RHS call",
        HEADER,
    ]
    lines += [format_row(r) for r in result["records"]]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Command line: run the study, print the table, write JSON."""
    ap = argparse.ArgumentParser(
        prog="python3 -m verification.bench_cable",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("--json", type=Path, help="write the records to this JSON file")
    ap.add_argument(
        "--quick", action="store_true", help="reduced set: P = 4, N = 10, ssp, t_end = 10 s"
    )
    ap.add_argument("--degrees", type=int, nargs="+", help="polynomial degrees P")
    ap.add_argument("--elements", type=int, nargs="+", help="element counts N")
    ap.add_argument("--integrators", nargs="+", help="TS types (ssp, bdf, ...)")
    ap.add_argument("--t-end", type=float, help="simulated time [s] (default 50, quick 10)")
    ap.add_argument("--repeats", type=int, default=1, help="runs per case (fastest kept)")
    ap.add_argument(
        "--dt-implicit",
        type=float,
        default=DT_IMPLICIT,
        help=f"fixed step of implicit integrators [s] (default {DT_IMPLICIT})",
    )
    args = ap.parse_args(argv)
    cfg = (
        dict(QUICK)
        if args.quick
        else {
            "degrees": (2, 4, 6),
            "elements": (5, 10, 20),
            "integrators": ("ssp", "bdf"),
            "t_end": 50.0,
        }
    )
    for key in ("degrees", "elements", "integrators", "t_end"):
        val = getattr(args, key)
        if val is not None:
            cfg[key] = tuple(val) if isinstance(val, list) else val
    print(HEADER, flush=True)
    result = run(
        cfg["degrees"],
        cfg["elements"],
        cfg["integrators"],
        cfg["t_end"],
        args.repeats,
        dt_implicit=args.dt_implicit,
        progress=lambda r: print(format_row(r), flush=True),
    )
    print()
    print(format_table(result))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=2) + "\n")
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
