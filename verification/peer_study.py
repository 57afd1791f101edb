"""Side-by-side study of fem_mooring and MoorDyn on the seed scene: where the codes differ.

Each case runs in both codes on the same scene file and ``--set`` overrides (the MoorDyn
mapping is in :mod:`verification.peer_moordyn`).  fem_mooring runs are skipped when their
result directory already holds a complete summary, so the study is resumable.

Usage::

    python -m verification.peer_study --out results/peer            # all cases
    python -m verification.peer_study --out results/peer --cases line2,leg_quad

Writes ``OUT/peer_study.json`` and ``OUT/peer_study.md`` (the table quoted in
docs/reproduction.md).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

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
    p.add_argument("--cases", default=",".join(CASES))
    p.add_argument("--segments", type=int, default=20, help="MoorDyn segments per line")
    p.add_argument("--dt", type=float, default=1e-3, help="MoorDyn dtM [s]")
    args = p.parse_args(argv)
    if not pm.available():
        print(pm.MISSING)
        return 1
    names = [c for c in args.cases.split(",") if c]
    unknown = sorted(set(names) - set(CASES))
    if unknown:
        p.error(f"unknown case(s) {unknown}; known: {sorted(CASES)}")
    args.out.mkdir(parents=True, exist_ok=True)
    rows = run(args.out, names, args.segments, args.dt)
    (args.out / "peer_study.json").write_text(json.dumps(rows, indent=2) + "\n")
    (args.out / "peer_study.md").write_text(markdown(rows) + "\n")
    print(markdown(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
