"""The inertial terms that the paper's Eq. 7 drops, evaluated along a run's body history.

Kirchhoff's equations (docs/buoy.md, "The inertial terms") differ from Eq. 7 as printed by
the added mass's gyroscopic terms: the force ``ω × p_a`` and the moment
``ω × h_a + v × p_a_lin`` with ``[p_a; h_a] = M_a [v; ω]`` (still water). This script reads
``results.h5`` of a leg run, evaluates that force along the recorded body states and prints
its mean and its first two Fourier amplitudes at the excitation period over the last cycles,
in the inertial x and z components (the plane of the leg).

Usage::

    python -m verification.inertia_terms results/demo/results.h5 [--period 5 --cycles 5]
"""

from __future__ import annotations

import argparse
import sys

import h5py
import numpy as np
import tomllib


def dropped_loads(body, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inertial components of the force ``-(ω × p_a)`` [N] and the moment
    ``-(ω × h_a + v × p_a)`` [N m] for each state (n, 13), still water."""
    from buoy.quaternion import rotation_matrix

    ma = body.added_mass
    force, moment = np.empty((len(states), 3)), np.empty((len(states), 3))
    for i, u in enumerate(states):
        v, w = u[7:10], u[10:13]
        pa = ma @ np.concatenate((v, w))
        rt = rotation_matrix(u[3:7]).T
        force[i] = rt @ -np.cross(w, pa[:3])
        moment[i] = rt @ -(np.cross(w, pa[3:]) + np.cross(v, pa[:3]))
    return force, moment


def harmonics(t: np.ndarray, y: np.ndarray, period: float) -> tuple[float, float, float]:
    """Mean, first and second Fourier amplitude of y over whole periods."""
    from fem_mooring.analysis import fourier

    return float(np.mean(y)), fourier(t, y, period)[0], fourier(t, y, period / 2.0)[0]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("results", help="results.h5 of a run with one body")
    p.add_argument("--period", type=float, default=None, help="[s]; default: the scene's")
    p.add_argument("--cycles", type=int, default=5)
    a = p.parse_args(argv)
    from fem_mooring.analysis import window
    from fem_mooring.runner import build_bodies
    from fem_mooring.scene import parse

    with h5py.File(a.results) as h:
        t = h["time"][:]
        (name,) = list(h["bodies"].keys())
        states = h[f"bodies/{name}/state"][:]
        scene = parse(tomllib.loads(h.attrs["scene_toml"]))
    period = a.period or scene.analysis.period
    if period is None:
        print("inertia_terms: --period is needed (the scene has no analysis period)")
        return 2
    body = build_bodies(scene)[0]
    sel = window(t, period, a.cycles)
    f, m = dropped_loads(body, states[sel])
    rows = [("force x [kN]", f[:, 0]), ("force z [kN]", f[:, 2]), ("moment y [kN m]", m[:, 1])]
    print(f"loads Eq. 7 drops, last {a.cycles} cycles of T_p = {period:g} s:")
    for label, y in rows:
        mean, h1, h2 = harmonics(t[sel], y, period)
        print(
            f"  {label:16s} mean {mean / 1e3:7.2f}, first harmonic {h1 / 1e3:6.2f}, "
            f"second harmonic {h2 / 1e3:6.2f}, peak |.| {np.abs(y).max() / 1e3:6.2f}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
