"""The ``fem-mooring`` command.

    fem-mooring run SCENE.toml [--set key=value ...] --out DIR [--restart CKPT | --resume]
                    [PETSc options]
    fem-mooring check SCENE.toml [--set key=value ...] [--no-build] [PETSc options]
    fem-mooring sweep SCENE.toml --grid key=v1,v2 [--grid ...] --workers N --out DIR
    fem-mooring verify mms [--degrees 1,2,3] [--elements 2,4,8,16] [--cases a,b]
                           [--temporal] [--json PATH]
    fem-mooring verify extremes [--fast] [--only TEXT] [--json PATH] [--markdown PATH]
    fem-mooring bench cable [--quick] [--json PATH]
    fem-mooring bench rhs [--scenes A,B] [--rounds 5] [--json PATH]
    fem-mooring bench trade [--periods 5,4] [--repeats 3] [--quick] [--json PATH] [--resume]

PETSc options (single dash: ``-ts_type bdf -ts_dt 0.01 -snes_monitor``) pass through to
PETSc unchanged.  Exit codes: 0 success, 2 bad input (one line naming the field),
3 numerical failure (results written so far are kept), 128 + N when ``run`` is stopped by
signal N (Ctrl-C: 130, SIGTERM: 143; the results so far are written, marked incomplete,
and a checkpoint at the last output time when checkpoints are on).

``check`` does what ``run`` does before the statics and can reject input: it loads and
validates the scene, builds the lines, bodies and integrator (``--no-build``: validation
and the integrator's options only), and exits 0 or 2.  ``run --restart DIR/checkpoint.h5``
continues a checkpointed run; ``--resume`` does so from ``OUT/checkpoint.h5`` when it
exists and starts afresh otherwise.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
from pathlib import Path

from .errors import NumericalFailure, SceneError


def _split_petsc(argv: list[str]) -> tuple[list[str], list[str]]:
    """Separate PETSc's single-dash options (and their values) from ours."""
    ours, petsc = [], []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a.startswith("-") and not a.startswith("--") and len(a) > 1 and not _number(a):
            petsc.append(a)
            if i + 1 < len(argv) and (not argv[i + 1].startswith("-") or _number(argv[i + 1])):
                petsc.append(argv[i + 1])
                i += 1
        else:
            ours.append(a)
        i += 1
    return ours, petsc


def _number(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


def _ints(text: str) -> list[int]:
    try:
        return [int(v) for v in text.split(",") if v]
    except ValueError:
        raise SceneError(
            "--degrees/--elements", f"expected integers like 1,2,3, got {text!r}"
        ) from None


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="fem-mooring", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run a scene")
    r.add_argument("scene", type=Path)
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    r.add_argument("--out", type=Path, required=True)
    r.add_argument(
        "--window",
        type=float,
        default=None,
        help="summary statistics over the last WINDOW seconds [s]",
    )
    g = r.add_mutually_exclusive_group()
    g.add_argument("--restart", type=Path, default=None, metavar="CHECKPOINT")
    g.add_argument("--resume", action="store_true", help="restart from OUT/checkpoint.h5")
    k = sub.add_parser("check", help="validate a scene and build its system; no time steps")
    k.add_argument("scene", type=Path)
    k.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    k.add_argument(
        "--no-build", action="store_true", help="validate only (no finite-element system)"
    )
    w = sub.add_parser("sweep", help="run the product of parameter grids")
    w.add_argument("scene", type=Path)
    w.add_argument("--grid", action="append", default=[], metavar="KEY=V1,V2,...")
    w.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    w.add_argument("--workers", type=int, default=1)
    w.add_argument("--executor", choices=("process", "mpi"), default="process")
    w.add_argument("--out", type=Path, required=True)
    v = sub.add_parser("verify", help="verification studies")
    vs = v.add_subparsers(dest="study", required=True)
    m = vs.add_parser("mms", help="manufactured-solution convergence study")
    m.add_argument("--degrees", default="1,2,3,4,5,6")
    m.add_argument("--elements", default="2,4,8,16,32")
    m.add_argument("--cases", default="")
    m.add_argument("--temporal", action="store_true", help="also the time-order study")
    m.add_argument("--json", type=Path, default=None)
    x = vs.add_parser("extremes", help="stability matrix at the extremes (docs/stability.md)")
    x.add_argument("--fast", action="store_true", help="the fast subset of the test suite")
    x.add_argument("--only", default="", help="only cells whose group or label contain TEXT")
    x.add_argument("--json", type=Path, default=None)
    x.add_argument("--markdown", type=Path, default=None)
    b = sub.add_parser("bench", help="benchmarks")
    bs = b.add_subparsers(dest="bench", required=True)
    c = bs.add_parser("cable", help="Line 2 alone, cyclic fairlead, 50 s")
    c.add_argument("--quick", action="store_true")
    c.add_argument("--json", type=Path, default=None)
    r = bs.add_parser("rhs", help="right-hand side and explicit step per backend")
    r.add_argument("--scenes", default="leg_D0_cyclic.toml,line2_cyclic.toml")
    r.add_argument("--rounds", type=int, default=5)
    r.add_argument("--json", type=Path, default=None)
    t = bs.add_parser("trade", help="work-precision of the seed leg, side by side with MoorDyn")
    t.add_argument("--periods", default="5,4", help="fairlead periods T_p [s]")
    t.add_argument("--repeats", type=int, default=3, help="timed runs per configuration")
    t.add_argument("--quick", action="store_true")
    t.add_argument("--json", type=Path, default=None)
    t.add_argument("--resume", action="store_true", help="run only the configurations --json lacks")
    return p


class Stopped(KeyboardInterrupt):
    """A signal asked the run to stop (raised by the SIGTERM handler of ``run``)."""

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(signal.Signals(signum).name)


def _stop_on_sigterm() -> None:
    """SIGTERM ends ``run`` like Ctrl-C: through the runner, which keeps the results."""

    def handler(signum, frame):
        raise Stopped(signum)

    signal.signal(signal.SIGTERM, handler)


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    argv = sys.argv[1:] if argv is None else argv
    ours, petsc = _split_petsc(argv)
    args = _parser().parse_args(ours)
    try:
        if petsc:  # importing PETSc initialises it: only when options are given
            from . import petsc_options

            petsc_options.insert(petsc)
        if args.cmd == "run":
            return _run(args)
        if args.cmd == "check":
            return _check(args)
        if args.cmd == "sweep":
            from .sweep import sweep

            _quiet()
            if not args.grid:
                raise SceneError("--grid", "at least one grid is needed")
            recs = sweep(args.scene, args.grid, args.out, args.workers, args.set, args.executor)
            bad = [r["dir"] for r in recs if not r.get("complete")]
            print(f"{len(recs)} points, {len(bad)} failed; table {args.out}/envelope.csv")
            return 0
        if args.cmd == "verify":
            return _verify(args)
        if args.cmd == "bench":
            return _bench(args)
    except SceneError as exc:
        print(f"fem-mooring: error: {exc}", file=sys.stderr)
        return 2
    except ValueError as exc:
        print(f"fem-mooring: error: {exc}", file=sys.stderr)
        return 2
    except NumericalFailure as exc:
        print(f"fem-mooring: numerical failure: {exc}", file=sys.stderr)
        return 3
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", signal.SIGINT)
        kept = "; the results so far are kept (complete = false)" if args.cmd == "run" else ""
        print(f"fem-mooring: stopped by {signal.Signals(signum).name}{kept}", file=sys.stderr)
        return 128 + signum
    return 1


def _quiet() -> None:
    """Silence the FFCx JIT's INFO log (configured when DOLFINx is imported)."""
    import logging

    logging.getLogger().setLevel(logging.WARNING)


def _run(args) -> int:
    from . import checkpoint
    from . import scene as scene_mod
    from .runner import run_scene

    _quiet()
    _stop_on_sigterm()
    sc = scene_mod.load(args.scene, args.set)
    text = args.scene.read_text()
    if args.set:
        text += "\n# overrides: " + " ".join(args.set) + "\n"
    restart = args.restart
    if args.resume and (args.out / checkpoint.NAME).exists():
        restart = args.out / checkpoint.NAME
    summary = run_scene(sc, args.out, text, window=args.window, restart=restart)
    print(json.dumps(summary, indent=2, sort_keys=True))
    print(f"results in {args.out}/ (results.h5, summary.json, tensions.png, vtk/)")
    return 0


def _check(args) -> int:
    from . import scene as scene_mod

    sc = scene_mod.load(args.scene, args.set)
    if args.no_build:
        from .timestepping import check_options

        t = sc.time
        check_options(ts_type=t.ts_type, dt=t.dt, options=t.petsc)
        print(f"{args.scene}: valid ({len(sc.lines)} line(s), {len(sc.bodies)} body(ies))")
        return 0
    _quiet()
    from .runner import check_scene

    prep = check_scene(sc)
    print(
        f"{args.scene}: ok ({len(sc.lines)} line(s), {len(sc.bodies)} body(ies), "
        f"P = {prep.system.degree}, {prep.dynamic.size} unknowns, ts_type {prep.integ.ts_type})"
    )
    return 0


def _verify(args) -> int:
    if args.study == "extremes":
        return _extremes(args)
    from verification import mms

    _quiet()
    cases = [c for c in args.cases.split(",") if c] or list(mms.CASES)
    for c in cases:
        if c not in mms.CASES:
            raise SceneError("--cases", f"unknown case {c!r}; allowed: {', '.join(mms.CASES)}")

    def show(r):
        print(
            f"  {r['case']} P={r['degree']} N={r['elements']}: e_r={r['error_r']:.3e} "
            f"e_v={r['error_v']:.3e} ({r['wall_time_s']:.2f} s)",
            flush=True,
        )

    records = mms.spatial_study(cases, _ints(args.degrees), _ints(args.elements), show)
    print(mms.format_table(records))
    if args.json:
        from .output import write_json

        args.json.parent.mkdir(parents=True, exist_ok=True)
        write_json(args.json, records)
    if args.temporal:
        trec = mms.temporal_study()
        print(mms.format_table(trec, key="dt"))
        records = records + trec
    if args.json:
        from .output import write_json

        args.json.parent.mkdir(parents=True, exist_ok=True)
        write_json(args.json, records)
    return 0


def _extremes(args) -> int:
    from verification import extremes

    _quiet()
    result = extremes.run_matrix(args.fast, args.only, extremes.show)
    table = extremes.markdown(result)
    print(table)
    if args.json:
        from .output import write_json

        args.json.parent.mkdir(parents=True, exist_ok=True)
        write_json(args.json, result)
    if args.markdown:
        args.markdown.parent.mkdir(parents=True, exist_ok=True)
        args.markdown.write_text(table + "\n")
    return 1 if result["summary"]["undetected"] else 0


def _bench(args) -> int:
    if args.bench == "rhs":
        from verification import bench_rhs

        _quiet()
        argv = ["--scenes", args.scenes, "--rounds", str(args.rounds)]
        return bench_rhs.main(argv + (["--json", str(args.json)] if args.json else [])) or 0
    if args.bench == "trade":
        from verification import bench_trade

        argv = ["--periods", args.periods, "--repeats", str(args.repeats)]
        argv += ["--resume"] if args.resume else []
        argv += (["--quick"] if args.quick else []) + (
            ["--json", str(args.json)] if args.json else []
        )
        return bench_trade.main(argv) or 0
    from verification import bench_cable

    argv = (["--quick"] if args.quick else []) + (["--json", str(args.json)] if args.json else [])
    return bench_cable.main(argv) or 0


if __name__ == "__main__":
    raise SystemExit(main())
