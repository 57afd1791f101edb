"""``fem-mooring cfd iterate``: the leg and the CFD reference to a fixed point (docs/cfd.md)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

EXAMPLE = (
    "fem-mooring cfd iterate cases/leg_D0_cyclic.toml --buoy D0 --period 5 --cycles 3 "
    "--mesh M1 --tol 0.02 --out results/cfd/iterate_D0_T5"
)


def add_iterate(acts, common) -> None:
    """Register the ``iterate`` action under ``cfd``."""
    a = acts.add_parser(
        "iterate",
        help="iterate leg runs and CFD runs until the coefficients settle (resumable)",
        description="Run the leg (quad model, DNV coefficients first), impose the buoy's last "
        "periods in OpenFOAM, identify C_M1, C_M2, C_D1, C_D2 from the CFD loads (Eqs. "
        "30-36), rerun the leg with them; repeat until no coefficient changes by more than "
        "--tol. Writes OUT/iterations.json after every iteration.",
        parents=[common],
        epilog="example:\n  " + EXAMPLE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    a.add_argument("scene", type=Path, help="the leg's scene, e.g. cases/leg_D0_cyclic.toml")
    a.add_argument(
        "--buoy",
        default=None,
        help="the scene's buoy (default: its first body's; must match it), e.g. D2",
    )
    a.add_argument("--period", type=float, required=True, help="the scene's T_p [s], e.g. 5")
    a.add_argument("--cycles", type=float, default=3.0, help="periods imposed, e.g. 3")
    a.add_argument("--mesh", default="M1", help="mesh level, e.g. M2")
    a.add_argument("--tol", type=float, default=0.02, help="relative change to stop, e.g. 0.02")
    a.add_argument("--max-iter", type=int, default=5, help="most iterations, e.g. 5")
    a.add_argument(
        "--relax",
        type=float,
        default=1.0,
        help="under-relaxation of the coefficients carried forward, in (0, 1], e.g. 0.5",
    )
    a.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a case option (docs/cfd.md), e.g. --set max_co=0.8 (repeatable)",
    )
    a.add_argument(
        "--leg-set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a scene override of the leg runs, e.g. --leg-set lines.line2.end.period=4 "
        "(repeatable; --period must be the scene's T_p with them)",
    )
    a.add_argument(
        "--preroll",
        type=float,
        default=0.0,
        help="mesh the body upright and turn it to the motion's start attitude over this "
        "many seconds before the motion [s], e.g. 1 (0: mesh at the start attitude)",
    )
    a.add_argument(
        "--start",
        action="append",
        default=[],
        metavar="COEFF=VALUE",
        help="a coefficient of the first iteration in place of DNV's (C_M1, C_M2, C_D1 or "
        "C_D2), e.g. --start C_D2=13.1 (repeatable; a recorded study must have started so)",
    )
    a.add_argument("--out", type=Path, required=True, help="the study folder, e.g. results/cfd/it")
    a.add_argument("--nice", type=int, default=10, help="niceness of the OpenFOAM tools, e.g. 10")


def _check_period(args) -> None:
    """--period must be the excitation period of the scene with its --leg-set overrides."""
    from ..errors import SceneError
    from ..scene import load

    tp = load(args.scene, args.leg_set).analysis.period
    if tp is None or abs(tp - args.period) > 1e-9 * max(1.0, tp):
        raise SceneError(
            "--period",
            f"{args.period:g} s, but the scene's T_p is {tp} s with its --leg-set overrides "
            "(e.g. --leg-set lines.line2.end.period=" + f"{args.period:g})",
        )


def _check_buoy(args) -> None:
    """--buoy (default: the scene's) must be the buoy of the scene's first body with its
    --leg-set overrides: the leg runs that body, the CFD case meshes --buoy's geometry and
    the coefficients scale from --buoy's DNV row, so a mismatch would mix two buoys."""
    from ..errors import SceneError
    from ..scene import load

    bodies = load(args.scene, args.leg_set).bodies
    if not bodies:
        raise SceneError("scene", f"{args.scene}: cfd iterate needs a leg with a buoy body")
    name = bodies[0].buoy
    if args.buoy is None:
        args.buoy = name
    elif args.buoy != name:
        raise SceneError(
            "--buoy",
            f"{args.buoy}, but the scene's body is buoy {name!r} with its --leg-set "
            f"overrides: give --buoy {name}, or run that buoy with --leg-set "
            f"bodies.0.buoy='{args.buoy}'",
        )


def _start(items: list[str]) -> dict[str, float] | None:
    """The ``--start COEFF=VALUE`` pairs as a mapping (None when none is given)."""
    from ..errors import SceneError
    from .iterate import start_coefficients

    if not items:
        return None
    given = {}
    for item in items:
        key, sep, val = item.partition("=")
        try:
            given[key.strip()] = float(val)
        except ValueError:
            sep = ""
        if not sep:
            raise SceneError("--start", f"must be COEFF=VALUE, e.g. C_D2=13.1; got {item!r}")
    start_coefficients("D0", given)  # the keys and values, before anything runs
    return given


def run_iterate(args) -> int:
    """Carry out ``cfd iterate``; the exit code (2 bad input or no OpenFOAM, 3 a failure)."""
    from ..errors import SceneError
    from . import driver, foam, iterate, trajectory
    from .cli import options
    from .mesh import LayerFailure

    if args.cycles < 2 or args.period <= 0:
        raise SceneError(
            "--cycles", f"at least 2 periods (one is the flow's start-up); got {args.cycles}"
        )
    _check_period(args)
    _check_buoy(args)
    start = _start(args.start)
    if not 0.0 <= args.preroll <= 100.0:
        raise SceneError("--preroll", f"in [0, 100] s (0: off); got {args.preroll:g}")

    def cfd(h5: Path, folder: Path) -> dict:
        traj = trajectory.from_results(h5, last_periods=(args.cycles, args.period))
        if args.preroll:
            traj = trajectory.upright(traj, args.preroll)
        end = float(traj.time[-1])
        opts = options(args, traj, end, args.period / 200)
        window = (end - (args.cycles - 1) * args.period, end)
        return driver.execute(
            folder,
            opts,
            traj,
            nice=args.nice,
            progress=not args.quiet,
            fit_window=window,
            fit="body",
            source=h5,
        )

    try:
        foam.require()
        res = iterate.iterate(
            args.scene,
            args.out,
            buoy=args.buoy,
            cfd=cfd,
            tol=args.tol,
            max_iter=args.max_iter,
            relax=args.relax,
            leg_sets=args.leg_set,
            start=start,
        )
    except foam.FoamMissing as exc:
        print(f"fem-mooring: error: {exc}", file=sys.stderr)
        return 2
    except (foam.FoamFailure, LayerFailure) as exc:
        print(f"fem-mooring: cfd: {exc}", file=sys.stderr)
        return 3
    word = "converged" if res["converged"] else "not converged"
    print(
        f"{word} after {res['iterations']} iterations: {json.dumps(res['coefficients'])}; "
        f"{args.out}/iterations.json"
    )
    return 0
