"""MoorDyn BODIES, ROD TYPES and RODS read back as fem_mooring buoys.

A MoorDyn body is a scene's ``[[bodies]]`` only when it is one of the paper's buoys
(``D0``, ``D1``, ``D2``, with coefficient scales) as :func:`fem_mooring.moordyn_map.body_rod`
writes it: a ``Free`` body, upright, with its centre of gravity at its reference point,
no ``CdA`` and no ``Ca``, carrying one massless ``Rod`` fixed to it along its axis
(model ``quad``; ``ind`` is written the same way and read as ``quad``), or no Rod and the
buoy's volume (model ``none``).  Anything else is refused with the reason.
"""

from __future__ import annotations

import math

from . import moordyn_map as mdmap
from .moordyn_read import MoorDynFile, Row

_FREE = ("FREE", "")
_HELD = ("ANCHOR", "FIXED", "FIX", "VESSEL", "VES", "COUPLED", "CPLD")
_PINNED = ("VESSELPINNED", "VESPIN", "CPLDPIN", "COUPLEDPINNED")


def word(text: str) -> tuple[str, str]:
    """(letters, number) of an attachment word like ``Body1`` → (``BODY``, ``1``)."""
    letters = text.rstrip("0123456789")
    return letters.upper(), text[len(letters) :]


def _zero(text: str) -> bool:
    """Whether a ``|``-separated MoorDyn entry is all zeros."""
    try:
        return all(float(v) == 0.0 for v in text.split("|"))
    except ValueError:
        return False


def _rod_types(md: MoorDynFile, rep) -> dict[str, tuple]:
    out = {}
    for row in md.rows("ROD TYPES"):
        vals = rep.numbers(row, "ROD TYPES", "TypeName Diam Mass/m Cd Ca CdEnd CaEnd", 1, 6)
        if vals is not None:
            out[row.fields[0]] = (row, *vals)
    return out


def _rods(md: MoorDynFile, rep) -> dict[int, list[tuple]]:
    """Body number → its Rods (row, type name, ends (6,), segments); other Rods refused."""
    cols = "ID RodType Attachment Xa Ya Za Xb Yb Zb NumSegs RodOutputs"
    out: dict[int, list[tuple]] = {}
    for row in md.rows("RODS"):
        vals = rep.numbers(row, "RODS", cols, 3, 7)
        if vals is None:
            continue
        kind, num = word(row.fields[2])
        if kind != "BODY" or not num:
            rep.refuse(
                row,
                f"Rod {row.fields[0]} attached {row.fields[2]!r} has no counterpart in a scene: "
                "only a Rod fixed to a body along its axis (a buoy's hydrodynamics) is read",
            )
            continue
        out.setdefault(int(num), []).append((row, row.fields[1], vals[:6], int(vals[6])))
    return out


def _rod_of(rep, body_row: Row, rods: list[tuple], types: dict) -> tuple[dict | None, bool]:
    """The body's one Rod as a :func:`body_rod` ``rod`` dict; (None, ok)."""
    if not rods:
        return None, True
    if len(rods) > 1:
        rep.refuse(body_row, f"body {body_row.fields[0]} carries {len(rods)} Rods; a buoy has one")
        return None, False
    row, tname, ends, nseg = rods[0]
    if tname not in types:
        rep.refuse(row, f"Rod type {tname!r} is not in ROD TYPES")
        return None, False
    _, d, w, cd, ca, cd_end, ca_end = types[tname]
    xa, ya, za, xb, yb, zb = ends
    if w != 0.0 or xa or ya or xb or yb:
        rep.refuse(
            row,
            "a Rod on a body is read only massless (Mass/m = 0) and along the body axis "
            "(Xa = Ya = Xb = Yb = 0), as the buoy mapping writes it",
        )
        return None, False
    rod = {"d": d, "cdn": cd, "can": ca, "cd_end": cd_end, "ca_end": ca_end}
    return {**rod, "z_a": za, "z_b": zb, "segments": nseg}, True


def _check_body_row(rep, row: Row, vals) -> bool:
    """Refuse what a scene's buoy cannot be: not free, tilted, CG offset, CdA, Ca."""
    kind, _ = word(row.fields[1])
    bid = row.fields[0]
    if kind in _HELD or kind in _PINNED:
        rep.refuse(
            row,
            f"body {bid} is {row.fields[1]!r} (held or moved by the driver): fem_mooring's "
            "bodies are free buoys",
        )
        return False
    if kind not in ("FREE", "BODY", "POINT"):
        rep.refuse(row, f"body {bid}: unknown attachment {row.fields[1]!r}")
        return False
    if any(vals[3:6]):
        rep.refuse(row, f"body {bid}: a scene's buoy starts upright (r0 = p0 = y0 = 0)")
        return False
    for col, text, why in (
        (9, "CG", "the buoy's centre of gravity is its centre F"),
        (12, "CdA", "a buoy's drag is its cylinder's, carried by a Rod fixed to the body"),
        (13, "Ca", "a buoy's added mass is its cylinder's, carried by a Rod fixed to the body"),
    ):
        if not _zero(row.fields[col]):
            rep.refuse(row, f"body {bid}: {text} = {row.fields[col]!r} has no counterpart ({why})")
            return False
    return True


def bodies(md: MoorDynFile, rep, rho: float) -> tuple[list[list], dict[int, tuple]]:
    """The scene's bodies, as lists of (key, value, comment), and body number →
    (name, z_B [m]) for the body points.  Unmatched bodies and Rods are refused."""
    types, rods = _rod_types(md, rep), _rods(md, rep)
    cols = "ID Attachment X0 Y0 Z0 r0 p0 y0 Mass CG I Volume CdA Ca"
    out, index = [], {}
    for row in md.rows("BODIES"):
        vals = rep.numbers(row, "BODIES", cols, 2, 7, extra=(11,))
        if vals is None or not _check_body_row(rep, row, vals):
            continue
        bid = int(float(row.fields[0]))
        rod, ok = _rod_of(rep, row, rods.pop(bid, []), types)
        try:
            inertia = [float(v) for v in row.fields[10].split("|")]
        except ValueError:
            rep.malformed(row, "BODIES", f"I {row.fields[10]!r} is not 1 or 3 numbers")
            continue
        if not ok:
            continue
        inertia = inertia * 3 if len(inertia) == 1 else inertia
        got = {"mass": vals[6], "inertia": inertia, "volume": vals[7]}
        if rod is not None:
            got["rod"] = rod
        match = _match(got, rho)
        if isinstance(match, str):
            rep.refuse(row, f"body {bid} is none of the buoys D0, D1, D2 as mapped: {match}")
            continue
        name, model, scales, cyl = match
        f0 = vals[:3]
        pos = [f0[0], f0[1], mdmap.sig(f0[2] + cyl.z_b, mdmap.BODY_DIGITS)]
        src = f"BODIES row {bid} (line {row.lineno})"
        entry = [
            ("name", f"body{bid}", src),
            ("buoy", name, f"mass {vals[6]:g} kg, inertia, Rod diameter and length of {name}"),
            ("model", model, "a Rod fixed to the body (ind is written alike)" if rod else "no Rod"),
        ]
        entry += [(k, v, "from the Rod's coefficients") for k, v in scales.items() if v != 1.0]
        entry.append(("attachment_position", pos, f"X0 Y0 Z0 + (0, 0, z_B = {cyl.z_b:g}) [m]"))
        out.append(entry)
        index[bid] = (f"body{bid}", cyl.z_b)
    for bid, left in rods.items():
        for r in left:
            rep.refuse(r[0], f"Rod attached to Body{bid}, which is not a buoy of the scene")
    return out, index


def _match(got: dict, rho: float):
    """(buoy name, model, scales, scaled cylinder) of a body, or why none matches."""
    import buoy

    rod = got.get("rod")
    model = "quad" if rod is not None else "none"
    why = "no buoy has this mass"
    for name, base in buoy.NAMED_BUOYS.items():
        if not math.isclose(got["mass"], base.mass, rel_tol=1e-9):
            continue
        scales = mdmap.body_scales(base, rod) if rod is not None else {}
        try:
            cyl = buoy.named_buoy(name, **scales)
        except ValueError as exc:
            why = f"{name}: {exc}"
            continue
        segs = rod["segments"] if rod is not None else mdmap.ROD_SEGMENTS
        diff = mdmap.same_body(got, mdmap.body_rod(cyl, model, rho, segs))
        if diff is None:
            return name, model, scales, cyl
        why = f"{name} differs in {diff}"
    return why
