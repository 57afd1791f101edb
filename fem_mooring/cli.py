"""The ``fem-mooring`` command (``fem-mooring --help``, ``fem-mooring VERB --help``).

    fem-mooring run SCENE.toml [--set key=value ...] --out DIR [--restart CKPT | --resume]
                    [--json] [--quiet] [--verbose] [--allow-unused-options] [PETSc options]
    fem-mooring check SCENE.toml [--set key=value ...] [--no-build] [PETSc options]
    fem-mooring sweep SCENE.toml --grid key=v1,v2 [--grid ...] --workers N --out DIR
    fem-mooring verify mms|extremes ...     fem-mooring bench cable|rhs|trade|scale ...
    fem-mooring import moordyn INPUT.dat --out SCENE.toml [--degree P] [--t-end T]
    fem-mooring --version

PETSc options (single dash: ``-ts_type bdf -ts_dt 0.01 -snes_monitor``) are validated on
a scratch integrator (:mod:`fem_mooring.petsc_options`) and then pass through to PETSc.
Exit codes: 0 success, 2 bad input (one line naming the field or option), 3 numerical
failure (results written so far are kept), 128 + N when ``run`` is stopped by signal N
(Ctrl-C: 130, SIGTERM: 143; the results so far are written, marked incomplete, and a
checkpoint at the last output time when checkpoints are on).

``run`` shows a progress line on a terminal (not with ``--quiet``) and ends with a summary
table (``--json``: summary.json on stdout instead); the form compiler's log goes to
``OUT/run.log`` (``--verbose``: also to stderr).  ``check`` does what ``run`` does before
the statics and can reject input (``--no-build``: validation and the integrator's options
only), and exits 0 or 2.
"""

from __future__ import annotations

import json
import signal
import sys

from .cli_parser import parser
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
    args = parser().parse_args(ours)
    from .console import reset_logging, setup_logging

    setup_logging(verbose=getattr(args, "verbose", False))
    try:
        return _dispatch(args, petsc)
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
        if args.cmd == "cfd":
            kept = "; the same command resumes from the latest time written"
        print(f"fem-mooring: stopped by {signal.Signals(signum).name}{kept}", file=sys.stderr)
        return 128 + signum
    finally:
        reset_logging()
        if petsc:
            from . import petsc_options

            petsc_options.remove()


def _dispatch(args, petsc: list[str]) -> int:
    if petsc:  # importing PETSc initialises it: only when options are given
        from . import petsc_options

        petsc_options.insert(petsc)
        petsc_options.allow_unused(getattr(args, "allow_unused_options", False))
    if args.cmd == "run":
        return _run(args)
    if args.cmd == "check":
        return _check(args)
    if args.cmd == "sweep":
        from .sweep import sweep

        if not args.grid:
            raise SceneError("--grid", "at least one grid is needed")
        recs = sweep(args.scene, args.grid, args.out, args.workers, args.set, args.executor)
        bad = [r["dir"] for r in recs if not r.get("complete")]
        print(f"{len(recs)} points, {len(bad)} failed; table {args.out}/envelope.csv")
        return 0
    if args.cmd == "verify":
        return _verify(args)
    if args.cmd == "import":
        from .moordyn_import import run_import

        return run_import(args)
    if args.cmd in ("identify", "compare"):
        from .cli_identify import run

        return run(args)
    if args.cmd == "cfd":
        from .cfd.cli import run as run_cfd

        _stop_on_sigterm()
        return run_cfd(args)
    return _bench(args)


def _run(args) -> int:
    from . import checkpoint
    from . import scene as scene_mod
    from .console import Progress, setup_logging, summary_table
    from .runner import run_scene

    _stop_on_sigterm()
    sc = scene_mod.load(args.scene, args.set)
    args.out.mkdir(parents=True, exist_ok=True)
    setup_logging(verbose=args.verbose, log_file=args.out / "run.log")
    text = args.scene.read_text()
    if args.set:
        text += "\n# overrides: " + " ".join(args.set) + "\n"
    restart = args.restart
    if args.resume and (args.out / checkpoint.NAME).exists():
        restart = args.out / checkpoint.NAME
    stream = sys.stderr if args.json else sys.stdout

    def log(*parts):
        if not args.quiet:
            print(*parts, file=stream, flush=True)

    tty = sys.stderr.isatty() and sys.stdout.isatty()
    progress = Progress(0.0, sc.time.t_end, enabled=tty and not args.quiet)
    try:
        summary = run_scene(
            sc, args.out, text, window=args.window, restart=restart, log=log, progress=progress
        )
    except NumericalFailure:
        if not args.json and (args.out / "summary.json").exists():
            print(summary_table(json.loads((args.out / "summary.json").read_text()), args.out))
        raise
    if args.json:
        print(json.dumps(summary, indent=2, sort_keys=True))
    else:
        print(summary_table(summary, args.out))
    return 0


def _check(args) -> int:
    from . import scene as scene_mod

    sc = scene_mod.load(args.scene, args.set)
    if args.no_build:
        from .options_check import check_options

        t = sc.time
        check_options(
            t.ts_type, t.dt, t.petsc, t.t_end, t.cfl, outputs=t.outputs, step_ratio=t.step_ratio
        )
        print(f"{args.scene}: valid ({len(sc.lines)} line(s), {len(sc.bodies)} body(ies))")
        return 0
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
    if args.bench == "scale":
        from verification import bench_scale

        argv = ["--legs", args.legs, "--steps", str(args.steps), "--repeats", str(args.repeats)]
        argv += ["--backend", args.backend] + (["--json", str(args.json)] if args.json else [])
        return bench_scale.main(argv) or 0
    from verification import bench_cable

    argv = (["--quick"] if args.quick else []) + (["--json", str(args.json)] if args.json else [])
    return bench_cable.main(argv) or 0


if __name__ == "__main__":
    raise SystemExit(main())
