"""Kirchhoff's equations against the paper's Eq. 7 as printed: the envelope side by side.

Reads the envelope runs of both forms (sweep directories ``buoy=D?_period=?`` with a
``summary.json``), or, for a form measured before, the rows of an envelope table in a
Markdown file, e.g. docs/data/envelope_paper_form.md
(``| buoy | T_p | η̂_x | η̂_z | θ̂ | φ̂_x | τ̂_B | τ̂_C | ...``), and prints a Markdown
table of η̂_x, θ̂, τ̂_B and τ̂_C with the relative change.

Usage::

    python -m verification.reproduction run --studies envelope --out results/kirchhoff
    python -m verification.reproduction run --studies envelope --out results/paper \\
        --set bodies.0.inertia_form=paper
    python -m verification.forms_table --kirchhoff results/kirchhoff/envelope \\
        --paper results/paper/envelope   # or --paper-table docs/data/envelope_paper_form.md
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

KEYS = ("eta_x", "theta", "tau_B", "tau_C")
_ROW = re.compile(
    r"^\| (D[012]) \| (\d+) \| ([\d.]+) \| [\d.]+ \| ([\d.]+) \| \d+ \| ([\d.]+) \| ([\d.]+) \|",
    re.M,
)


def from_runs(dirs: list[Path]) -> dict:
    """(buoy, T_p) -> quantities (η̂_x [m], θ̂ [deg], τ̂_B, τ̂_C [kN]) of complete runs."""
    out = {}
    for root in dirs:
        for d in sorted(root.glob("buoy=*_period=*")):
            f = d / "summary.json"
            m = re.fullmatch(r"buoy=(D\d)_period=([\d.]+)", d.name)
            if not (m and f.exists()):
                continue
            s = json.loads(f.read_text())
            if not s.get("complete"):
                continue
            out[(m.group(1), float(m.group(2)))] = {
                "eta_x": s["surge_amplitude"],
                "theta": math.degrees(s["pitch_amplitude"]),
                "tau_B": s["tension_range_B"] / 1e3,
                "tau_C": s["tension_range_C"] / 1e3,
            }
    return out


def from_table(path: Path) -> dict:
    """The same quantities from the envelope table of a Markdown file."""
    out = {}
    for m in _ROW.finditer(path.read_text()):
        vals = [float(m.group(i)) for i in (3, 4, 5, 6)]
        out[(m.group(1), float(m.group(2)))] = dict(zip(KEYS, vals, strict=True))
    return out


def markdown(paper: dict, kirchhoff: dict, buoys=("D0", "D2"), periods=(2, 10)) -> str:
    """Rows present in both, ``Eq. 7 → Kirchhoff (change)``."""
    head = "| buoy | T_p [s] | η̂_x [m] | θ̂ [deg] | τ̂_B [kN] | τ̂_C [kN] |\n|---|---|---|---|---|---|"
    fmt = {"eta_x": ".3f", "theta": ".1f", "tau_B": ".1f", "tau_C": ".1f"}
    rows = [head]
    for key in sorted(set(paper) & set(kirchhoff)):
        b, tp = key
        if b not in buoys or not periods[0] <= tp <= periods[1]:
            continue
        p, k = paper[key], kirchhoff[key]
        cells = [
            f"{p[q]:{fmt[q]}} → {k[q]:{fmt[q]}} ({100 * (k[q] / p[q] - 1):+.0f} %)" for q in KEYS
        ]
        rows.append(f"| {b} | {tp:g} | " + " | ".join(cells) + " |")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--kirchhoff", type=Path, nargs="+", required=True)
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--paper", type=Path, nargs="+")
    g.add_argument("--paper-table", type=Path)
    p.add_argument("--buoys", default="D0,D2", help="buoys of the table (default D0,D2)")
    p.add_argument("--periods", default="2,10", help="T_p range [s] (default 2,10)")
    a = p.parse_args(argv)
    lo, hi = (float(v) for v in a.periods.split(","))
    paper = from_runs(a.paper) if a.paper else from_table(a.paper_table)
    print(markdown(paper, from_runs(a.kirchhoff), tuple(a.buoys.split(",")), (lo, hi)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
