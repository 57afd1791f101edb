"""Readers of a case's output: ``forces``, ``yPlus`` and mesh points into NumPy arrays.

v1912's ``forces`` object writes ``postProcessing/forces/<t0>/force.dat`` and
``moment.dat``, one directory per (re)start time t0, each row
``t (total_x total_y total_z) (pressure_...) (viscous_...)`` [N] and [N m] about ``CofR``.
A restart at t0 starts a new directory (or, from the same t0, a file ``force_<t0>.dat``
beside the old one); its rows supersede the earlier pieces' at times > t0 (the steps
redone after a kill), so the concatenation keeps each time once.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

_NUM = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?(?:nan|inf)", re.I)


@dataclass(frozen=True)
class Loads:
    """Hydrodynamic loads on the body.

    Attributes:
        time: (n,) [s].  force, moment: (n, 3) totals [N], [N m] about CofR.
        pressure_force, viscous_force: (n, 3) parts of the force [N].
    """

    time: np.ndarray
    force: np.ndarray
    moment: np.ndarray
    pressure_force: np.ndarray
    viscous_force: np.ndarray

    def moment_about(self, centre: np.ndarray) -> np.ndarray:
        """Moment about a moving point ``centre`` (n, 3) [m]: ``M - centre x F`` (CofR = 0)."""
        return self.moment - np.cross(np.asarray(centre, float), self.force)


def _rows(path: Path) -> np.ndarray:
    """Numbers of the data rows of a ``.dat`` file, (n, m); a cut last line is dropped."""
    rows = []
    for line in Path(path).read_text(errors="replace").splitlines():
        if line.startswith("#") or not line.strip():
            continue
        rows.append([float(x) for x in _NUM.findall(line)])
    width = max((len(r) for r in rows), default=0)
    return np.array([r for r in rows if len(r) == width], float).reshape(-1, width)


def start_dirs(folder: Path) -> list[Path]:
    """The per-start-time directories of a function object's output, by time."""
    out = []
    for p in Path(folder).iterdir() if Path(folder).is_dir() else []:
        try:
            out.append((float(p.name), p))
        except ValueError:
            continue
    return [p for _, p in sorted(out)]


def concatenate(pieces: list[tuple[float, np.ndarray]]) -> np.ndarray:
    """Rows of restart pieces ``(t0, rows)``: each piece cut at the next one's start time.

    A restart from t0 recomputes the steps after t0, so a piece keeps its rows up to and
    including the next piece's t0 (the state the restart read) and none after it.
    """
    keep = []
    for i, (_, rows) in enumerate(pieces):
        if i + 1 < len(pieces):
            rows = rows[rows[:, 0] <= pieces[i + 1][0] * (1 + 1e-12) + 1e-12]
        keep.append(rows)
    width = max((r.shape[1] for r in keep), default=1)
    return np.concatenate(keep) if keep else np.zeros((0, width))


def _files(folder: Path, name: str) -> list[tuple[float, Path]]:
    """The output files of a function object with their run's start time, oldest first.

    A run writes ``<t0>/name.dat``; when that file exists already (a rerun from the same
    start time t0, e.g. after a kill before the first write) v1912 writes
    ``<t0>/<stem>_<t0>.dat`` beside it, which supersedes it. Equal start times are
    ordered by modification time.
    """
    stem = Path(name).stem
    out = []
    for d in start_dirs(folder):
        for f in d.glob(f"{stem}*.dat"):
            if f.name == name or re.fullmatch(rf"{re.escape(stem)}_[-+0-9.eE]+\.dat", f.name):
                out.append((float(d.name), f.stat().st_mtime, f))
    return [(t0, f) for t0, _, f in sorted(out)]


def _series(case: Path, obj: str, name: str) -> np.ndarray:
    pieces = []
    for t0, f in _files(Path(case) / "postProcessing" / obj, name):
        rows = _rows(f)
        if len(rows):
            pieces.append((t0, rows))
    return concatenate(pieces)


def read_loads(case: Path, obj: str = "forces") -> Loads:
    """The force and moment series of a case (every restart piece, each time once)."""
    f = _series(case, obj, "force.dat")
    m = _series(case, obj, "moment.dat")
    n = min(len(f), len(m))
    if n == 0:
        raise FileNotFoundError(f"no {obj} output under {Path(case) / 'postProcessing' / obj}")
    f, m = f[:n], m[:n]
    return Loads(f[:, 0], f[:, 1:4], m[:, 1:4], f[:, 4:7], f[:, 7:10])


def read_yplus(case: Path, patch: str = "buoy") -> np.ndarray:
    """(n, 4) rows ``t, min, max, average`` of y+ on ``patch`` at the write times."""
    pieces = []
    for t0, f in _files(Path(case) / "postProcessing" / "yPlus", "yPlus.dat"):
        rows = []
        for line in f.read_text().splitlines():
            parts = line.split()
            if parts and not line.startswith("#") and len(parts) == 5 and parts[1] == patch:
                rows.append([float(parts[0]), *map(float, parts[2:])])
        if rows:
            pieces.append((t0, np.array(rows)))
    return concatenate(pieces) if pieces else np.zeros((0, 4))


def read_points(path: Path) -> np.ndarray:
    """(n, 3) points of an ASCII ``polyMesh/points`` file."""
    text = Path(path).read_text()
    body = text[text.index("}") + 1 :] if "FoamFile" in text else text
    head, rest = body.split("(", 1)
    n = int(head.split()[-1])
    values = np.array(_NUM.findall(rest[: rest.rindex(")")]), float)
    if values.size != 3 * n:
        raise ValueError(f"{path}: {n} points declared, {values.size // 3} read")
    return values.reshape(n, 3)


def read_layers(log: Path, patch: str = "buoy") -> dict | None:
    """The layers snappyHexMesh asked for and kept on ``patch``, from its log.

    snappyHexMesh prints a table of the layers it will add (``layers``, ``avg thickness[m]``
    near-wall and overall, per patch) before the layer iterations, and one of the layers it
    kept (``layers`` averaged over the faces, ``overall thickness`` [m] and [%] of the
    requested) at the end.

    Returns:
        ``faces``, ``requested`` (layers), ``first_m``, ``total_m`` (requested near-wall and
        overall thickness [m]), ``layers`` (kept, mean over the faces), ``fraction`` (kept
        over requested layers), ``thickness_m`` and ``thickness_pct`` (kept overall
        thickness); None when the log has no layer tables (no layers were asked for).
    """
    try:
        text = Path(log).read_text(errors="replace")
    except OSError:
        return None
    row = re.compile(
        rf"^{re.escape(patch)}\s+(\d+)\s+({_NUM.pattern})\s+({_NUM.pattern})"
        rf"\s+({_NUM.pattern})\s*$",
        re.M,
    )
    asked = kept = None
    for head in re.finditer(
        r"^patch\s+faces\s+layers\s+(avg thickness|overall thickness)", text, re.M
    ):
        m = row.search(text, head.end())
        if m is None:
            continue
        values = (int(m.group(1)), *(float(m.group(k)) for k in (2, 3, 4)))
        if head.group(1) == "avg thickness":
            asked = values
        else:
            kept = values
    if asked is None or kept is None:
        return None
    return {
        "faces": kept[0],
        "requested": int(asked[1]),
        "first_m": asked[2],
        "total_m": asked[3],
        "layers": kept[1],
        "fraction": kept[1] / asked[1] if asked[1] else 0.0,
        "thickness_m": kept[2],
        "thickness_pct": kept[3],
    }
