"""The command line's parser: every verb and option with its help and an example."""

from __future__ import annotations

import argparse
from pathlib import Path

EXAMPLES = {
    "run": "fem-mooring run cases/line2_cyclic.toml --out results/line2 --set time.t_end=20 "
    "-ts_type bdf -ts_dt 0.01",
    "check": "fem-mooring check cases/leg_D0_cyclic.toml --set time.cfl=0.4",
    "sweep": "fem-mooring sweep cases/leg_D0_cyclic.toml --grid lines.line2.end.period=2,4,6 "
    "--workers 2 --out results/sweep",
    "verify": "fem-mooring verify mms --degrees 1,2,3 --json results/mms.json",
    "mms": "fem-mooring verify mms --degrees 1,2,3 --elements 2,4,8 --json results/mms.json",
    "extremes": "fem-mooring verify extremes --fast --json results/extremes.json",
    "bench": "fem-mooring bench cable --quick",
    "cable": "fem-mooring bench cable --quick --json results/bench_cable.json",
    "rhs": "fem-mooring bench rhs --rounds 5 --json results/bench_rhs.json",
    "trade": "fem-mooring bench trade --periods 5 --quick --json results/bench_trade.json",
    "scale": "fem-mooring bench scale --legs 1,4,16 --steps 200 --json results/bench_scale.json",
    "identify": "fem-mooring identify results/reproduction/envelope/buoy=D0_period=*/results.h5 "
    "--model quad --periods 4..10 --json results/identify.json",
    "import": "fem-mooring import moordyn tests/data/moordyn/leg.dat --out leg.toml --degree 4",
    "compare": "fem-mooring compare results/cfd.csv results/demo --quantities eta_x,theta",
}


class _Versions(argparse.Action):
    """``--version``: the versions of fem_mooring, DOLFINx, PETSc and petsc4py."""

    def __init__(self, option_strings, dest, **kw):
        super().__init__(option_strings, dest, nargs=0, help=kw.get("help"))

    def __call__(self, parser, namespace, values, option_string=None):
        from .console import versions

        print(versions())
        parser.exit()


def _sub(sub, name: str, help: str, description: str, parents=()):
    return sub.add_parser(
        name,
        help=help,
        description=description,
        epilog="example:\n  " + EXAMPLES[name],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        parents=list(parents),
    )


def _common() -> argparse.ArgumentParser:
    c = argparse.ArgumentParser(add_help=False)
    c.add_argument(
        "--verbose",
        action="store_true",
        help="show the informational log on stderr (the form compiler's build lines)",
    )
    c.add_argument("--quiet", action="store_true", help="no progress display and no log lines")
    return c


def _scene_args(p, sets: bool = True) -> None:
    p.add_argument(
        "scene",
        type=Path,
        help="the scene file (TOML; docs/scenes.md), e.g. cases/line2_cyclic.toml",
    )
    if sets:
        p.add_argument(
            "--set",
            action="append",
            default=[],
            metavar="KEY=VALUE",
            help="override a scene field, e.g. --set time.t_end=20 (repeatable)",
        )


def _options_arg(p) -> None:
    p.add_argument(
        "--allow-unused-options",
        action="store_true",
        help="warn about PETSc options PETSc reads nowhere in this run instead of refusing them",
    )


def parser() -> argparse.ArgumentParser:
    """The ``fem-mooring`` argument parser (PETSc options are split off before it)."""
    p = argparse.ArgumentParser(
        prog="fem-mooring",
        description="Finite-element (DG) mooring-cable dynamics with FEniCSx and PETSc TS: "
        "run, check, sweep, verify and benchmark scenes.  PETSc options (single dash, "
        "e.g. -ts_type bdf -ts_dt 0.01) pass through to PETSc after validation.  Exit "
        "codes: 0 success, 2 bad input, 3 numerical failure, 128 + N stopped by signal N.",
        epilog="example:\n  " + EXAMPLES["run"],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--version", action=_Versions, help="print the versions and exit")
    sub = p.add_subparsers(dest="cmd", required=True, metavar="VERB")
    common = _common()
    for add in (_run, _check, _sweep, _verify, _bench, _import):
        add(sub, common)
    from .cli_identify import add_parsers

    add_parsers(sub, _sub, common)  # identify, compare (paper §6.3)
    from .cfd.cli import add_parsers as add_cfd

    add_cfd(sub, _sub, common)  # cfd case, cfd run (docs/cfd.md)
    return p


def _run(sub, common) -> None:
    """The ``run`` verb."""
    r = _sub(
        sub,
        "run",
        "run a scene",
        "Solve the statics, integrate in time and write "
        "results.h5, summary.json, figures and VTK shapes to OUT.  PETSc options (single "
        "dash) are validated first.  Exit codes: 0 done, 2 bad input, 3 numerical failure "
        "(the results so far are kept).",
        [common],
    )
    _scene_args(r)
    r.add_argument(
        "--out", type=Path, required=True, help="the output directory, e.g. --out results/line2"
    )
    r.add_argument(
        "--window",
        type=float,
        default=None,
        help="summary statistics over the last WINDOW seconds [s], e.g. --window 25",
    )
    r.add_argument(
        "--json",
        action="store_true",
        help="print summary.json on stdout instead of the summary table (log lines go to stderr)",
    )
    _options_arg(r)
    g = r.add_mutually_exclusive_group()
    g.add_argument(
        "--restart",
        type=Path,
        default=None,
        metavar="CHECKPOINT",
        help="continue from a checkpoint file, e.g. --restart results/leg/checkpoint.h5",
    )
    g.add_argument(
        "--resume",
        action="store_true",
        help="continue from OUT/checkpoint.h5 if it exists, else start afresh",
    )


def _check(sub, common) -> None:
    """The ``check`` verb."""
    k = _sub(
        sub,
        "check",
        "validate a scene and build its system; no time steps",
        "Validate the scene and the PETSc options, build the lines, bodies and "
        "integrator; exit 0 or 2.",
        [common],
    )
    _scene_args(k)
    k.add_argument(
        "--no-build",
        action="store_true",
        help="validate only: the scene and the integrator's options, no finite-element system",
    )
    _options_arg(k)


def _import(sub, common) -> None:
    """The ``import`` verb."""
    m = _sub(
        sub,
        "import",
        "convert another code's input file into a scene",
        "Convert a MoorDyn v2 input file into a scene file, with a comment per field "
        'naming its source (docs/scenes.md, "MoorDyn input files").  What has no '
        "counterpart is refused with one line each and exit code 2; nothing is written then.",
        [common],
    )
    m.add_argument(
        "format", choices=("moordyn",), help="the input's format, e.g. moordyn (MoorDyn v2)"
    )
    m.add_argument("input", type=Path, help="the input file, e.g. lines.dat")
    m.add_argument(
        "--out", type=Path, required=True, help="the scene file to write, e.g. cases/imported.toml"
    )
    m.add_argument(
        "--degree",
        type=int,
        default=4,
        help="the scene's degree P: N segments → N/P elements, e.g. --degree 4",
    )
    m.add_argument(
        "--t-end",
        type=float,
        default=10.0,
        help="the scene's end time [s] (default 10), e.g. --t-end 50",
    )


def _sweep(sub, common) -> None:
    """The ``sweep`` verb."""
    w = _sub(
        sub,
        "sweep",
        "run the product of parameter grids",
        "Run one scene per point of the product of the grids (resumable); write OUT/envelope.csv.",
        [common],
    )
    _scene_args(w)
    w.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="KEY=V1,V2,...",
        help="a scene field and its values (repeatable: the product is run), "
        "e.g. --grid bodies.0.buoy=D0,D2",
    )
    w.add_argument("--workers", type=int, default=1, help="runs in parallel, e.g. --workers 2")
    w.add_argument(
        "--executor",
        choices=("process", "mpi"),
        default="process",
        help="worker processes, or mpi4py.futures, e.g. --executor mpi",
    )
    w.add_argument(
        "--out", type=Path, required=True, help="the output directory, e.g. --out results/sweep"
    )


def _verify(sub, common) -> None:
    """The ``verify`` verb and its studies."""
    v = _sub(
        sub,
        "verify",
        "verification studies",
        "Manufactured-solution convergence and the stability matrix.",
        [common],
    )
    vs = v.add_subparsers(dest="study", required=True, metavar="STUDY")
    m = _sub(
        vs,
        "mms",
        "manufactured-solution convergence study",
        "Errors and observed orders of every cable term (docs/verification.md).",
        [common],
    )
    m.add_argument(
        "--degrees", default="1,2,3,4,5,6", help="polynomial degrees P, e.g. --degrees 1,2,3"
    )
    m.add_argument(
        "--elements", default="2,4,8,16,32", help="element counts, e.g. --elements 4,8,16"
    )
    m.add_argument("--cases", default="", help="only these cases, e.g. --cases drag,seabed")
    m.add_argument("--temporal", action="store_true", help="also the time-order study")
    m.add_argument(
        "--json",
        type=Path,
        default=None,
        help="write the records to this file, e.g. --json results/mms.json",
    )
    x = _sub(
        vs,
        "extremes",
        "stability matrix at the extremes (docs/stability.md)",
        "Run the stability matrix: every extreme regime must be detected.",
        [common],
    )
    x.add_argument("--fast", action="store_true", help="the fast subset of the test suite")
    x.add_argument(
        "--only", default="", help="only cells whose group or label contain TEXT, e.g. --only snap"
    )
    x.add_argument(
        "--json",
        type=Path,
        default=None,
        help="write the matrix to this file, e.g. --json results/extremes.json",
    )
    x.add_argument(
        "--markdown",
        type=Path,
        default=None,
        help="write the table to this file, e.g. --markdown results/extremes.md",
    )


def _bench(sub, common) -> None:
    """The ``bench`` verb and its benchmarks."""
    b = _sub(sub, "bench", "benchmarks", "Timed benchmarks (docs/benchmarks.md).", [common])
    bs = b.add_subparsers(dest="bench", required=True, metavar="BENCH")
    c = _sub(
        bs,
        "cable",
        "Line 2 alone, cyclic fairlead, 50 s",
        "Wall time of Line 2 alone per integrator.",
        [common],
    )
    c.add_argument("--quick", action="store_true", help="a short run")
    c.add_argument(
        "--json",
        type=Path,
        default=None,
        help="write the results to this file, e.g. --json results/bench_cable.json",
    )
    r = _sub(
        bs,
        "rhs",
        "right-hand side and explicit step per backend",
        "Median wall and CPU time of one coupled right-hand side and one explicit step, "
        "for each evaluation backend (time.backend; docs/performance.md).",
        [common],
    )
    r.add_argument(
        "--scenes",
        default="leg_D0_cyclic.toml,line2_cyclic.toml",
        help="scene files under cases/, e.g. --scenes leg_D0_cyclic.toml",
    )
    r.add_argument("--rounds", type=int, default=5, help="timed rounds, e.g. --rounds 5")
    r.add_argument(
        "--json",
        type=Path,
        default=None,
        help="write the results to this file, e.g. --json results/bench_rhs.json",
    )
    t = _sub(
        bs,
        "trade",
        "work-precision of the seed leg, side by side with MoorDyn",
        "Error against a reference versus wall time (docs/performance.md).",
        [common],
    )
    t.add_argument("--periods", default="5,4", help="fairlead periods T_p [s], e.g. --periods 5,4")
    t.add_argument(
        "--repeats", type=int, default=3, help="timed runs per configuration, e.g. --repeats 3"
    )
    t.add_argument("--quick", action="store_true", help="a short study")
    t.add_argument(
        "--json",
        type=Path,
        default=None,
        help="write the results to this file, e.g. --json results/bench_trade.json",
    )
    t.add_argument("--resume", action="store_true", help="run only the configurations --json lacks")
    _bench_scale(bs, common)


def _bench_scale(bs, common) -> None:
    """``bench scale``: cost per dof-step of k copies of the seed leg in one system."""
    s = _sub(
        bs,
        "scale",
        "cost per dof-step of k independent copies of the seed leg",
        "Median wall and CPU time of a fixed number of explicit steps of k independent "
        "copies of the seed leg in one system, per dof and step, with the build and the "
        "statics timed apart (docs/benchmarks.md).  --legs 1,4 takes well under a minute "
        "(plus the form compilation on a first run); 64 legs take a few minutes (a first "
        "build of their forms compiles 128 lines: 80 s on 2 cores).",
        [common],
    )
    s.add_argument(
        "--legs",
        default="1,4,16,64",
        help="numbers of copies of the seed leg, e.g. --legs 1,4,16,64",
    )
    s.add_argument("--steps", type=int, default=200, help="timed steps per run, e.g. --steps 200")
    s.add_argument(
        "--backend",
        choices=("dolfinx", "compiled"),
        default="compiled",
        help="the right-hand side's evaluation (time.backend; default the project's "
        "default, compiled), e.g. --backend dolfinx",
    )
    s.add_argument("--repeats", type=int, default=3, help="timed runs per k, e.g. --repeats 3")
    s.add_argument(
        "--json",
        type=Path,
        default=None,
        help="write the results to this file, e.g. --json results/bench_scale.json",
    )
