"""One CFD reference run from options and a motion: generate, mesh, solve, summarise.

The run folder keeps ``fem_mooring_case.json`` (options, domain, the table's hash); a
second call with the same inputs resumes, with different inputs it refuses. The summary
(``summary.json``: cells, the layers asked for and kept, y+, cost, fitted coefficients) and
the loads (``loads.npz``) are written only once pimpleFoam has reached the end time.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from ..errors import SceneError
from . import case as case_mod
from . import coefficients, mesh, results, run
from .options import CaseOptions
from .trajectory import Trajectory, format_table


def _digest(opts: CaseOptions, traj: Trajectory) -> str:
    values = opts.to_dict()
    if values["turbulence"] == "kOmegaSST":
        del values["turbulence"]  # the default: the digest of the cases written before it
    text = json.dumps(values, sort_keys=True) + format_table(traj)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def prepare(out: Path, opts: CaseOptions, traj: Trajectory) -> dict:
    """Write the case into ``out`` unless it holds this very case already (then resume)."""
    out = Path(out)
    meta_path = out / case_mod.META
    digest = _digest(opts, traj)
    if meta_path.exists():
        meta = json.loads(meta_path.read_text())
        if meta.get("digest") != digest:
            raise SceneError(
                "--out",
                f"{out} holds a different case (other options or motion); choose another folder",
            )
        return meta
    if out.exists() and any(out.iterdir()):
        raise SceneError("--out", f"{out} exists and is not a fem_mooring CFD case")
    meta = case_mod.write_case(out, opts, traj)
    meta["digest"] = digest
    meta_path.write_text(json.dumps(meta, indent=1) + "\n")
    return meta


def execute(
    out: Path,
    opts: CaseOptions,
    traj: Trajectory,
    *,
    nice: int = 10,
    progress: bool = True,
    fit_window: tuple[float, float] | None = None,
    fit: str = "surge",
    source: Path | None = None,
) -> dict:
    """Prepare, mesh and solve; return (and write) the summary.

    Args:
        fit_window: window [s] of the coefficient fit (none when None).
        fit: ``"surge"`` (C_M, C_D along x, :func:`coefficients.fit_oscillation`) or
            ``"body"`` (C_M1, C_D1, C_M2, C_D2 in body components, :func:`coefficients.fit_body`,
            and with ``source`` the inverse model of :func:`inverse.identify_cfd`).
        source: the results.h5 the motion was taken from.
    """
    out = Path(out)
    meta = prepare(out, opts, traj)
    cells = run.build_mesh(out, nice=nice)
    mesh.check_layers(opts, results.read_layers(out / "log.snappyHexMesh"))
    run.solve(out, opts.end_time, nice=nice, progress=progress)
    loads = results.read_loads(out)
    np.savez(
        out / "loads.npz",
        time=loads.time,
        force=loads.force,
        moment=loads.moment,
        pressure_force=loads.pressure_force,
        viscous_force=loads.viscous_force,
    )
    yp = results.read_yplus(out)
    spec = mesh.layer_spec(opts)
    summary = {
        "buoy": opts.buoy,
        "mesh": opts.mesh,
        "cells": cells,
        "blockage": meta["blockage"],
        "domain": meta["domain"],
        "body_cell_m": meta["body_cell"],
        "t_end": float(loads.time[-1]),
        "steps": int(len(loads.time)),
        "yplus_max": float(yp[:, 2].max()) if len(yp) else None,
        "yplus_mean": float(yp[:, 3].mean()) if len(yp) else None,
        "layer_spec": spec.to_dict() if spec is not None else None,
        "layers": results.read_layers(out / "log.snappyHexMesh"),
        "cost": json.loads((out / "cost.json").read_text()),
    }
    if fit_window is not None:
        summary["fit"] = _fit(loads, traj, opts, fit_window, fit)
        if fit == "body" and source is not None:
            from .inverse import identify_cfd

            summary["inverse_quad"] = identify_cfd(
                source,
                loads,
                start=traj.start,
                window=fit_window,
                origin_time=traj.start + traj.preroll,
            )
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    return summary


def _fit(loads, traj: Trajectory, opts: CaseOptions, window, kind: str) -> dict:
    """The coefficient fit of the summary (see :func:`execute`)."""
    cyl = opts.cylinder
    geo = {"rho": opts.rho, "volume": cyl.volume, "diameter": cyl.diameter, "height": cyl.height}
    if kind == "surge":
        f = coefficients.fit_oscillation(loads, traj, window=window, **geo)
        return {"c_m": f.c_m, "c_d": f.c_d, "r2": f.r2, "window": f.window}
    b = coefficients.fit_body(loads, traj, window=window, **geo)
    return {
        k: getattr(b, k)
        for k in ("c_m1", "c_d1", "c_m2", "c_d2", "r2_transverse", "r2_axial", "window")
    }
