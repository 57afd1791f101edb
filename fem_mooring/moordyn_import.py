"""``fem-mooring import moordyn INPUT --out SCENE.toml``: a MoorDyn v2 input file as a scene.

The conversions are :mod:`fem_mooring.moordyn_map`'s, the same the writer
``verification/peer_moordyn.py`` uses; every field of the scene carries a comment naming
the MoorDyn row it came from.  What has no counterpart is refused, one line each, naming
the construct and the reason; what is mapped with a change is noted in the scene and on
stderr; OPTIONS that do not enter a scene are listed as "not used".  The scene is
validated (:func:`fem_mooring.scene.parse`) and written atomically, only on success.
The rules are in docs/scenes.md, "MoorDyn input files".
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path

import tomllib

from . import moordyn_map as mdmap
from .errors import SceneError
from .moordyn_bodies import bodies as read_bodies
from .moordyn_bodies import word
from .moordyn_lines import line_types, lines_and_materials
from .moordyn_read import MoorDynFile, Row, read


class MoorDynRefused(SceneError):
    """A MoorDyn file that cannot be converted; ``problems``: one line each."""

    def __init__(self, problems: list[str]):
        self.problems = sorted(problems, key=_line_number)
        super().__init__(problems[0].split(":", 1)[0], "; ".join(problems))


def _line_number(problem: str) -> int:
    """The line number a problem quotes (``FILE:LINE: ...``), 0 when none."""
    parts = problem.split(":")
    return int(parts[1]) if len(parts) > 2 and parts[1].isdigit() else 0


class Report:
    """Problems (refusals, malformed rows) and notes of one conversion."""

    def __init__(self, path: Path):
        self.path = path
        self.errors: list[str] = []
        self.notes: list[str] = []
        self.skipped_points: set[int] = set()

    def malformed(self, row: Row, section: str, what: str) -> None:
        """A row that cannot be read: quotes its line number and text."""
        self.errors.append(
            f"{self.path}:{row.lineno}: malformed {section} row {row.text.strip()!r}: {what}"
        )

    def refuse(self, row: Row | None, what: str) -> None:
        """A construct with no counterpart in a scene."""
        where = f"{self.path}:{row.lineno}" if row is not None else str(self.path)
        self.errors.append(f"{where}: unsupported: {what}")

    def note(self, row: Row | None, what: str) -> None:
        """A construct mapped with a change the scene states."""
        where = f"line {row.lineno}: " if row is not None else ""
        self.notes.append(f"{where}{what}")

    def numbers(self, row: Row, section: str, cols: str, start: int, count: int, extra=()):
        """Fields ``start .. start + count - 1`` (and ``extra``) of a row as floats, or
        None (recorded as malformed) when the row is short or a field is not a number."""
        names = cols.split()
        if len(row.fields) < len(names):
            self.malformed(
                row, section, f"{len(names)} fields required ({cols}), got {len(row.fields)}"
            )
            return None
        out = []
        for i in [*range(start, start + count), *extra]:
            try:
                v = float(row.fields[i])
            except ValueError:
                v = math.nan
            if not math.isfinite(v):
                self.malformed(row, section, f"{names[i]} {row.fields[i]!r} is not a number")
                return None
            out.append(v)
        return out


# ------------------------------------------------------------------- options ----------
_ENV = {  # MoorDyn option (lower case) → (environment key, unit)
    "wtrdpth": ("depth", "[m]"),
    "rho": ("rho", "[kg/m^3]"),
    "wtrdnsty": ("rho", "[kg/m^3]"),
    "rhow": ("rho", "[kg/m^3]"),  # MoorDyn-F's name
    "g": ("g", "[m/s^2]"),
    "gravity": ("g", "[m/s^2]"),
}
_SEABED = {"kbot": "stiffness", "kb": "stiffness", "cbot": "damping", "cb": "damping"}
_NOT_USED = {  # option → why it does not enter a scene
    **dict.fromkeys(("dtm", "dt", "cfl", "tscheme"), "fem_mooring's step is its CFL control"),
    **dict.fromkeys(
        ("dtic", "icdt", "tmaxic", "ictmax", "cdscaleic", "icdfac", "threshic", "icthresh"),
        "fem_mooring's statics solve the equilibrium (SNES), no dynamic relaxation",
    ),
    **dict.fromkeys(("gendynamicic", "icgendynamic"), "no dynamic relaxation"),
    **dict.fromkeys(
        ("writelog", "dtout", "writeunits", "disableoutput", "disableouttime"),
        "MoorDyn's own output",
    ),
    **dict.fromkeys(("dtwave", "unifycurrentgrid"), "wave and current grids (none here)"),
    **dict.fromkeys(("fricdamp", "statdynfricscale"), "seabed friction is 0"),
}
_REFUSED = {  # option → why it has no counterpart (refused unless 0)
    "wavekin": "waves have no counterpart (still water or a uniform current)",
    "currents": "MoorDyn's current files have no counterpart (a scene's current is uniform)",
    "frictioncoefficient": "MoorDyn's seabed friction model differs from the scene's",
    "seafloorfile": "a 3-D seabed has no counterpart (a flat seabed at z = -depth)",
    "fileic": "an initial state file has no counterpart",
    "icfile": "an initial state file has no counterpart",
}


def _options(md: MoorDynFile, rep: Report) -> tuple[dict, dict | None, list[str]]:
    """(environment entries key → (value, comment), seabed entries or None, not used)."""
    env: dict = {}
    seabed: dict = {}
    unused = []
    for row in md.rows("OPTIONS"):
        if len(row.fields) < 2:
            rep.malformed(row, "OPTIONS", "expected 'value name'")
            continue
        text, name = row.fields[0], row.fields[1]
        key = name.lower()
        src = f"OPTIONS {name} (line {row.lineno})"
        if key in _NOT_USED:
            unused.append(f"{name} = {text} (line {row.lineno}): {_NOT_USED[key]}")
            continue
        try:
            value = float(text)
        except ValueError:
            value = None
        if key in _REFUSED:
            if value != 0.0:
                rep.refuse(row, f"option {name} = {text}: {_REFUSED[key]}")
            else:
                unused.append(f"{name} = {text} (line {row.lineno}): off")
            continue
        if key not in _ENV and key not in _SEABED:
            unused.append(f"{name} = {text} (line {row.lineno}): not a MoorDyn v2 option")
            continue
        if value is None or not math.isfinite(value):
            rep.malformed(row, "OPTIONS", f"{name}: {text!r} is not a number")
            continue
        if key in _ENV:
            unit = _ENV[key][1]
            env[_ENV[key][0]] = (value, f"{src} {unit}")
        else:
            unit = "[Pa/m]" if _SEABED[key] == "stiffness" else "[Pa s/m]"
            seabed[_SEABED[key]] = (value, f"{src} {unit}")
    for k, default in (("rho", mdmap.DEFAULTS["rho"]), ("g", mdmap.DEFAULTS["g"])):
        env.setdefault(k, (default, "not in the file: MoorDyn's default"))
    if not seabed:
        return env, None, unused
    for k, d in (("stiffness", "kbot"), ("damping", "cbot")):
        seabed.setdefault(k, (mdmap.DEFAULTS[d], f"no {d}: MoorDyn's default"))
    return env, seabed, unused


# ------------------------------------------------------------------- points -----------
def _points(md: MoorDynFile, rep: Report, body_index: dict) -> dict[int, dict]:
    """Point number → dict(end (scene end table), comment, free, row)."""
    cols = "ID Attachment X Y Z Mass Volume CdA Ca"
    cols12 = "ID Attachment X Y Z Mass Volume Fx Fy Fz CdA Ca"
    out = {}
    for row in md.rows("POINTS"):
        long = len(row.fields) >= 12
        vals = rep.numbers(row, "POINTS", cols12 if long else cols, 2, 10 if long else 7)
        if vals is None or not row.fields[0].isdigit():
            if row.fields[0].isdigit():
                rep.skipped_points.add(int(row.fields[0]))
            elif vals is not None:
                rep.malformed(row, "POINTS", f"ID {row.fields[0]!r} is not a number")
            continue
        pid = int(row.fields[0])
        rep.skipped_points.add(pid)
        xyz = [mdmap.sig(v, mdmap.LINE_DIGITS) for v in vals[:3]]
        loads = vals[3:]
        kind, num = word(row.fields[1])
        src = f"POINTS row {pid} (line {row.lineno}): {row.fields[1]}"
        p = {"row": row, "free": False, "loads": any(loads)}
        if kind in ("ANCHOR", "FIXED", "FIX"):
            p.update(end={"type": "fixed", "position": xyz}, comment=src)
        elif kind in ("FAIRLEAD", "VESSEL", "VES", "COUPLED", "CPLD"):
            p.update(end={"type": "fixed", "position": xyz}, comment=f"{src}, held fixed")
            rep.note(
                row,
                f"{row.fields[1]} point {pid}: its motion comes from the driver at run time, "
                "not from the file; held fixed at its initial position (an end motion "
                "replaces it: docs/scenes.md, End motions)",
            )
        elif kind in ("POINT", "CONNECT", "CON", "FREE"):
            p.update(end={"type": "free", "position": xyz}, comment=src, free=True)
        elif kind == "BODY" and num and int(num) in body_index:
            name, z_b = body_index[int(num)]
            if p["loads"]:
                rep.refuse(
                    row,
                    f"point {pid} on Body{num} has mass, volume, CdA or Ca: "
                    "a buoy's mass and hydrodynamics are its cylinder's",
                )
                continue
            if any(abs(a - b) > 1e-9 * max(1.0, abs(b)) for a, b in zip(xyz, (0, 0, z_b))):
                rep.refuse(
                    row,
                    f"point {pid} on Body{num} at {xyz}: a buoy's one attachment "
                    f"point is (0, 0, z_B = {z_b:g}) in the body frame",
                )
                continue
            p.update(end={"type": "body", "body": name, "point": 0}, comment=src)
        elif kind == "BODY":
            continue  # its body was refused, or is missing: said there
        else:
            rep.malformed(row, "POINTS", f"unknown attachment {row.fields[1]!r}")
            continue
        out[pid] = p
        rep.skipped_points.discard(pid)
    return out


# ------------------------------------------------------------------- the scene --------
def _val(v) -> str:
    """A TOML value (floats exactly, as Python's repr)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_val(x) for x in v) + "]"
    return "{ " + ", ".join(f"{k} = {_val(x)}" for k, x in v.items()) + " }"


def _table(header: str, entries) -> str:
    rows = [header] if header else []
    for key, value, comment in entries:
        rows.append(f"{key} = {_val(value)}" + (f"  # {comment}" if comment else ""))
    return "\n".join(rows)


def _key(name: str) -> str:
    return name if name.replace("_", "a").replace("-", "a").isalnum() else json.dumps(name)


def convert(path: str | Path, degree: int = 4, t_end: float = 10.0) -> tuple[str, list[str]]:
    """The scene text of a MoorDyn input file and the notes of the mapping.

    Args:
        path: the MoorDyn v2 input file (tables it names are read relative to it).
        degree: the scene's polynomial degree P (segments N → N / P elements).
        t_end: the scene's end time [s] (a MoorDyn file has none).

    Raises:
        MoorDynRefused: one line per malformed row or unsupported construct.
    """
    path = Path(path)
    md = read(path)
    rep = Report(path)
    env, seabed, unused = _options(md, rep)
    body_entries, body_index = read_bodies(md, rep, env["rho"][0])
    points = _points(md, rep, body_index)
    types = line_types(md, rep, path.parent)
    mats, lines = lines_and_materials(md, rep, types, points, degree, seabed is not None)
    for header, rows in md.unknown.items():
        if header.upper().startswith("FAILURE") or rows:
            rep.refuse(rows[0] if rows else None, f"section {header!r} has no counterpart")
    for row in md.rows("OUTPUTS"):
        if row.text.strip().upper() == "END":
            break
        unused.append(f"output channel {row.text.strip()} (line {row.lineno}): MoorDyn's output")
    if "depth" not in env:
        zmin = min((p["end"].get("position", [0, 0, 0])[2] for p in points.values()), default=0)
        env["depth"] = (max(-zmin, 1.0), "no WtrDpth: the deepest point's depth, as MoorDyn")
        rep.note(None, "no WtrDpth option: the depth is the deepest point's")
    if not lines and not rep.errors:
        rep.refuse(None, "no LINES: a scene needs at least one line")
    if rep.errors:
        raise MoorDynRefused(rep.errors)
    text = _compose(md, env, seabed, unused, rep.notes, body_entries, mats, lines, degree, t_end)
    try:
        from .scene import parse

        parse(tomllib.loads(text), base=path.parent)
    except SceneError as exc:
        raise MoorDynRefused([f"{path}: the converted scene is not valid: {exc}"]) from None
    return text, rep.notes


def _compose(md, env, seabed, unused, notes, bodies, mats, lines, degree, t_end) -> str:
    head = [
        f"# Converted from the MoorDyn input file {md.path.name} by `fem-mooring import moordyn`",
        '# (docs/scenes.md, "MoorDyn input files"); each comment names the row a field came from.',
    ]
    if md.title:
        head.append(f"# MoorDyn title: {md.title}")
    head += [f"# note: {n}" for n in notes]
    head += [f"# not used: {u}" for u in unused]
    name = md.path.stem.replace(" ", "_")
    parts = ["\n".join(head), _table("", [("name", name, "the input file's name")])]
    order = ("depth", "rho", "g")
    envs = [(k, *env[k]) for k in order]
    envs.append(("current", [0.0, 0.0, 0.0], "MoorDyn's input file has no uniform current"))
    parts.append(_table("[environment]", envs))
    if seabed is not None:
        sb = [(k, *seabed[k]) for k in ("stiffness", "damping")]
        sb.append(("friction", 0.0, "FrictionCoefficient 0"))
        parts.append(_table("[environment.seabed]", sb))
    for mname, entries in mats.items():
        parts.append(_table(f"[materials.{_key(mname)}]", entries))
    for b in bodies:
        parts.append(_table("[[bodies]]", b))
    for ln in lines:
        parts.append(_table("[[lines]]", ln))
    parts.append(_table("[discretisation]", [("degree", degree, "--degree: N = elements x P")]))
    parts.append(
        _table(
            "[time]",
            [("t_end", float(t_end), "[s] --t-end: a MoorDyn input file has no duration")],
        )
    )
    parts.append(
        _table("[statics]", [("enabled", True, "MoorDyn starts from its initial equilibrium")])
    )
    return "\n\n".join(parts) + "\n"


def write_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same directory and a
    rename, so that the file is either complete or untouched."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent or ".")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def run_import(args) -> int:
    """The ``import moordyn`` verb: exit 0 (written), or 2 (one line per problem on
    stderr, nothing written)."""
    import sys

    if not 1 <= args.degree <= 10:
        raise SceneError("--degree", f"{args.degree} out of range [1, 10]")
    if not (math.isfinite(args.t_end) and args.t_end > 0):
        raise SceneError("--t-end", f"{args.t_end!r} must be a positive number [s]")
    try:
        text, notes = convert(args.input, args.degree, args.t_end)
    except MoorDynRefused as exc:
        for p in exc.problems:
            print(f"fem-mooring: error: {p}", file=sys.stderr)
        return 2
    for n in notes:
        print(f"fem-mooring: note: {args.input}: {n}", file=sys.stderr)
    write_atomic(args.out, text)
    print(f"{args.out}: written from {args.input}")
    return 0
