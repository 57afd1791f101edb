"""fem_mooring and MoorDyn agree where their models agree: Line 2 alone, and the buoy.

The buoy: MoorDyn's body ``CdA`` parsing (a six-entry CdA drops the body-x entry), the
mapped D0 (a body with a Rod fixed to it) against the analytic terminal rise speeds, and
against ``buoy.RigidBody`` with ``inertia_form = "moordyn"`` in free motion.  Seconds each.

Skipped when the optional peer is missing (``make peers`` installs it).  The full
side-by-side study is ``python -m verification.peer_study`` (docs/reproduction.md).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fem_mooring import scene as scene_mod
from tests.helpers import CASES
from verification import peer_moordyn as pm

pytestmark = pytest.mark.skipif(not pm.available(), reason=pm.MISSING)

#: Two different discretisations of the same cable model: tension ranges within 3 %.
CABLE_AGREEMENT = 0.03


def test_cable_only_tension_ranges_agree(tmp_path):
    from fem_mooring.runner import run_scene

    sets = ["discretisation.degree=2", "lines.line2.elements=5"]
    sc = scene_mod.load(CASES / "line2_cyclic.toml", sets)
    ours = run_scene(sc, tmp_path, log=lambda *a: None)["lines"]["line2"]
    md = pm.summary(sc, pm.run(sc, segments={"line2": 20}, dt=1e-3))
    assert md["tension_range_B"] == pytest.approx(ours["tension_range_start"], rel=CABLE_AGREEMENT)
    assert md["tension_range_C"] == pytest.approx(ours["tension_range_end"], rel=CABLE_AGREEMENT)


# --- the buoy: MoorDyn's body CdA parsing and the body-fixed Rod mapping -----------------

RHO, G = 1025.0, 9.81
_OPTIONS = """---------------------- OPTIONS -----------------------------------------
0 writeLog
{dt} dtM
{scheme} tScheme
9.81 g
1025 rho
200 WtrDpth
--------------------- need this line -------------------------------------------------
"""


def _free_body(tmp_path, sections: str, t_out, dt: float = 1e-3, scheme: str = "RK4"):
    """Run a MoorDyn file of free bodies without lines; body 1's state at the times t_out."""
    import moordyn

    path = tmp_path / "body.txt"
    head = "--------------------- MoorDyn Input File ---------------\nfree body\n"
    path.write_text(head + sections + _OPTIONS.format(dt=dt, scheme=scheme))
    with pm._Quiet():
        system = moordyn.Create(str(path))
        moordyn.SetVerbosity(system, 0)
        assert moordyn.Init_NoIC(system, [], []) == 0
        body = moordyn.GetBody(system, 1)
        out = [moordyn.GetBodyState(body)]
        for t0, t1 in zip(t_out[:-1], t_out[1:], strict=True):
            moordyn.Step(system, [], [], t0, t1 - t0)
            out.append(moordyn.GetBodyState(body))
        moordyn.Close(system)
    return [(np.asarray(r, float), np.asarray(v, float)) for r, v in out]


def _plain_body(cda: str) -> str:
    """A sinking body (2000 kg, 1 m^3) pitched 90 deg, so that its x axis is vertical."""
    return (
        "---------------------- BODIES ---------------------------------------\n"
        "ID Attachment X0 Y0 Z0 r0 p0 y0 Mass CG* I* Volume CdA* Ca*\n"
        "(#) (word) (m) (m) (m) (deg) (deg) (deg) (kg) (m) (kg-m^2) (m^3) (m^2) (-)\n"
        f"1 Free 0 0 -100 0 90 0 2000 0 100 1 {cda} 0\n"
    )


def test_moordyn_six_entry_cda_drops_the_body_x_entry(tmp_path):
    """MoorDyn v2's body CdA parsing (module docstring of verification/peer_moordyn.py).

    Pitched 90 deg, the body sinks along its x axis: with ``CdA = 2|0|0|0|0|0`` it falls
    without drag, with the single entry ``2`` it reaches √(2 W / (ρ CdA)).
    """
    w = (2000.0 - RHO) * G
    t = [0.0, 3.0]
    free = _free_body(tmp_path, _plain_body("2|0|0|0|0|0"), t)[-1][1]
    assert free[2] == pytest.approx(-w / 2000.0 * 3.0, rel=1e-6)
    t = list(np.arange(0.0, 10.01, 1.0))
    single = _free_body(tmp_path, _plain_body("2"), t)[-1][1]
    assert single[2] == pytest.approx(-math.sqrt(2.0 * w / (RHO * 2.0)), rel=1e-4)


def _mapped_d0(pitch_deg: float, point_volume: float | None = None) -> str:
    import buoy

    cyl = buoy.D0
    bodies, rods = pm.body_sections(cyl, "quad", RHO, (0.0, 0.0, -50.0), pitch_deg)
    points = ""
    if point_volume is not None:  # a massless point at B with buoyancy rho g V_p (V_p < 0)
        points = (
            "---------------------- POINTS ---------------------------------------\n"
            "ID Attachment X Y Z Mass Volume CdA Ca\n"
            "(#) (word/ID) (m) (m) (m) (kg) (m^3) (m^2) (-)\n"
            f"1 Body1 0 0 {cyl.z_b:.10g} 0 {point_volume:.10g} 0 0\n"
        )
    return bodies + rods + points


@pytest.mark.parametrize(
    ("pitch_deg", "cda"),
    [
        (90.0, lambda c: c.c_d1 * c.diameter * c.height),  # across the axis (the body-x axis)
        (0.0, lambda c: c.c_d2 * math.pi * c.diameter**2 / 4 + c.c_d3 * c.diameter * c.height),
    ],
)
def test_mapped_buoy_terminal_rise_speed(tmp_path, pitch_deg, cda):
    """D0 as a body with its Rod rises at √(2 (B − W) / (ρ CdA)) with Eq. 11's CdA."""
    import buoy

    c = buoy.D0
    t = list(np.arange(0.0, 8.01, 0.5))
    (r0, _), *_, (r1, v1) = _free_body(tmp_path, _mapped_d0(pitch_deg), t)
    net = (RHO * c.volume - c.mass) * G
    assert v1[2] == pytest.approx(math.sqrt(2.0 * net / (RHO * cda(c))), rel=1e-4)
    np.testing.assert_allclose(v1[[0, 1, 3, 4, 5]], 0.0, atol=1e-9)  # no drift, no rotation


#: A tilted D0 released under a weight at B: MoorDyn (Rod of 40 segments, RK4 at 1 ms)
#: against buoy.RigidBody with MoorDyn's inertial form (quad, 33 GLL points, DOP853 at
#: 1e-10) differ by 1.0 mm and 2.0e-4 rad (the two discretisations of the drag integral and
#: MoorDyn's step); Kirchhoff's form is metres and a radian away.
FREE_BODY_POSITION_TOL = 2e-3  # [m] over 8 s and about 40 m of travel
FREE_BODY_PITCH_TOL = 5e-4  # [rad] of pitch swings of about 0.5 rad


def test_mapped_buoy_moves_as_fem_moordyn_form(tmp_path):
    """Same free motion in both codes with ``inertia_form = "moordyn"``; Kirchhoff's differs.

    D0 tilted by 30 deg, at rest, with a massless weight ρ g · 1 m^3 at B: it rises,
    drifts and swings in pitch (added mass across and along the axis, the rotational added
    mass, drag across and along the axis and the drag moment of Eq. 12 all act).  The
    Munk moment of Kirchhoff's equations turns the body broadside (metres and radians
    apart within 8 s), which is what the controlled rows of the peer study isolate.
    """
    from scipy.integrate import solve_ivp

    import buoy

    theta, vp = 30.0, -1.0
    t = np.arange(0.0, 8.0001, 0.25)
    md = []
    for r, _ in _free_body(tmp_path, _mapped_d0(theta, vp), list(t)):
        md.append([r[0], r[2], pm._pitch(r)])
    md = np.array(md)
    weight = np.array([[0.0, 0.0, RHO * G * vp]])
    ours = {}
    for form in ("moordyn", "kirchhoff"):
        body = buoy.RigidBody.from_cylinder(
            buoy.D0, "quad", n_points=33, rho=RHO, gravity=G, inertia_form=form
        )
        q = buoy.from_axis_angle((0.0, 1.0, 0.0), math.radians(theta))
        u0 = buoy.make_state(position=(0.0, 0.0, -50.0), quaternion=q)
        sol = solve_ivp(
            lambda _t, u, b=body: b.rhs(_t, u, weight),
            (0.0, t[-1]),
            u0,
            t_eval=t,
            method="DOP853",
            rtol=1e-10,
            atol=1e-10,
        )
        rows = []
        for u in sol.y.T:
            k = buoy.quaternion.rotation_matrix(u[3:7]).T @ np.array([0.0, 0.0, 1.0])
            rows.append([u[0], u[2], math.atan2(k[0], k[2])])
        ours[form] = np.array(rows)
    assert md[0] == pytest.approx(ours["moordyn"][0], abs=1e-12)
    assert np.ptp(md[:, 2]) > 0.5  # it does swing
    diff = np.abs(ours["moordyn"] - md).max(axis=0)
    assert diff[0] < FREE_BODY_POSITION_TOL and diff[1] < FREE_BODY_POSITION_TOL
    assert diff[2] < FREE_BODY_PITCH_TOL
    kh = np.abs(ours["kirchhoff"] - md).max(axis=0)
    assert kh.min() > 100 * max(diff[2], FREE_BODY_PITCH_TOL)
