"""The loosely coupled iteration of the leg and the CFD reference (docs/cfd.md).

(a) run the leg with the current coefficients (quad model; DNV's to start, or given
ones); (b) impose the buoy's last periods in OpenFOAM and record the loads; (c) identify
C_M1, C_M2, C_D1, C_D2 from the CFD loads on that motion (:func:`inverse.identify_cfd`,
Eqs. 30-36); (d) rerun the leg with them; repeat until no coefficient changes by more
than ``tol`` (relative).
With ``relax`` = ω < 1 the next coefficients are under-relaxed, C_in + ω (C_out − C_in)
(a fixed point of the plain iteration is one of the relaxed iteration too).
Each step is resumable: a complete leg run is kept, a CFD run resumes from its latest time,
and the iterations recorded in ``iterations.json`` (rewritten after every iteration) are
taken as done, so a rerun with another ω relaxes only the iterations still to come.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

from buoy.geometry import NAMED_BUOYS

from ..errors import NumericalFailure, SceneError

#: Scene keys of the coefficient scale factors (relative to the buoy's DNV row, Table 3).
SCALE_KEYS = {"C_M1": "scale_cm1", "C_M2": "scale_cm2", "C_D1": "scale_cd1", "C_D2": "scale_cd2"}
_DNV_ATTR = {"C_M1": "c_m1", "C_M2": "c_m2", "C_D1": "c_d1", "C_D2": "c_d2"}


def dnv(buoy: str) -> dict[str, float]:
    """The buoy's DNV coefficients (Table 3, rows D^DNV)."""
    cyl = NAMED_BUOYS[buoy]
    return {k: float(getattr(cyl, a)) for k, a in _DNV_ATTR.items()}


def scale_sets(buoy: str, coefficients: dict[str, float], body: int = 0) -> list[str]:
    """``--set`` overrides that give the scene's body these coefficients."""
    ref = dnv(buoy)
    return [f"bodies.{body}.{SCALE_KEYS[k]}={coefficients[k] / ref[k]:.10g}" for k in SCALE_KEYS]


def run_leg(scene: Path, out: Path, sets: list[str]) -> Path:
    """``fem-mooring run SCENE --out OUT --set ...`` unless OUT holds a complete run of
    this scene with these overrides; a complete run of another (its ``scene_hash``) is
    refused, naming OUT."""
    summary = Path(out) / "summary.json"
    done = json.loads(summary.read_text()) if summary.exists() else {}
    if done.get("complete"):
        from ..checkpoint import scene_hash
        from ..scene import load

        if done.get("scene_hash") != scene_hash(load(scene, list(sets)).raw):
            raise SceneError(
                "--out",
                f"{out} holds a complete leg run of another scene or other overrides than "
                f"{' '.join(sets)}: give a new --out or remove {out}",
            )
        return Path(out) / "results.h5"
    cmd = [sys.executable, "-m", "fem_mooring", "run", str(scene), "--out", str(out), "--quiet"]
    for s in sets:
        cmd += ["--set", s]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise NumericalFailure(
            f"the leg run failed (exit {r.returncode}): {r.stderr.strip()[-400:]}"
        )
    return Path(out) / "results.h5"


def _next_in(row: dict) -> dict[str, float]:
    """The coefficients into the iteration after ``row`` (its relaxation, 1 if unrecorded)."""
    w = float(row.get("relax", 1.0))
    a, b = row["coefficients_in"], row["coefficients_out"]
    return {c: a[c] + w * (b[c] - a[c]) for c in SCALE_KEYS}


def start_coefficients(buoy: str, given: dict[str, float] | None) -> dict[str, float]:
    """The coefficients of the first iteration: DNV's (Table 3), with ``given`` ones instead.

    A fixed point does not depend on where the iteration starts; a start near it (e.g. an
    earlier study's last fit) saves CFD runs.  Each value must be positive and finite.
    """
    start = dnv(buoy)
    for k, v in (given or {}).items():
        if k not in SCALE_KEYS:
            raise SceneError("--start", f"{k!r} is not one of {', '.join(SCALE_KEYS)}")
        if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            raise SceneError("--start", f"{k} must be a positive number; got {v!r}")
        start[k] = float(v)
    return start


def _history(
    out: Path, buoy: str, relax: float, start: dict[str, float] | None = None
) -> tuple[dict[str, float], list[dict]]:
    """The recorded rows of ``iterations.json`` and the coefficients into the next one."""
    f = out / "iterations.json"
    rows = json.loads(f.read_text())["rows"] if f.exists() else []
    first = start_coefficients(buoy, start)
    if rows and start is not None:
        old = rows[0]["coefficients_in"]
        if any(abs(old[c] - first[c]) > 1e-12 * abs(first[c]) for c in SCALE_KEYS):
            raise SceneError(
                "--start",
                f"{out} started from {old}, not {first}: give a new --out, or the same start",
            )
    if rows:
        rows[-1]["relax"] = relax  # the step out of the last row is this call's (pinned below)
    return (_next_in(rows[-1]) if rows else first), rows


def _pin(folder: Path, coefficients: dict[str, float]) -> None:
    """Record the coefficients an iteration runs with; refuse a folder run with others."""
    f = folder / "coefficients_in.json"
    if f.exists():
        old = json.loads(f.read_text())
        if any(abs(old[c] - coefficients[c]) > 1e-12 * abs(coefficients[c]) for c in SCALE_KEYS):
            raise SceneError(
                "--out",
                f"{folder} was started with other coefficients ({old}); this call would run it "
                f"with {coefficients}: give a new --out or remove {folder}",
            )
        return
    folder.mkdir(parents=True, exist_ok=True)
    f.write_text(json.dumps(coefficients, indent=1) + "\n")


def iterate(
    scene: Path,
    out: Path,
    *,
    buoy: str,
    cfd: Callable[[Path, Path], dict],
    leg: Callable[[Path, Path, list[str]], Path] = run_leg,
    tol: float = 0.02,
    max_iter: int = 5,
    relax: float = 1.0,
    leg_sets: list[str] = (),
    start: dict[str, float] | None = None,
) -> dict:
    """Iterate (a)-(d) to a fixed point of the coefficients.

    Args:
        scene: the leg's scene.  out: the study folder (``it<k>/leg``, ``it<k>/cfd``).
        buoy: its buoy's name (for the DNV start and the scale factors).
        cfd: ``cfd(results_h5, folder) -> summary`` with ``inverse_quad`` (one CFD run).
        leg: ``leg(scene, folder, sets) -> results_h5``.  tol: relative change [-].
        max_iter: most iterations (the recorded ones included).
        relax: under-relaxation ω in (0, 1] of the coefficients carried forward [-].
        leg_sets: scene overrides of every leg run (e.g. ``lines.line2.end.period=4``),
            before the coefficients' scale factors.
        start: coefficients of the first iteration in place of DNV's (any subset of
            C_M1, C_M2, C_D1, C_D2; :func:`start_coefficients`); a recorded study must
            have started from them.
    Returns:
        ``{"converged", "iterations", "coefficients", "rows"}`` (also ``iterations.json``).
    """
    if not (0 < tol < 1 and 1 <= max_iter <= 50):
        raise SceneError(
            "iterate", f"tol in (0, 1) and max_iter in [1, 50] needed; got {tol}, {max_iter}"
        )
    if not 0 < relax <= 1:
        raise SceneError("--relax", f"an under-relaxation in (0, 1] needed; got {relax}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    current, rows = _history(out, buoy, relax, start)
    result = {"converged": False, "iterations": len(rows), "coefficients": current, "rows": rows}
    if rows and rows[-1]["change"] < tol:
        result.update(converged=True, coefficients=rows[-1]["coefficients_out"])
        return result
    for k in range(len(rows) + 1, max_iter + 1):
        _pin(out / f"it{k}", current)
        h5 = leg(scene, out / f"it{k}" / "leg", [*leg_sets, *scale_sets(buoy, current)])
        summary = cfd(h5, out / f"it{k}" / "cfd")
        new = {c: float(summary["inverse_quad"]["coefficients"][c]) for c in SCALE_KEYS}
        change = max(abs(new[c] - current[c]) / abs(current[c]) for c in SCALE_KEYS)
        rows.append(
            {
                "iteration": k,
                "coefficients_in": current,
                "coefficients_out": new,
                "change": change,
                "relax": relax,
                "cost": summary.get("cost"),
            }
        )
        result.update(iterations=k, coefficients=new, converged=change < tol)
        (out / "iterations.json").write_text(json.dumps(result, indent=1) + "\n")
        if change < tol:
            break
        current = _next_in(rows[-1])
    return result
