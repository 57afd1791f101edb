"""Meshing and running a case, resumable from OpenFOAM's latest time (docs/cfd.md).

Stages: blockMesh, snappyHexMesh -overwrite, checkMesh, the fields copied from ``0.orig``,
then pimpleFoam. A finished stage leaves ``.done-<stage>``; a rerun skips it. pimpleFoam
always starts from the latest complete time directory (``startFrom latestTime``), so a
killed run continues where it was written last. The cost of every stage (wall and CPU
time [s]) goes to ``cost.json``.
"""

from __future__ import annotations

import json
import re
import resource
import shutil
import sys
import time
from pathlib import Path

from . import foam

#: The fields of a k-omega case (a case's own are those of its ``0.orig``: :func:`fields`).
FIELDS = ("U", "p", "k", "omega", "nut")
_TIME = re.compile(r"^Time = ([-+0-9.eE]+)\s*$")
_CELLS = re.compile(r"^\s*cells:\s+(\d+)", re.M)


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _stage(case: Path, name: str, tool: str, *args: str, nice: int, **kw) -> None:
    """Run a tool once: skipped when ``.done-<name>`` exists; cost recorded."""
    mark = case / f".done-{name}"
    if mark.exists():
        return
    c0, w0 = _cpu(), time.monotonic()
    foam.run_tool(case, tool, *args, nice=nice, **kw)
    _record_cost(case, name, time.monotonic() - w0, _cpu() - c0)
    mark.touch()


def _record_cost(case: Path, name: str, wall: float, cpu: float) -> None:
    path = case / "cost.json"
    cost = json.loads(path.read_text()) if path.exists() else {}
    prev = cost.get(name, {"wall_s": 0.0, "cpu_s": 0.0})
    cost[name] = {"wall_s": round(prev["wall_s"] + wall, 2), "cpu_s": round(prev["cpu_s"] + cpu, 2)}
    path.write_text(json.dumps(cost, indent=1) + "\n")


def build_mesh(case: Path, nice: int = 10) -> int:
    """blockMesh, snappyHexMesh, checkMesh and the initial fields; returns the cell count.

    The three mesh stages are redone together unless all of them finished (a kill inside
    snappyHexMesh -overwrite may leave a half-written ``constant/polyMesh``).
    """
    case = Path(case)
    if not (case / ".done-checkMesh").exists():
        for name in ("blockMesh", "snappyHexMesh", "fields"):
            (case / f".done-{name}").unlink(missing_ok=True)
    _stage(case, "blockMesh", "blockMesh", nice=nice)
    _stage(case, "snappyHexMesh", "snappyHexMesh", "-overwrite", nice=nice)
    _stage(case, "checkMesh", "checkMesh", "-constant", nice=nice)
    if not (case / ".done-fields").exists():
        shutil.rmtree(case / "0", ignore_errors=True)
        shutil.copytree(case / "0.orig", case / "0")
        (case / ".done-fields").touch()
    return cell_count(case)


def cell_count(case: Path) -> int:
    """Cells reported by checkMesh (0 before it ran)."""
    m = (
        _CELLS.search((Path(case) / "log.checkMesh").read_text())
        if (Path(case) / "log.checkMesh").exists()
        else None
    )
    return int(m.group(1)) if m else 0


def time_dirs(case: Path) -> list[tuple[float, Path]]:
    """Time directories of the case, sorted by time."""
    out = []
    for p in Path(case).iterdir():
        try:
            out.append((float(p.name), p))
        except ValueError:
            continue
    return sorted(out)


#: The last line of every file OpenFOAM writes in ASCII.
_END = "// ************************************************************************* //"


def _written(path: Path) -> bool:
    """Whether an ASCII OpenFOAM file exists and ends with its closing line."""
    try:
        with open(path, "rb") as f:
            f.seek(max(0, path.stat().st_size - 200))
            return f.read().decode(errors="replace").rstrip().endswith(_END)
    except OSError:
        return False


def fields(case: Path) -> tuple[str, ...]:
    """The fields every time directory of the case holds: those it was written with."""
    orig = Path(case) / "0.orig"
    return tuple(sorted(f.name for f in orig.iterdir())) if orig.is_dir() else FIELDS


def drop_incomplete(case: Path) -> float:
    """Remove time directories above 0 with a field or the points cut by a kill.

    Returns:
        The latest complete time [s] (0 when none), where pimpleFoam restarts.
    """
    latest, names = 0.0, fields(case)
    for t, p in time_dirs(case):
        files = [p / f for f in names] + [p / "polyMesh" / "points"]
        if t > 0 and not all(_written(f) for f in files):
            shutil.rmtree(p)
        else:
            latest = max(latest, t)
    return latest


def solve(case: Path, end_time: float, nice: int = 10, progress: bool = True) -> float:
    """Run pimpleFoam up to ``end_time`` [s] from the latest time; returns the time reached."""
    case = Path(case)
    start = drop_incomplete(case)
    if start >= end_time - 1e-9:
        return start
    from ..console import Progress

    w0, c0 = time.monotonic(), _cpu()
    bar = Progress(start, end_time, enabled=progress and sys.stderr.isatty())
    steps = [0]

    def on_line(line: str) -> None:
        m = _TIME.match(line)
        if m:
            steps[0] += 1
            bar.update(float(m.group(1)), steps[0])

    try:
        foam.run_tool(case, "pimpleFoam", nice=nice, append=start > 0, on_line=on_line)
    finally:
        bar.close()
        _record_cost(case, "pimpleFoam", time.monotonic() - w0, _cpu() - c0)
    return end_time
