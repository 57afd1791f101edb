"""Side-by-side study of fem_mooring and MoorDyn on the seed scene: where the codes differ.

Each case runs in both codes on the same scene file and ``--set`` overrides (the MoorDyn
mapping is in :mod:`verification.peer_moordyn`).  fem_mooring runs are skipped when their
result directory already holds a complete summary, so the study is resumable.

Usage::

    python -m verification.peer_study --out results/peer            # all cases
    python -m verification.peer_study --out results/peer --cases line2,leg_quad
    python -m verification.peer_study --out results/peer --controlled   # controlled rows

Writes ``OUT/peer_study.json`` and ``OUT/peer_study.md``; with ``--controlled``
``OUT/peer_controlled.json`` and ``OUT/peer_controlled.md`` (the tables quoted in
docs/reproduction.md, "Side by side with MoorDyn v2").

The controlled rows run the seed leg (D0, ``quad``) at T_p = 2, 4, 5, 6, 8 s in fem_mooring
with ``inertia_form = "moordyn"`` (MoorDyn v2's own body equations, buoy/inertia.py) and
with the default Kirchhoff form, against MoorDyn on the body-with-Rod mapping of
:mod:`verification.peer_moordyn` (which is the ``quad`` model's drag and added mass at the
Rod's lumped nodes).  MoorDyn runs once per period: its input does not depend on the form.
They also give the first and second harmonic amplitudes of T_B in each code.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
LEG = ROOT / "cases" / "leg_D0_cyclic.toml"
LINE2 = ROOT / "cases" / "line2_cyclic.toml"
NO_BODY_DRAG = ["bodies.0.scale_cd1=0.0", "bodies.0.scale_cd2=0.0"]

#: name -> (scene, overrides, description)
CASES: dict[str, tuple[Path, list[str], str]] = {
    "line2": (LINE2, [], "Line 2 alone, B fixed, fairlead circle T_p = 5 s"),
    "leg_quad": (LEG, [], "leg D0, T_p = 5 s, fem_mooring quad"),
    "leg_ind": (LEG, ["bodies.0.model=ind"], "leg D0, T_p = 5 s, ind"),
    "leg_ind_nodrag": (
        LEG,
        ["bodies.0.model=ind", *NO_BODY_DRAG],
        "leg D0, T_p = 5 s, ind, no transverse/axial body drag",
    ),
    "leg_none": (LEG, ["bodies.0.model=none"], "leg D0, T_p = 5 s, body without fluid forces"),
}
for _tp in (2, 4, 6, 8):
    CASES[f"leg_quad_Tp{_tp}"] = (
        LEG,
        [f"lines.line2.end.period={_tp}"],
        f"leg D0, T_p = {_tp} s, quad",
    )

#: Periods of the controlled rows [s].
CONTROLLED_PERIODS = (2, 4, 5, 6, 8)
FORMS = ("moordyn", "kirchhoff")
#: Periods run on P = 4 with 3 + 5 elements instead of the paper's 5 + 10, for cost (that mesh
#: is within 0.08 % and 0.21 % of the reference at T_p = 5 and 4 s in docs/performance.md;
#: at 2 s it is 2.2 % below the paper's resolution in tau_C, docs/reproduction.md).
CONTROLLED_COARSE = (2, 6, 8)
for _tp in CONTROLLED_PERIODS:
    _mesh = ["lines.line1.elements=3", "lines.line2.elements=5"] if _tp in CONTROLLED_COARSE else []
    for _form in FORMS:
        CASES[f"ctl_{_form}_Tp{_tp}"] = (
            LEG,
            [f"lines.line2.end.period={_tp}", f"bodies.0.inertia_form={_form}", *_mesh],
            f"leg D0 quad, T_p = {_tp} s, inertia_form = {_form}",
        )
CONTROLLED = [n for n in CASES if n.startswith("ctl_")]

KEYS = ("tension_range_B", "tension_range_C", "surge_amplitude", "pitch_amplitude")


def _ours(name: str, scene: Path, sets: list[str], out: Path) -> dict:
    d = out / "fem_mooring" / name
    s = d / "summary.json"
    if s.exists():
        data = json.loads(s.read_text())
        if data.get("complete"):
            return data
    cmd = [sys.executable, "-m", "fem_mooring", "run", str(scene), "--out", str(d)]
    for a in sets:
        cmd += ["--set", a]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return json.loads(s.read_text())


def _cable_only(summary: dict) -> dict:
    """B/C tension ranges of a single-line run (start = B, end = C)."""
    (line,) = summary["lines"].values()
    return {
        "tension_range_B": line["tension_range_start"],
        "tension_range_C": line["tension_range_end"],
    }


def run(out: Path, names: list[str], segments: int, dt: float) -> list[dict]:
    from fem_mooring.scene import load

    from . import peer_moordyn as pm

    rows = []
    for name in names:
        scene_path, sets, desc = CASES[name]
        ours = _ours(name, scene_path, sets, out)
        if "tension_range_B" not in ours:
            ours = {**ours, **_cable_only(ours)}
        scene = load(scene_path, sets)
        segs = {ln.name: segments for ln in scene.lines}
        md = pm.summary(scene, pm.run(scene, segments=segs, dt=dt))
        row = {"case": name, "description": desc, "fem_mooring": {}, "moordyn": {}}
        for k in KEYS:
            if k in md and k in ours:
                row["fem_mooring"][k] = float(ours[k])
                row["moordyn"][k] = float(md[k])
        row["fem_mooring"]["wall_time_s"] = float(ours["wall_time_s"])
        row["moordyn"]["wall_time_s"] = md["wall_time_s"]
        rows.append(row)
        print(f"{name}: {row}", flush=True)
    return rows


def harmonics(t, y, period: float, cycles: int, orders=(1, 2)) -> list[float]:
    """Fourier amplitudes of y at the given multiples of 1/period over the last cycles."""
    from fem_mooring.analysis import fourier, window

    t, y = np.asarray(t, float), np.asarray(y, float)
    sel = window(t, period, cycles)
    return [fourier(t[sel], y[sel], period / n)[0] for n in orders]


def _ours_tb(name: str, out: Path) -> tuple[np.ndarray, np.ndarray]:
    """(t, T_B) of a fem_mooring leg run: the tension at s = L of Line 1."""
    import h5py

    with h5py.File(out / "fem_mooring" / name / "results.h5", "r") as f:
        return f["time"][:], f["lines/line1/tension_ends"][:, 1]


def _moordyn_cached(scene, tp: float, segments: int, dt: float, out: Path) -> dict:
    """MoorDyn's summary and T_B harmonics of the controlled leg at T_p, cached in OUT."""
    from . import peer_moordyn as pm

    path = out / "moordyn" / f"ctl_Tp{tp:g}_seg{segments}_dt{dt:g}.json"
    if path.exists():
        return json.loads(path.read_text())
    series = pm.run(scene, segments={ln.name: segments for ln in scene.lines}, dt=dt)
    md = pm.summary(scene, series)
    md["T_B_harmonics"] = harmonics(series["t"], series["T_B"], tp, scene.analysis.cycles)
    md["segments"], md["dt"] = segments, dt
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(md, indent=2) + "\n")
    return md


def anisotropy_terms(name: str, out: Path, scene) -> dict:
    """Where Kirchhoff's form and MoorDyn's differ, along a fem_mooring leg run.

    In the planar leg (v = (v_i, 0, v_k), ω = (0, ω_j, 0) in body axes, δ = 0, still water)
    Kirchhoff's form of buoy/inertia.py applies, beyond MoorDyn's, the Munk moment −(a1 − a2)
    v_i v_k about j and the force (a1 − a2) ω_j (v_k, 0, v_i) (a1 = ρ V C_M1, a2 = ρ V C_M2);
    both vanish for an isotropic added mass.  Returns the 1st/2nd harmonic amplitudes of the
    moment over the analysis window and the maxima of both [N m], [N], next to the inertial
    scales of pitch, (I + a1 h²/12) θ̂ (2π/T_p)² [N m], and of surge, (m + a1) η̂_x (2π/T_p)²
    [N], of the same run.
    """
    import h5py

    import buoy

    b = scene.bodies[0]
    cyl = buoy.named_buoy(b.buoy, **b.scales)
    rho = scene.environment.rho
    a1, a2 = rho * cyl.volume * cyl.c_m1, rho * cyl.volume * cyl.c_m2
    with h5py.File(out / "fem_mooring" / name / "results.h5", "r") as f:
        t, u = f["time"][:], f["bodies/buoy/state"][:]
    vi, vk, wj = u[:, 7], u[:, 9], u[:, 11]
    tp, cycles = _period_of(scene), scene.analysis.cycles
    munk = (a1 - a2) * vi * vk
    force = (a1 - a2) * np.abs(wj) * np.hypot(vi, vk)
    summ = json.loads((out / "fem_mooring" / name / "summary.json").read_text())
    w2 = (2.0 * np.pi / tp) ** 2
    i_e = cyl.inertia_transverse + a1 * cyl.height**2 / 12.0
    return {
        "munk_moment_harmonics": harmonics(t, munk, tp, cycles),
        "force_max": float(force[window_of(t, tp, cycles)].max()),
        "munk_moment_max": float(np.abs(munk[window_of(t, tp, cycles)]).max()),
        "pitch_inertia_scale": float(i_e * summ["pitch_amplitude"] * w2),
        "surge_inertia_scale": float((cyl.mass + a1) * summ["surge_amplitude"] * w2),
    }


def _period_of(scene) -> float:
    from . import peer_moordyn as pm

    return pm._period(scene)


def window_of(t, period: float, cycles: int):
    from fem_mooring.analysis import window

    return window(np.asarray(t, float), period, cycles)


def controlled(out: Path, segments: int, dt: float, periods=CONTROLLED_PERIODS) -> list[dict]:
    """The controlled rows (module docstring): one dict per period."""
    from fem_mooring.scene import load

    rows = []
    for tp in periods:
        ours = {}
        for form in FORMS:
            name = f"ctl_{form}_Tp{tp}"
            scene_path, sets, _ = CASES[name]
            ours[form] = _ours(name, scene_path, sets, out)
            t, tb = _ours_tb(name, out)
            ours[form]["T_B_harmonics"] = harmonics(
                t, tb, tp, load(scene_path, sets).analysis.cycles
            )
        md = _moordyn_cached(load(scene_path, sets), tp, segments, dt, out)
        row = {"T_p": tp, "moordyn": {}, **{f"fem_{f}": {} for f in FORMS}}
        for k in (*KEYS, "T_B_harmonics"):
            row["moordyn"][k] = md[k]
            for form in FORMS:
                row[f"fem_{form}"][k] = ours[form][k]
        row["moordyn"]["wall_time_s"] = md["wall_time_s"]
        row["moordyn"]["segments"], row["moordyn"]["dt"] = segments, dt
        row["elements"] = [load(scene_path, sets).lines[k].elements for k in (0, 1)]
        kname = f"ctl_kirchhoff_Tp{tp}"
        row["anisotropy"] = anisotropy_terms(kname, out, load(CASES[kname][0], CASES[kname][1]))
        for form in FORMS:
            row[f"fem_{form}"]["wall_time_s"] = float(ours[form]["wall_time_s"])
            row[f"fem_{form}"]["complete"] = bool(ours[form].get("complete"))
        rows.append(row)
        print(f"T_p = {tp} s: {row}", flush=True)
    return rows


_QUANTITIES = (
    ("tension_range_B", "τ̂_B [kN]", 1e3, "{:.2f}"),
    ("tension_range_C", "τ̂_C [kN]", 1e3, "{:.2f}"),
    ("surge_amplitude", "η̂_x [m]", 1.0, "{:.3f}"),
    ("pitch_amplitude", "θ̂ [rad]", 1.0, "{:.4f}"),
)


def controlled_markdown(rows: list[dict]) -> str:
    """The controlled table and the T_B harmonics table."""
    out = [
        "| T_p [s] | quantity | fem_mooring, MoorDyn's form | MoorDyn | difference | "
        "fem_mooring, Kirchhoff | Kirchhoff − MoorDyn |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        md, fm, fk = r["moordyn"], r["fem_moordyn"], r["fem_kirchhoff"]
        for k, label, scale, fmt in _QUANTITIES:

            def rel(a, b):
                return f"{100.0 * (a - b) / b:+.1f} %"

            out.append(
                f"| {_tp_cell(r)} | {label} | {fmt.format(fm[k] / scale)} | "
                f"{fmt.format(md[k] / scale)} | {rel(fm[k], md[k])} | "
                f"{fmt.format(fk[k] / scale)} | {rel(fk[k], md[k])} |"
            )
    out += [
        "",
        "| T_p [s] | T_B 1st / 2nd harmonic [kN]: fem_mooring, MoorDyn's form | MoorDyn | "
        "fem_mooring, Kirchhoff |",
        "|---|---|---|---|",
    ]
    for r in rows:
        cells = [
            " / ".join(f"{a / 1e3:.2f}" for a in r[c]["T_B_harmonics"])
            for c in ("fem_moordyn", "moordyn", "fem_kirchhoff")
        ]
        out.append(f"| {_tp_cell(r)} | {' | '.join(cells)} |")
    out += [
        "",
        "| T_p [s] | Munk moment (a1 − a2) v_i v_k: 1st / 2nd harmonic, max [kN m] | "
        "(I + a1 h²/12) θ̂ ω² [kN m] | force (a1 − a2) |ω| |v|: max [kN] | "
        "(m + a1) η̂_x ω² [kN] |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        a = r["anisotropy"]
        h1, h2 = (x / 1e3 for x in a["munk_moment_harmonics"])
        out.append(
            f"| {_tp_cell(r)} | {h1:.2f} / {h2:.2f}, {a['munk_moment_max'] / 1e3:.2f} | "
            f"{a['pitch_inertia_scale'] / 1e3:.2f} | {a['force_max'] / 1e3:.2f} | "
            f"{a['surge_inertia_scale'] / 1e3:.2f} |"
        )
    if any(r["elements"] != [5, 10] for r in rows):
        out += ["", "\\* fem_mooring on P = 4 with 3 + 5 elements (the paper's: 5 + 10)."]
    return "\n".join(out)


def _tp_cell(r: dict) -> str:
    return f"{r['T_p']}" + ("\\*" if r["elements"] != [5, 10] else "")


def markdown(rows: list[dict]) -> str:
    head = (
        "| case | τ̂_B [kN] fem / MD | τ̂_C [kN] fem / MD | η̂_x [m] fem / MD | "
        "θ̂ [rad] fem / MD |\n|---|---|---|---|---|"
    )
    out = [head]
    for r in rows:
        f, m = r["fem_mooring"], r["moordyn"]

        def cell(k, scale=1.0, fmt="{:.1f}"):
            if k not in f:
                return "–"
            return f"{fmt.format(f[k] / scale)} / {fmt.format(m[k] / scale)}"

        out.append(
            f"| {r['description']} | {cell('tension_range_B', 1e3)} | "
            f"{cell('tension_range_C', 1e3)} | {cell('surge_amplitude', fmt='{:.2f}')} | "
            f"{cell('pitch_amplitude', fmt='{:.3f}')} |"
        )
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    from . import peer_moordyn as pm

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=ROOT / "results" / "peer")
    p.add_argument("--cases", default=",".join(n for n in CASES if n not in CONTROLLED))
    p.add_argument("--segments", type=int, help="MoorDyn segments per line (20; --controlled: 80)")
    p.add_argument("--dt", type=float, help="MoorDyn dtM [s] (1e-3; --controlled: 2.5e-4)")
    p.add_argument(
        "--controlled",
        action="store_true",
        help="the controlled rows (MoorDyn's body form and Kirchhoff's against MoorDyn)",
    )
    p.add_argument(
        "--periods",
        default=",".join(str(t) for t in CONTROLLED_PERIODS),
        help="T_p of the controlled rows [s], a subset of the default",
    )
    args = p.parse_args(argv)
    if not pm.available():
        print(pm.MISSING)
        return 1
    if args.controlled:
        args.out.mkdir(parents=True, exist_ok=True)
        periods = [int(x) for x in args.periods.split(",") if x]
        if set(periods) - set(CONTROLLED_PERIODS):
            p.error(f"--periods must be a subset of {CONTROLLED_PERIODS}")
        rows = controlled(args.out, args.segments or 80, args.dt or 2.5e-4, periods)
        (args.out / "peer_controlled.json").write_text(json.dumps(rows, indent=2) + "\n")
        (args.out / "peer_controlled.md").write_text(controlled_markdown(rows) + "\n")
        print(controlled_markdown(rows))
        return 0
    names = [c for c in args.cases.split(",") if c]
    unknown = sorted(set(names) - set(CASES))
    if unknown:
        p.error(f"unknown case(s) {unknown}; known: {sorted(CASES)}")
    args.out.mkdir(parents=True, exist_ok=True)
    rows = run(args.out, names, args.segments or 20, args.dt or 1e-3)
    (args.out / "peer_study.json").write_text(json.dumps(rows, indent=2) + "\n")
    (args.out / "peer_study.md").write_text(markdown(rows) + "\n")
    print(markdown(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
