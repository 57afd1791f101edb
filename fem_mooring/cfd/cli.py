"""The ``cfd`` verb: ``fem-mooring cfd case|run`` (docs/cfd.md).

``case`` writes the OpenFOAM case only; ``run`` also meshes and solves it (resumable: run
the same command again after a kill) and writes ``summary.json`` and ``loads.npz``. The
motion is a forced surge (``--surge A,T``), steady towing (``--tow U``) or the last
periods of a fem_mooring run (``RESULTS``: results.h5 or its run directory).
"""

from __future__ import annotations

import sys
from pathlib import Path

EXAMPLE = (
    "fem-mooring cfd run --surge 0.25,5 --cycles 4 --buoy D0 --mesh M1 --out results/cfd/surge_M1"
)


def add_parsers(sub, sub_parser, common) -> None:
    """Register ``cfd`` with its actions ``case``, ``run`` and ``iterate``."""
    import argparse

    p = sub.add_parser(
        "cfd",
        help="a prescribed-motion OpenFOAM reference for the buoy",
        description=__doc__.split("\n\n", 1)[1],
        epilog="example:\n  " + EXAMPLE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    acts = p.add_subparsers(dest="cfd_action", required=True, metavar="ACTION")
    for name, text in (
        ("case", "write the OpenFOAM case only"),
        ("run", "write, mesh and solve the case (resumable)"),
    ):
        a = acts.add_parser(
            name,
            help=text,
            description=text,
            parents=[common],
            epilog="example:\n  " + EXAMPLE.replace(" run ", f" {name} "),
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        _arguments(a)
    from .cli_iterate import add_iterate

    add_iterate(acts, common)


def _arguments(a) -> None:
    """The options of ``cfd case`` and ``cfd run``: the motion, the buoy, the mesh."""
    from .options import MESH_LEVELS

    a.add_argument(
        "results",
        nargs="?",
        type=Path,
        default=None,
        metavar="RESULTS",
        help="results.h5 or run directory of the body motion to impose, e.g. results/demo",
    )
    a.add_argument(
        "--surge",
        default=None,
        metavar="A,T",
        help="forced surge of amplitude A [m] and period T [s], e.g. 0.25,5",
    )
    a.add_argument(
        "--tow",
        type=float,
        default=None,
        metavar="U",
        help="steady towing at U [m/s] along -x, e.g. 0.5",
    )
    a.add_argument(
        "--cycles",
        type=float,
        default=4.0,
        help="periods of the surge (one ramp period included), or of RESULTS, e.g. 4",
    )
    a.add_argument(
        "--period",
        type=float,
        default=None,
        help="T_p [s] of RESULTS (its last --cycles periods are imposed), e.g. 5",
    )
    a.add_argument(
        "--preroll",
        type=float,
        default=0.0,
        help="RESULTS: mesh the body upright and turn it to the motion's start attitude over "
        "this many seconds before the motion [s], e.g. 1 (0: mesh at the start attitude)",
    )
    a.add_argument("--duration", type=float, default=40.0, help="towing time [s], e.g. 40")
    a.add_argument("--buoy", default="D0", help="D0, D1 or D2 (paper Table 2), e.g. D2")
    a.add_argument("--mesh", default="M1", help=f"mesh level: {', '.join(MESH_LEVELS)}, e.g. M2")
    a.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a case option (docs/cfd.md), e.g. --set max_co=0.8 (repeatable)",
    )
    a.add_argument(
        "--out", type=Path, required=True, help="the run folder, e.g. results/cfd/surge_M1"
    )
    a.add_argument("--nice", type=int, default=10, help="niceness of the OpenFOAM tools, e.g. 10")


def _float(text: str, what: str) -> float:
    from ..errors import SceneError

    try:
        return float(text)
    except ValueError:
        raise SceneError(what, f"must be a number; got {text!r}") from None


def motion(args):
    """The trajectory, its duration [s] and the fit window (surge only) of the arguments."""
    from ..errors import SceneError
    from . import trajectory

    given = [x is not None for x in (args.results, args.surge, args.tow)]
    if sum(given) != 1:
        raise SceneError("motion", "give exactly one of RESULTS, --surge A,T or --tow U")
    if args.cycles <= 0:
        raise SceneError("--cycles", f"must be positive; got {args.cycles}")
    if args.surge is not None:
        parts = args.surge.split(",")
        if len(parts) != 2:
            raise SceneError("--surge", f"must be A,T (two numbers); got {args.surge!r}")
        amp, period = (_float(x, "--surge") for x in parts)
        if not (amp > 0 and period > 0):
            raise SceneError("--surge", f"A and T must be positive; got {args.surge!r}")
        traj = trajectory.sinusoid(amp, period, args.cycles, dt=period / 200)
        end = args.cycles * period
        window = (end - min(2.0, args.cycles - 1) * period, end) if args.cycles > 1 else None
        return traj, end, window, period / 200
    if args.tow is not None:
        if not (0 < args.tow <= 10 and args.duration > 0):
            raise SceneError("--tow", f"U in (0, 10] m/s and --duration > 0 needed; got {args.tow}")
        return trajectory.towing(args.tow, args.duration, dt=0.05), args.duration, None, 0.05
    if args.period is None or args.period <= 0:
        raise SceneError("--period", "RESULTS needs the excitation period T_p [s], e.g. --period 5")
    traj = trajectory.from_results(args.results, last_periods=(args.cycles, args.period))
    trajectory.check_buoy(args.results, args.buoy)
    if args.preroll:
        traj = trajectory.upright(traj, args.preroll)
    end = float(traj.time[-1])
    window = (end - (args.cycles - 1) * args.period, end) if args.cycles >= 2 else None
    return traj, end, window, args.period / 200


def options(args, traj, end: float, max_dt: float):
    """:class:`CaseOptions` from the arguments and ``--set`` pairs."""
    from ..errors import SceneError
    from .options import CaseOptions

    values = {
        "buoy": args.buoy,
        "mesh": args.mesh,
        "amplitude": traj.amplitude,
        "end_time": end,
        "max_dt": max_dt,
        "write_interval": max(end / 10, max_dt),
    }
    for item in args.set:
        key, sep, val = item.partition("=")
        if not sep:
            raise SceneError("--set", f"must be KEY=VALUE; got {item!r}")
        values[key.strip()] = val.strip()
    from .mesh import with_motion_speed

    opts = CaseOptions.from_mapping(values)
    if opts.amplitude < traj.amplitude * (1 - 1e-9):
        # the box and its refined zone are sized from it: the body must stay inside them
        raise SceneError(
            "cfd.amplitude",
            f"at least the motion's largest displacement, {traj.amplitude:.4g} m; got "
            f"{opts.amplitude:g} m (a larger value keeps one mesh for several motions)",
        )
    return with_motion_speed(opts, traj, given="speed" in values)


def run(args) -> int:
    """Carry out ``cfd case`` or ``cfd run``; the exit code (2 bad input, 3 a tool failed)."""
    from . import driver, foam
    from .mesh import LayerFailure

    if args.cfd_action == "iterate":
        from .cli_iterate import run_iterate

        return run_iterate(args)
    traj, end, window, max_dt = motion(args)
    opts = options(args, traj, end, max_dt)
    if args.cfd_action == "case":
        driver.prepare(args.out, opts, traj)
        print(f"case written to {args.out} ({opts.buoy}, mesh {opts.mesh})")
        return 0
    try:
        foam.require()
        fit = "body" if args.results is not None else "surge"
        s = driver.execute(
            args.out,
            opts,
            traj,
            nice=args.nice,
            progress=not args.quiet,
            fit_window=window,
            fit=fit,
            source=args.results,
        )
    except foam.FoamMissing as exc:
        print(f"fem-mooring: error: {exc}", file=sys.stderr)
        return 2
    except (foam.FoamFailure, LayerFailure) as exc:
        print(f"fem-mooring: cfd: {exc}", file=sys.stderr)
        return 3
    pf = s["cost"].get("pimpleFoam", {})
    fit = s.get("fit")
    extra = ""
    if fit and "c_m" in fit:
        extra = f", C_M {fit['c_m']:.3f}, C_D {fit['c_d']:.3f}"
    elif fit:
        extra = ", " + ", ".join(
            f"{k.upper()} {fit[k]:.3f}" for k in ("c_m1", "c_m2", "c_d1", "c_d2")
        )
    lay = s.get("layers")
    if lay:
        extra = f", layers {lay['layers']:g} of {lay['requested']} kept" + extra
    print(
        f"{args.out}: {s['cells']} cells, y+ max {_num(s['yplus_max'])}{extra}; pimpleFoam "
        f"{pf.get('wall_s', 0):.0f} s wall, {pf.get('cpu_s', 0):.0f} s CPU; summary.json"
    )
    return 0


def _num(v) -> str:
    """A number for the summary line (``-`` when there is none)."""
    return "-" if v is None else f"{v:.0f}"
