"""C_M1, C_M2, C_D1, C_D2 from the CFD loads on a fem_mooring run's motion (docs/cfd.md).

The paper's inverse model (§6.3, Eqs. 30-36, as corrected in :mod:`buoy.identify`) fits
the coefficients to ``F_a + F_d = F*``, with F* built from the body motion and the mooring
forces. With a prescribed-motion CFD run the hydrodynamic load is measured directly, so
the same rows hold with the CFD force and moment on the right-hand side:

    A C = [F_cfd; M_cfd] (body components, about the centre) - d_3

with A the columns of the chosen drag model (``quad``: the GLL strip quadrature, Eqs.
12-13; ``ind``: Eqs. 19-20) and the Kirchhoff added-mass terms, d_3 the shear drag. The
samples are the run's output times inside the imposed window.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from buoy.identify import COEFFICIENTS, PLANAR_DOFS, InverseModel, solve
from buoy.quaternion import rotation_matrix
from buoy.records import BuoyDescription
from buoy.signal import differentiate

from .results import Loads


def _read_run(path: Path, body: str | None):
    import h5py

    path = Path(path)
    path = path / "results.h5" if path.is_dir() else path
    with h5py.File(path, "r") as f:
        name = body or next(iter(f["bodies"]))
        g = f[f"bodies/{name}"]
        return f["time"][:], g["state"][:], BuoyDescription.from_attrs(dict(g.attrs))


def identify_cfd(
    results: Path,
    loads: Loads,
    *,
    start: float,
    window: tuple[float, float],
    origin_time: float | None = None,
    model: str = "quad",
    body: str | None = None,
    dofs=PLANAR_DOFS,
) -> dict:
    """Fit ``C = [C_M1, C_M2, C_D1, C_D2]`` to CFD loads on the motion of a run.

    Args:
        results: the run's results.h5 (or its directory) whose motion was imposed.
        loads: the CFD loads (time from 0 at the run's time ``start``; moment about the
            body's position at ``start``, the mesh origin).
        start: run time [s] of the table's first sample.  window: CFD times [s] to fit.
        origin_time: run time [s] at which the body's centre is at the mesh origin, the
            point the CFD moment is about (default ``start``; ``start + preroll`` for a
            table with a pre-roll, :func:`fem_mooring.cfd.trajectory.upright`).
        model: ``"quad"`` or ``"ind"``.  dofs: body-frame equations (surge, heave, pitch).
    Returns:
        :func:`buoy.identify.solve`'s dictionary and ``n_samples``, ``window``.
    """
    t_run, states, buoy = _read_run(results, body)
    vel = states[:, 7:13]
    acc = differentiate(t_run, vel, "savgol")
    tc = t_run - start
    keep = (tc >= window[0] - 1e-9) & (tc <= window[1] + 1e-9) & (tc <= loads.time[-1])
    if keep.sum() < 10:
        raise ValueError(f"window {window} s holds {keep.sum()} output samples of the run")
    force = np.column_stack([np.interp(tc[keep], loads.time, loads.force[:, i]) for i in range(3)])
    moment = np.column_stack(
        [np.interp(tc[keep], loads.time, loads.moment[:, i]) for i in range(3)]
    )
    t_origin = start if origin_time is None else origin_time
    origin = states[np.argmin(np.abs(t_run - t_origin)), :3]
    moment = moment - np.cross(states[keep, :3] - origin, force)  # about the centre
    inv = InverseModel(buoy, model, "kirchhoff", dofs)
    rows, rhs = [], []
    for s, a, f, m in zip(states[keep], acc[keep], force, moment, strict=True):
        r = rotation_matrix(s[3:7])  # inertial -> body components (Eq. 3)
        a6, d3 = inv.hydro_columns(s, a)
        b6 = np.concatenate([r @ f, r @ m]) - d3
        rows.append(a6[list(dofs)])
        rhs.append(b6[list(dofs)])
    out = solve(np.vstack(rows), np.concatenate(rhs), names=COEFFICIENTS)
    out.update(
        n_samples=int(keep.sum()), window=(float(tc[keep][0]), float(tc[keep][-1])), model=model
    )
    return out
