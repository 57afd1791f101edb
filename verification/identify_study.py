"""Synthetic buoy histories for the inverse model, and the coefficient-recovery study.

A buoy history is generated without cables: the :class:`buoy.RigidBody` (quad or ind drag,
Kirchhoff's equations) is integrated by ``scipy.integrate.solve_ivp`` (DOP853, tight
tolerances), driven at its attachment point B by a prescribed mooring force

    T(t) = T0 - K (B - B0) - c dB/dt + r(t) [F_x sin(w t), 0, F_z sin(w t + phi)],

a linear spring-damper to B's rest position B0 (pretension T0 balancing the net buoyancy)
plus a fairlead-like periodic pull with a half-cosine ramp r(t); w = 2 pi / T_p. The force
pulls B, below the centre of mass, so it excites surge, heave and pitch. The forces are
recorded at the samples exactly as the body received them, so an inverse model consistent
with the forward model recovers the coefficients up to the differentiation error.

    python -m verification.identify_study [--periods 4,5,6,7,8,9,10] [--json PATH]

prints the recovery table (true, quad fit, ind fit, the paper's form) and the noise study.
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

import buoy
from buoy.identify import BodySeries, BuoyDescription, identify

#: The scaled coefficients of the recovery tests: C_M1 x 1.2, C_D1 x 0.7, C_D2 x 3.
SCALES = {"scale_cm1": 1.2, "scale_cd1": 0.7, "scale_cd2": 3.0}


@dataclass(frozen=True)
class Forcing:
    """The prescribed mooring force at B (module docstring); SI units.

    Attributes:
        stiffness: K [N/m]. damping: c [N s/m]. amplitude_x, amplitude_z: F_x, F_z [N].
        phase_z: phi [rad]. ramp_periods: length of the ramp [T_p].
    """

    stiffness: float = 15e3
    damping: float = 2e3
    amplitude_x: float = 15e3
    amplitude_z: float = 10e3
    phase_z: float = 1.0
    ramp_periods: float = 1.0


def true_coefficients(cylinder) -> dict:
    """``{C_M1, C_M2, C_D1, C_D2}`` of a cylinder."""
    c = cylinder
    return {"C_M1": c.c_m1, "C_M2": c.c_m2, "C_D1": c.c_d1, "C_D2": c.c_d2}


def synthetic_history(
    cylinder,
    period: float,
    *,
    model: str = "quad",
    cycles: int = 4,
    dt: float = 0.02,
    forcing: Forcing = Forcing(),
    inertia_form: str = "kirchhoff",
    rtol: float = 1e-10,
):
    """Integrate the driven buoy; returns ``(BodySeries, BuoyDescription)``.

    Args:
        cylinder: the buoy and its (true) coefficients. period: T_p [s].
        model: drag model of the forward run. cycles: periods after the ramp.
        dt: output step [s]. forcing: the mooring force. inertia_form: the body's form.
        rtol: relative tolerance of DOP853 (atol = rtol x 1e-2).
    """
    body = buoy.RigidBody.from_cylinder(cylinder, model, inertia_form=inertia_form)
    om = body.attachment_points[0]
    b0 = np.array([20.0, 0.0, -35.0])
    u0 = buoy.make_state(b0 - om)
    t0 = np.array([0.0, 0.0, -(body.rho * body.volume - body.mass) * body.gravity])
    w = 2.0 * math.pi / period
    t_ramp = forcing.ramp_periods * period
    f = forcing

    def force(t, u):
        pos, vel = body.attachment_state(u)
        r = 0.5 * (1.0 - math.cos(math.pi * min(t / t_ramp, 1.0))) if t_ramp > 0 else 1.0
        pull = r * np.array(
            [f.amplitude_x * math.sin(w * t), 0.0, f.amplitude_z * math.sin(w * t + f.phase_z)]
        )
        return (t0 - f.stiffness * (pos[0] - b0) - f.damping * vel[0] + pull)[None, :]

    t_end = t_ramp + cycles * period
    times = np.arange(0.0, t_end + 0.5 * dt, dt)
    sol = solve_ivp(
        lambda t, u: body.rhs(t, u, force(t, u)),
        (0.0, times[-1]),
        u0,
        method="DOP853",
        t_eval=times,
        rtol=rtol,
        atol=rtol * 1e-2,
    )
    if not sol.success:
        raise RuntimeError(f"synthetic history: solve_ivp failed ({sol.message})")
    states = sol.y.T
    forces = np.array([force(t, u) for t, u in zip(times, states)])
    return BodySeries.from_states(times, states, forces), BuoyDescription.from_body(body)


def relative_errors(fit, truth: dict) -> dict:
    """``(fitted - true) / true`` per coefficient."""
    return {k: fit.coefficients[k] / truth[k] - 1.0 for k in truth}


def add_force_noise(series: BodySeries, level: float, seed: int = 0) -> BodySeries:
    """A copy with white noise of standard deviation ``level`` x rms of each force
    component (over the record) added to the forces."""
    rng = np.random.default_rng(seed)
    f = series.forces
    rms = np.sqrt(np.mean(f**2, axis=0))
    noisy = f + level * rms * rng.standard_normal(f.shape)
    return BodySeries(
        series.time, series.position, series.quaternion, series.velocity, series.omega, noisy
    )


def study(periods=(4, 5, 6, 7, 8, 9, 10), buoy_name: str = "D0", cycles: int = 4) -> dict:
    """Recovery of the scaled coefficients at each period by quad, ind and the paper's form."""
    cyl = buoy.named_buoy(buoy_name, **SCALES)
    truth = true_coefficients(cyl)
    rows = []
    for tp in periods:
        series, desc = synthetic_history(cyl, tp, cycles=cycles)
        row = {"period": tp}
        for label, kw in (
            ("quad", {}),
            ("ind", {"model": "ind"}),
            ("quad_paper_form", {"inertia_form": "paper"}),
        ):
            fit = identify(series, desc, tp, cycles=cycles - 1, **kw)
            row[label] = {
                "coefficients": fit.coefficients,
                "error": relative_errors(fit, truth),
                "condition_number": fit.condition_number,
                "relative_residual": fit.relative_residual,
            }
        rows.append(row)
    return {"buoy": buoy_name, "true": truth, "rows": rows}


def _table(res: dict) -> str:
    names = list(res["true"])
    out = ["T_p fit " + " ".join(f"{n:>14s}" for n in names) + "   cond  |r|/|b|"]
    out.append("true     " + " ".join(f"{res['true'][n]:14.4f}" for n in names))
    for row in res["rows"]:
        for label in ("quad", "ind", "quad_paper_form"):
            r = row[label]
            cells = " ".join(
                f"{r['coefficients'][n]:7.4f}({100 * r['error'][n]:+5.1f}%)" for n in names
            )
            out.append(
                f"{row['period']:>3g} {label:<5.5s} {cells} {r['condition_number']:6.1f}"
                f" {r['relative_residual']:.1e}"
            )
    return "\n".join(out)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--periods", default="4,5,6,7,8,9,10")
    p.add_argument("--buoy", default="D0")
    p.add_argument("--json", default=None)
    a = p.parse_args(argv)
    res = study([float(x) for x in a.periods.split(",")], a.buoy)
    print(_table(res))
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(res, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
