"""MoorDyn LINE TYPES and LINES read back as scene materials and lines.

The rules are :mod:`fem_mooring.moordyn_map`'s (docs/scenes.md, "MoorDyn input files"):
a number ``EA`` is the linear law (viscoelastic with a ``BA``), a strain–tension table the
polynomial law through its points; ``BA`` is ξ [N s], a negative one MoorDyn's damping
ratio; N segments are N / P elements; a line carries gravity, added mass (``Ca`` > 0),
drag (``Cd`` or ``CdAx`` > 0) and the seabed (when the file gives ``kbot`` or ``cbot``).
"""

from __future__ import annotations

import math
from pathlib import Path

from . import moordyn_map as mdmap
from .moordyn_read import MoorDynFile, Row

_TYPE_COLS = "TypeName Diam Mass/m EA BA/-zeta EI Cd Ca CdAx CaAx"
_LINE_COLS = "ID LineType AttachA AttachB UnstrLen NumSegs LineOutputs"


def _number(text: str) -> float | None:
    try:
        v = float(text)
    except ValueError:
        return None
    return v if math.isfinite(v) else None


def _table(rep, row: Row, file: Path) -> tuple[list[float], list[float]] | None:
    """Strains and tensions of a MoorDyn curve file (three header lines, then ``x y``)."""
    try:
        text = file.read_text().splitlines()
    except (OSError, UnicodeDecodeError):
        rep.malformed(row, "LINE TYPES", f"EA table {str(file)!r} cannot be read")
        return None
    eps, T = [], []
    for k, line in enumerate(text[3:], start=4):
        f = line.split()
        if not f:
            continue
        x, y = (_number(f[0]), _number(f[1])) if len(f) >= 2 else (None, None)
        if x is None or y is None:
            rep.errors.append(
                f"{file}:{k}: malformed EA table row {line.strip()!r}: expected 'strain tension'"
            )
            return None
        eps.append(x)
        T.append(y)
    if len(eps) < 2:
        rep.malformed(row, "LINE TYPES", f"EA table {file.name!r} has fewer than 2 points")
        return None
    return eps, T


def _law(rep, row: Row, base: Path) -> dict | None:
    """The law of a line type: dict(law, EA or coefficients, ea (for a ratio), comment)."""
    ea_text = row.fields[3]
    if "|" in ea_text:
        rep.refuse(row, f"EA {ea_text!r}: MoorDyn's viscoelastic/Syrope EA has no counterpart")
        return None
    ea = _number(ea_text)
    if ea is not None:
        return {"EA": ea, "ea": ea, "comment": f"EA {ea_text} [N]"}
    curve = _table(rep, row, base / ea_text)
    if curve is None:
        return None
    eps, T = curve
    if any(e <= 0.0 and t != 0.0 for e, t in zip(eps, T, strict=True)):
        rep.refuse(row, f"EA table {ea_text}: a tension at ε ≤ 0 (a scene's line is slack there)")
        return None
    coeffs, miss, at = mdmap.polynomial_of_table(eps, T)
    if coeffs is None:
        pos = [e for e in eps if e > 0.0]
        rep.refuse(
            row,
            f"EA table {ea_text} is not a polynomial Σ C_i ε^i of up to {mdmap.MAX_TERMS} terms "
            f"through its points (best misfit {miss:.3g} N at ε = {pos[at]:.4g}); a scene's "
            "laws are polynomials",
        )
        return None
    src = f"the {len(eps)}-point EA table {ea_text}, through every point to 1e-9 [N]"
    return {"coefficients": coeffs, "ea": T[-1] / eps[-1], "comment": src}


def line_types(md: MoorDynFile, rep, base: Path) -> dict[str, dict]:
    """Type name → dict(row, law, BA [N s or −ratio], material fields, comment)."""
    out = {}
    for row in md.rows("LINE TYPES"):
        vals = rep.numbers(row, "LINE TYPES", _TYPE_COLS, 1, 2, extra=(6, 7, 8, 9))
        if vals is None:
            continue
        d, w, cd, ca, cdax, caax = vals
        ba, ei = _number(row.fields[4]), _number(row.fields[5])
        name = row.fields[0]
        if ba is None:
            rep.refuse(row, f"line type {name}: BA {row.fields[4]!r} as a curve has no counterpart")
            continue
        if ei is None or ei != 0.0:
            rep.refuse(row, f"line type {name}: EI {row.fields[5]} (bending) has no counterpart")
            continue
        if caax != 0.0:
            rep.refuse(
                row, f"line type {name}: CaAx {caax:g} (axial added mass) has no counterpart"
            )
            continue
        if len(row.fields) > 10 and _number(row.fields[10]) != 0.0:
            rep.refuse(row, f"line type {name}: Cl {row.fields[10]} (VIV) has no counterpart")
            continue
        law = _law(rep, row, base)
        if law is None:
            continue
        mat = mdmap.material_of(d, w, cd, ca, cdax)
        out[name] = {"row": row, "law": law, "ba": ba, "mat": mat, "used": False}
    return out


def _material(t: dict, xi: float, src: str, ba_note: str) -> list[tuple]:
    law, m = t["law"], t["mat"]
    if "coefficients" in law:
        entries = [
            ("law", "polynomial", src),
            ("coefficients", law["coefficients"], law["comment"]),
        ]
    else:
        kind = "viscoelastic" if xi else "linear"
        entries = [("law", kind, f"{src}: a number EA"), ("EA", law["EA"], law["comment"])]
    if xi or "coefficients" in law:
        entries.append(("damping", xi, ba_note))
    entries += [
        ("gamma0", m["gamma0"], "Mass/m [kg/m]"),
        ("diameter", m["diameter"], "Diam [m] (MoorDyn's one diameter: buoyancy and forces)"),
        ("density", m["density"], "Mass/m / (π Diam²/4) [kg/m^3]"),
        ("cmn", m["cmn"], "Ca"),
        ("cdn", m["cdn"], "Cd"),
        ("cdt", m["cdt"], "CdAx"),
    ]
    return entries


def _ends(rep, row: Row, points: dict, usage: dict) -> list | None:
    ends = []
    for col, which in ((2, "AttachA"), (3, "AttachB")):
        text = row.fields[col]
        pid = int(text) if text.isdigit() else None
        if pid is None or pid not in points:
            if pid is None or pid not in rep.skipped_points:
                rep.malformed(row, "LINES", f"{which} {text!r} is not a point of POINTS")
            return None
        usage.setdefault(pid, []).append(row)
        ends.append(points[pid])
    return ends


def _line(rep, row: Row, t: dict, ends: list, degree: int, seabed: bool, vals) -> tuple:
    """(material name suffix or "", ξ, BA note, line entries) of one LINES row."""
    lid, tname = row.fields[0], row.fields[1]
    length, nseg = vals
    elements, note = mdmap.elements_of(int(nseg), degree)
    if note:
        rep.note(row, f"line {lid}: {note}")
    xi = mdmap.damping_of(t["ba"], t["law"]["ea"], t["mat"]["gamma0"], length, int(nseg))
    if t["ba"] < 0:
        ba_note = f"BA {t['ba']:g}: damping ratio {-t['ba']:g} x (L/N) sqrt(EA w) [N s]"
        suffix = f"_line{lid}"
        rep.note(row, f"line {lid}: damping ratio {-t['ba']:g} is xi = {xi:g} N s")
    else:
        ba_note, suffix = f"BA {t['ba']:g} [N s]", ""
    terms = ["tension", "gravity"]
    terms += ["added_mass"] if t["mat"]["cmn"] > 0 else []
    terms += ["drag"] if t["mat"]["cdn"] > 0 or t["mat"]["cdt"] > 0 else []
    terms += ["seabed"] if seabed else []
    src = f"LINES row {lid} (line {row.lineno})"
    entries = [
        ("name", f"line{lid}", src),
        ("material", tname + suffix, f"LineType {tname}"),
        ("length", length, "UnstrLen [m]"),
        ("elements", elements, f"NumSegs {int(nseg)} / degree {degree}"),
        ("terms", terms, "MoorDyn's line: gravity, Ca, Cd/CdAx, seabed with kbot/cbot"),
        ("start", ends[0]["end"], f"AttachA: {ends[0]['comment']}"),
        ("end", ends[1]["end"], f"AttachB: {ends[1]['comment']}"),
    ]
    return suffix, xi, ba_note, entries


def lines_and_materials(md: MoorDynFile, rep, types, points, degree: int, seabed: bool):
    """(materials name → entries, lines as entries) of the LINES rows."""
    mats, lines, usage = {}, [], {}
    for row in md.rows("LINES"):
        vals = rep.numbers(row, "LINES", _LINE_COLS, 4, 2)
        if vals is None:
            continue
        if vals[1] != int(vals[1]) or vals[1] < 1:
            rep.malformed(row, "LINES", f"NumSegs {row.fields[5]!r} is not a positive integer")
            continue
        ends = _ends(rep, row, points, usage)
        tname = row.fields[1]
        if tname not in types:
            if not any(r.fields[0] == tname for r in md.rows("LINE TYPES")):
                rep.malformed(row, "LINES", f"LineType {tname!r} is not in LINE TYPES")
            continue
        if ends is None:
            continue
        t = types[tname]
        t["used"] = True
        suffix, xi, ba_note, entries = _line(rep, row, t, ends, degree, seabed, vals)
        src = f"LINE TYPES {tname} (line {t['row'].lineno})"
        mats.setdefault(tname + suffix, _material(t, xi, src, ba_note))
        lines.append(entries)
    _check_points(rep, points, usage)
    for name, t in types.items():
        if not t["used"]:
            rep.note(t["row"], f"line type {name} is used by no line: not converted")
    return mats, lines


def _check_points(rep, points: dict, usage: dict) -> None:
    """Free points join one line and carry nothing; held points' loads do nothing."""
    for pid, p in points.items():
        n = len(usage.get(pid, []))
        if p["free"] and n > 1:
            rep.refuse(
                p["row"],
                f"free point {pid} joins {n} lines: a scene joins lines only at bodies",
            )
        elif p["free"] and p["loads"]:
            rep.refuse(
                p["row"],
                f"free point {pid} has mass, volume, CdA or Ca: a scene has no point masses",
            )
        elif p["loads"]:
            rep.note(p["row"], f"point {pid} is held: its mass, volume, CdA, Ca do nothing")
        if n == 0:
            rep.note(p["row"], f"point {pid} is attached to no line: not converted")
