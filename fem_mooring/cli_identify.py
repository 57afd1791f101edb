"""The ``identify`` and ``compare`` verbs of ``fem-mooring`` (paper §6.3, Tables 3-4).

    fem-mooring identify RESULTS... --model quad|ind [--window T0..T1 | --cycles N]
                         [--periods 4..10]
                         [--period T_p] [--method savgol|spectral] [--inertia-form FORM]
                         [--buoy D0 --attachment X,Y,Z ...] [--json OUT]
    fem-mooring compare A B [--quantities eta_x,theta,tau_B,tau_C] [--cycles N]
                        [--period T_p] [--json OUT]

RESULTS, A, B: ``results.h5`` files, run directories or CSV files (docs/output.md). A
coefficient that the data cannot give, a window without a full cycle or too few samples
per period exit with code 2 and one line naming the cause.
"""

from __future__ import annotations

import numpy as np

from .errors import SceneError

QUANTITIES = "eta_x,theta,tau_B,tau_C"


def add_parsers(sub, sub_parser, common) -> None:
    """Register ``identify`` and ``compare`` (``sub_parser`` is :func:`cli_parser._sub`)."""
    from pathlib import Path

    i = sub_parser(
        sub,
        "identify",
        "fit C_M1, C_M2, C_D1, C_D2 to runs (paper Eq. 36)",
        "Fit the buoy's hydrodynamic coefficients to the body motion and mooring forces of "
        "runs (results.h5, run directories or CSV; docs/buoy.md, docs/output.md): one fit "
        "per run, the mean and standard deviation over the runs in the layout of Table 3.",
        [common],
    )
    i.add_argument(
        "results",
        nargs="+",
        type=Path,
        metavar="RESULTS",
        help="results.h5, run directories or CSV files, e.g. results/sweep/*/results.h5",
    )
    i.add_argument(
        "--model",
        choices=("quad", "ind"),
        default="quad",
        help="drag model, e.g. --model ind (matrix A for quad, Ã for ind)",
    )
    i.add_argument(
        "--window", default=None, metavar="T0..T1", help="fit window [s], e.g. --window 25..50"
    )
    i.add_argument(
        "--cycles", type=float, default=5, help="else the last N periods, e.g. --cycles 5"
    )
    i.add_argument(
        "--periods",
        default=None,
        metavar="P0..P1",
        help="only runs with T_p in [P0, P1] [s], e.g. --periods 4..10",
    )
    i.add_argument(
        "--inertia-form",
        default=None,
        choices=("kirchhoff", "paper", "moordyn"),
        help="the body's inertial terms, e.g. --inertia-form paper (default: the run's; "
        "kirchhoff for a CSV)",
    )
    i.add_argument(
        "--method",
        default="savgol",
        choices=("savgol", "spectral"),
        help="differentiation for the accelerations, e.g. --method spectral",
    )
    _record_options(i)
    i.add_argument(
        "--json", type=Path, default=None, help="write the fits and the table, e.g. fit.json"
    )
    c = sub_parser(
        sub,
        "compare",
        "ε and Ψ of B against A (paper Eqs. 37-38)",
        "Phase-compensated relative difference ε and cross-correlation lag Ψ of run B "
        "against the reference A over the last cycles, in the layout of Table 4.",
        [common],
    )
    c.add_argument("a", type=Path, metavar="A", help="the reference, e.g. results/cfd.csv")
    c.add_argument("b", type=Path, metavar="B", help="the run compared, e.g. results/demo")
    c.add_argument(
        "--quantities",
        default=QUANTITIES,
        help=f"comma-separated, e.g. --quantities {QUANTITIES}",
    )
    c.add_argument(
        "--cycles", type=int, default=5, help="compare the last N periods, e.g. --cycles 5"
    )
    _record_options(c)
    c.add_argument(
        "--json", type=Path, default=None, help="write ε, Ψ per quantity, e.g. compare.json"
    )


def _record_options(p) -> None:
    p.add_argument(
        "--period", type=float, default=None, help="T_p [s], e.g. --period 5 (default: the scene's)"
    )
    p.add_argument(
        "--buoy", default=None, choices=("D0", "D1", "D2"), help="buoy of a CSV, e.g. --buoy D0"
    )
    p.add_argument(
        "--attachment",
        action="append",
        default=[],
        metavar="X,Y,Z",
        help="attachment point of a CSV's F<i>, body frame [m], e.g. --attachment 0,0,-1.84",
    )
    p.add_argument(
        "--rho", type=float, default=1025.0, help="CSV: water density [kg/m^3], e.g. --rho 1025"
    )
    p.add_argument(
        "--gravity", type=float, default=9.81, help="CSV: gravity [m/s^2], e.g. --gravity 9.81"
    )


def run(args) -> int:
    """Run the verb in ``args.cmd``; returns the exit code (errors raise ValueError)."""
    return _identify(args) if args.cmd == "identify" else _compare(args)


def _read(path, args):
    from .timeseries import read

    pts = []
    for a in args.attachment:
        try:
            pts.append(tuple(float(v) for v in a.split(",")))
        except ValueError:
            raise SceneError("--attachment", f"expected X,Y,Z [m], got {a!r}") from None
        if len(pts[-1]) != 3:
            raise SceneError("--attachment", f"expected X,Y,Z [m], got {a!r}")
    rec = read(
        path,
        period=args.period,
        buoy=args.buoy,
        attachments=pts or None,
        rho=args.rho,
        gravity=args.gravity,
    )
    if rec.period is None:
        raise SceneError("--period", f"{path}: give the excitation period T_p [s]")
    return rec


def _window(text, option: str = "--window"):
    if text is None:
        return None
    try:
        t0, t1 = (float(v) for v in text.split(".."))
    except ValueError:
        raise SceneError(option, f"expected T0..T1 [s], got {text!r}") from None
    if not t1 >= t0 if option == "--periods" else not t1 > t0:
        raise SceneError(option, f"expected T0 < T1, got {text!r}")
    return t0, t1


def _identify(args) -> int:
    from buoy.identify import COEFFICIENTS, IdentificationError, identify

    window = _window(args.window)
    keep = _window(args.periods, "--periods") if args.periods else None
    runs = []
    for path in args.results:
        rec = _read(path, args)
        if keep and not keep[0] - 1e-9 <= rec.period <= keep[1] + 1e-9:
            print(f"{path}: skipped (T_p = {rec.period:g} s outside {args.periods} s)")
            continue
        if rec.series is None:
            raise SceneError(
                str(path),
                "no body history with attachment forces to identify "
                "(results.h5: /bodies/<name>/attachment_forces; CSV: F0_x [N]... "
                "and --buoy)",
            )
        if not rec.still_water:
            raise SceneError(str(path), "the inverse model is for still water (paper §6.3)")
        try:
            fit = identify(
                rec.series,
                rec.buoy,
                rec.period,
                model=args.model,
                window=window,
                cycles=args.cycles,
                inertia_form=args.inertia_form or rec.inertia_form,
                method=args.method,
            )
        except IdentificationError as exc:
            raise IdentificationError(f"{path}: {exc}") from None
        runs.append(
            {
                "source": str(path),
                "label": rec.label or rec.buoy.name,
                "period": rec.period,
                "truth": rec.truth,
                **fit.as_dict(),
            }
        )
        print(_run_line(runs[-1], COEFFICIENTS), flush=True)
    if not runs:
        raise SceneError("--periods", f"no run has T_p in {args.periods} s")
    table = _table3(runs, args.model, COEFFICIENTS)
    print(_format_table3(table, COEFFICIENTS))
    if args.json:
        from .output import write_json

        args.json.parent.mkdir(parents=True, exist_ok=True)
        write_json(args.json, {"model": args.model, "runs": runs, "table": table})
    return 0


def _run_line(r: dict, names) -> str:
    cells = "  ".join(f"{n} {r['coefficients'][n]:.4f} ± {r['std_error'][n]:.1g}" for n in names)
    return (
        f"{r['source']}: T_p = {r['period']:g} s, window {r['window'][0]:g}..{r['window'][1]:g}"
        f" s ({r['n_samples']} samples): {cells}; cond {r['condition_number']:.3g}, "
        f"|r|/|b| {r['relative_residual']:.3g}"
    )


def _table3(runs: list, model: str, names) -> list:
    """Mean and standard deviation (ddof = 1; None for one run) over the runs, per buoy
    (Table 3's rows); for a named buoy also its DNV coefficients, the scale factors
    mean / DNV and the ``--set`` overrides of a run with the mean coefficients."""
    import buoy

    rows = []
    for label in dict.fromkeys(r["label"] for r in runs):
        sel = [r for r in runs if r["label"] == label]
        vals = np.array([[r["coefficients"][n] for n in names] for r in sel])
        std = vals.std(axis=0, ddof=1).tolist() if len(sel) > 1 else [None] * len(names)
        base = label.split("^")[0]
        mean = dict(zip(names, vals.mean(axis=0).tolist()))
        row = {
            "model": f"{base}^{model}",
            "runs": len(sel),
            "mean": mean,
            "std": dict(zip(names, std)),
            "periods": [r["period"] for r in sel],
        }
        if base in buoy.NAMED_BUOYS:
            cyl = buoy.NAMED_BUOYS[base]
            dnv = {n: getattr(cyl, n.lower()) for n in names}
            row["dnv"] = dnv
            row["scales"] = {n: mean[n] / dnv[n] for n in names}
            row["set"] = [
                f"bodies.0.scale_{n.lower().replace('_', '')}={mean[n] / dnv[n]:.4f}" for n in names
            ]
        rows.append(row)
    return rows


def _format_table3(rows: list, names) -> str:
    head = "Model      runs " + "".join(f"{n + ' x̄':>9s} {'σ':>6s}" for n in names)
    out = [head]
    for r in rows:
        std = ["     -" if r["std"][n] is None else f"{r['std'][n]:6.3f}" for n in names]
        cells = "".join(f"{r['mean'][n]:9.3f} {s}" for n, s in zip(names, std))
        out.append(f"{r['model']:<10s} {r['runs']:4d} {cells}")
        if "dnv" in r:
            dnv = "".join(f"{r['dnv'][n]:9.3f}      -" for n in names)
            out.append(f"{r['model'].split('^')[0] + '^DNV':<10s} {'':4s} {dnv}")
            out.append("  a run with the mean: --set " + " --set ".join(r["set"]))
    return "\n".join(out)


def _compare(args) -> int:
    from .comparison import compare

    a, b = _read(args.a, args), _read(args.b, args)
    qs = [q for q in args.quantities.split(",") if q]
    if not qs:
        raise SceneError("--quantities", "give at least one quantity, e.g. eta_x,theta")
    if args.period is None and b.period != a.period:
        raise SceneError("--period", f"the records have T_p = {a.period:g} and {b.period:g} s")
    res = compare(a.time, a.signals, b.time, b.signals, qs, a.period, args.cycles)
    head = "".join(f"{q:>16s}" for q in qs)
    sub = "".join(f"{'ε':>8s}{'Ψ':>8s}" for _ in qs)
    vals = "".join(f"{res[q]['epsilon']:8.3f}{res[q]['psi_deg']:8.1f}" for q in qs)
    print(
        f"{args.b} against {args.a}: T_p = {a.period:g} s, last {args.cycles} cycle(s) "
        f"{res['window'][0]:g}..{res['window'][1]:g} s; Ψ [deg], Ψ > 0: B leads"
    )
    print(f"{head}{'Ē':>8s}\n{sub}\n{vals}{res['mean_epsilon']:8.3f}")
    if args.json:
        from .output import write_json

        args.json.parent.mkdir(parents=True, exist_ok=True)
        write_json(
            args.json, {"reference": str(args.a), "other": str(args.b), "period": a.period, **res}
        )
    return 0
