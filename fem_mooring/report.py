"""The mooring-leg summary of a run (paper §4.4) and its figure."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .analysis import fourier, phase_x, pitch_angle, refined_peak_periods, tension_range
from .analysis import window as cycle_window


def _point_x(scene, rec, k: int, which: int, t: np.ndarray) -> np.ndarray:
    """x(t) [m] of a line end: from its body or its prescribed motion."""
    spec = scene.lines[k]
    e = spec.start if which == 0 else spec.end
    if e.body is not None:
        bi, pi = e.body
        body = rec.dynamic.bodies[bi]
        return np.array([body.attachment_state(U)[0][pi][0] for U in rec.body_states[bi]])
    if e.motion is not None:
        return np.array([e.motion(tt)[0][0] for tt in t])
    return np.full(len(t), float(np.asarray(e.position)[0]))


def _leg_direction(scene) -> np.ndarray:
    """Horizontal unit vector from the first line's start to the last line's end."""
    a = np.asarray(scene.lines[0].start.position, float)
    c = np.asarray(scene.lines[-1].end.position, float)
    e = (c - a) * [1.0, 1.0, 0.0]
    n = np.linalg.norm(e)
    return e / n if n > 0 else np.array([1.0, 0.0, 0.0])


def leg_summary(scene, rec) -> dict:
    """Amplitudes, phase, tension ranges, slack flags and decay peaks of a run.

    Keys: ``T0_<P>`` (and its ``_vector``, ``_horizontal``, ``_vertical`` parts [N]),
    ``tension_range_<P>``, ``tension_min_<P>`` for each analysis point P;
    ``slack_<line>``, ``slack_fraction_<line>``; for the first body ``surge_amplitude``,
    ``heave_amplitude`` [m], ``pitch_amplitude`` [rad]; ``phase_x`` [rad] between the
    x-motions of the first two points (Eq. 27); ``decay_peak_periods`` [s] when the scene
    asks for a spectrum.  Ranges and amplitudes use the last ``cycles`` excitation periods.
    """
    a = scene.analysis
    t = np.asarray(rec.times)
    sel = cycle_window(t, a.period, a.cycles) if a.period else np.ones(len(t), bool)
    if a.period and t[-1] - t[0] < a.cycles * a.period * (1 - 1e-9):
        sel = np.ones(len(t), bool)
    out: dict = {"analysis_window_s": [float(t[sel][0]), float(t[sel][-1])]}
    for name, (k, which) in a.points.items():
        T = np.asarray(rec.tension[k])[:, which]
        out[f"T0_{name}"] = float(T[0])
        v = np.asarray(rec.tension_vector[k][0])[which]
        out[f"T0_{name}_vector"] = [float(c) for c in v]
        out[f"T0_{name}_horizontal"] = float(np.hypot(v[0], v[1]))
        out[f"T0_{name}_vertical"] = float(v[2])
        out[f"tension_range_{name}"] = tension_range(T[sel])
        out[f"tension_min_{name}"] = float(T[sel].min())
    for k, line in enumerate(rec.system.lines):
        eps = np.array([e.min() for e in rec.strain[k]])[sel]
        out[f"slack_{line.spec.name}"] = bool(np.any(eps <= 0.0))
        out[f"slack_fraction_{line.spec.name}"] = float(np.mean(eps <= 0.0))
    if rec.n_bodies and a.period:
        U = np.asarray(rec.body_states[0])
        theta = pitch_angle(U[:, 3:7], _leg_direction(scene))
        ts = t[sel]
        out["surge_amplitude"] = fourier(ts, U[sel, 0], a.period)[0]
        out["heave_amplitude"] = fourier(ts, U[sel, 2], a.period)[0]
        out["pitch_amplitude"] = fourier(ts, theta[sel], a.period)[0]
        pts = list(a.points.values())
        if len(pts) >= 2:
            xb = _point_x(scene, rec, *pts[0], t)
            xc = _point_x(scene, rec, *pts[1], t)
            out["phase_x"] = phase_x(xb[sel], xc[sel])
    if a.window and a.points:
        k, which = next(iter(a.points.values()))
        T = np.asarray(rec.tension[k])[:, which]
        if t[-1] >= a.window[1] - 1e-9:
            peaks = refined_peak_periods(t, T - T[0], *a.window, n=2)
            out["decay_peak_periods"] = [p for p, _ in peaks]
            out["decay_peak_uncertainty_s"] = [u for _, u in peaks]
    return out


def plot_leg(path: Path, scene, rec) -> None:
    """Tensions at the analysis points and the first body's surge, heave and pitch."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.asarray(rec.times)
    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for name, (k, which) in scene.analysis.points.items():
        T = np.asarray(rec.tension[k])[:, which]
        ax[0].plot(t, (T - T[0]) / 1e3, label=f"τ at {name}")
    ax[0].set(ylabel="τ = T − T0 [kN]")
    ax[0].legend()
    if rec.n_bodies:
        U = np.asarray(rec.body_states[0])
        ax[1].plot(t, U[:, 0] - U[0, 0], label="surge η_x [m]")
        ax[1].plot(t, U[:, 2] - U[0, 2], label="heave η_z [m]")
        ax[1].plot(
            t, np.degrees(pitch_angle(U[:, 3:7], _leg_direction(scene))), label="pitch θ [deg]"
        )
        ax[1].legend()
    ax[1].set(xlabel="t [s]")
    fig.tight_layout()
    tmp = path.with_name(f".{path.name}.tmp")
    fig.savefig(tmp, dpi=110, format="png")
    tmp.replace(path)
    plt.close(fig)
