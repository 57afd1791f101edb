"""The body's inertial terms: Kirchhoff's equations with the added mass (buoy.inertia).

Invariants of the conservative body (rigid body plus entrained fluid), straight-line motion of
a force-free body with isotropic added mass, d'Alembert's paradox and the Munk moment in a
steady current, Galilean invariance in a current, and the paper's form kept for comparison.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from buoy import (
    D0,
    Cylinder,
    RigidBody,
    UniformCurrent,
    added_mass_matrix,
    from_axis_angle,
    make_state,
    rotation_matrix,
)
from buoy.inertia import INERTIA_FORMS

RHO = 1025.0
TIGHT = {"method": "DOP853", "rtol": 1e-12, "atol": 1e-12}

#: Body implementations held to the same invariants (plain NumPy today).
IMPLEMENTATIONS = {"numpy": RigidBody}


def no_forces(body: RigidBody) -> np.ndarray:
    return np.zeros((body.n_attachments, 3))


def isotropic_body(form: str, impl=RigidBody, fluid=None) -> RigidBody:
    """The issue's sphere-like cylinder: C_M = 0.5 on every translational axis, no drag, g = 0."""
    cyl = Cylinder(2.1, 8.4, 2900.0, c_m1=0.5, c_m2=0.5, c_d1=0, c_d2=0, c_d3=0)
    kw = {} if fluid is None else {"fluid": fluid}
    return impl.from_cylinder(cyl, "ind", gravity=0.0, inertia_form=form, **kw)


def d0_body(impl=RigidBody, offset: float = 0.0, fluid=None) -> RigidBody:
    """D0's mass, inertia and anisotropic added mass (Eq. A.10), no drag, no gravity."""
    ma = added_mass_matrix(D0.volume, D0.height, D0.c_m1, D0.c_m2, RHO, offset)
    kw = {} if fluid is None else {"fluid": fluid}
    return impl(
        D0.mass, D0.inertia, D0.volume, added_mass=ma, gravity=0.0, rho=RHO,
        centre_of_buoyancy=(0.0, 0.0, offset), **kw,
    )  # fmt: skip


def straight_line_error(body: RigidBody, t_end: float = 4.0) -> float:
    u0 = make_state((0, 0, 0), velocity=(1.0, 0, 0), omega=(0, 0.65, 0), frame="body")
    sol = solve_ivp(lambda t, u: body.rhs(t, u, no_forces(body)), (0, t_end), u0, **TIGHT)
    u = sol.y[:, -1]
    v_inertial = rotation_matrix(u[3:7]).T @ u[7:10]
    return max(np.abs(v_inertial - [1, 0, 0]).max(), np.abs(u[0:3] - [t_end, 0, 0]).max())


@pytest.mark.parametrize("impl", IMPLEMENTATIONS.values(), ids=IMPLEMENTATIONS.keys())
def test_force_free_isotropic_body_moves_in_a_straight_line(impl):
    err = straight_line_error(isotropic_body("kirchhoff", impl))
    print(f"\nKirchhoff: 4 s off the straight line by {err:.2e} m")
    assert err < 1e-8


def test_paper_form_curves_and_moordyn_form_does_not():
    """The paper's Eq. 7 loses -M_a (w x v): the isotropic body turns (the issue's 2.5 m)."""
    assert straight_line_error(isotropic_body("paper")) > 1.0
    assert straight_line_error(isotropic_body("moordyn")) < 1e-8  # exact when M_a is isotropic


def momenta(body: RigidBody, u: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Energy, inertial linear impulse and angular impulse about the inertial origin."""
    vw = u[7:13]
    ph = body.effective_mass @ vw
    rt = rotation_matrix(u[3:7]).T
    p = rt @ ph[:3]
    h = rt @ ph[3:] + np.cross(u[0:3], p)
    return 0.5 * vw @ ph, p, h


@pytest.mark.parametrize("offset", [0.0, 0.6])
@pytest.mark.parametrize("impl", IMPLEMENTATIONS.values(), ids=IMPLEMENTATIONS.keys())
def test_torque_free_anisotropic_body_conserves_impulse_and_energy(impl, offset):
    rng = np.random.default_rng(11)
    body = d0_body(impl, offset)
    u0 = make_state(rng.normal(size=3), rng.normal(size=4), rng.normal(size=3), rng.normal(size=3))
    period = 2 * math.pi / np.linalg.norm(u0[10:13])
    t_end = 20 * period
    sol = solve_ivp(lambda t, u: body.rhs(t, u, no_forces(body)), (0, t_end), u0, **TIGHT)
    assert sol.success
    e0, p0, h0 = momenta(body, u0)
    drift = np.zeros(3)
    for u in sol.y.T:
        e, p, h = momenta(body, u)
        drift = np.maximum(
            drift,
            [
                abs(e / e0 - 1),
                np.linalg.norm(p - p0) / np.linalg.norm(p0),
                np.linalg.norm(h - h0) / np.linalg.norm(h0),
            ],
        )
    print(f"\n20 periods: energy {drift[0]:.1e}, linear {drift[1]:.1e}, angular {drift[2]:.1e}")
    assert drift.max() < 1e-9


def test_paper_form_does_not_conserve_the_impulse():
    """The same invariant fails by order one on Eq. 7 as printed (the issue's 142 %)."""
    ma = added_mass_matrix(D0.volume, D0.height, D0.c_m1, D0.c_m2, RHO)
    body = RigidBody(D0.mass, D0.inertia, D0.volume, added_mass=ma, gravity=0.0, rho=RHO,
                     inertia_form="paper")  # fmt: skip
    u0 = make_state((0, 0, 0), velocity=(1.0, 0, 0), omega=(0, 0.65, 0))
    sol = solve_ivp(lambda t, u: body.rhs(t, u, no_forces(body)), (0, 4.0), u0, **TIGHT)
    p0, p1 = momenta(body, u0)[1], momenta(body, sol.y[:, -1])[1]
    assert np.linalg.norm(p1 - p0) / np.linalg.norm(p0) > 0.5


def test_forms_agree_without_added_mass():
    rng = np.random.default_rng(3)
    u = make_state(rng.normal(size=3), rng.normal(size=4), rng.normal(size=3), rng.normal(size=3))
    f = rng.normal(size=(1, 3)) * 1e3
    rates = [
        RigidBody.from_cylinder(D0, "none", inertia_form=form).rhs(0.0, u, f)
        for form in INERTIA_FORMS
    ]
    for r in rates[1:]:
        np.testing.assert_allclose(r, rates[0], rtol=1e-14, atol=1e-14)


def hydro_load_at_rest(body: RigidBody, b: np.ndarray) -> np.ndarray:
    """The fluid's load on the body held at rest, body frame: M_e times the free acceleration."""
    du = body.rhs(0.0, make_state((0, 0, 0), b), no_forces(body))
    return body.effective_mass @ du[7:13]


@pytest.mark.parametrize("offset", [0.0, 0.6])
def test_steady_current_dalembert_and_munk_moment(offset):
    speed = 1.3
    current = UniformCurrent((speed, 0.0, 0.0))
    body = d0_body(offset=offset, fluid=current)
    a1, a2 = RHO * D0.volume * D0.c_m1, RHO * D0.volume * D0.c_m2
    # Flow along principal axes (across and along the cylinder): no force, no moment.
    for b in ((1, 0, 0, 0), from_axis_angle((0, 1, 0), math.pi / 2)):
        np.testing.assert_allclose(hydro_load_at_rest(body, np.asarray(b, float)), 0, atol=1e-9)
    # At an angle beta between the flow and the axis: no force, the Munk moment
    # M_y = -U^2 sin(beta) cos(beta) (a1 - a2) (textbook form for the body at rest).
    for beta in (0.3, 1.0, 2.2):
        load = hydro_load_at_rest(body, from_axis_angle((0, 1, 0), beta))
        munk = -(speed**2) * math.sin(beta) * math.cos(beta) * (a1 - a2)
        np.testing.assert_allclose(load[:3], 0.0, atol=1e-9)
        np.testing.assert_allclose(load[3:], [0.0, munk, 0.0], rtol=1e-12, atol=1e-9)


def test_galilean_invariance_in_a_current():
    """In a uniform current the motion relative to the fluid is the still-water motion."""
    current = np.array([0.7, -0.4, 0.2])
    rng = np.random.default_rng(5)
    x0, b0 = rng.normal(size=3), rng.normal(size=4)
    v_rel, w0 = rng.normal(size=3), rng.normal(size=3)
    still = d0_body(offset=0.6)
    moving = d0_body(offset=0.6, fluid=UniformCurrent(current))
    u_still = make_state(x0, b0, v_rel, w0, frame="inertial")
    u_moving = make_state(x0, b0, v_rel + current, w0, frame="inertial")
    t_end = 6.0
    ends = []
    for body, u0 in ((still, u_still), (moving, u_moving)):
        sol = solve_ivp(lambda t, u, b=body: b.rhs(t, u, no_forces(b)), (0, t_end), u0, **TIGHT)
        ends.append(sol.y[:, -1])
    np.testing.assert_allclose(ends[1][0:3], ends[0][0:3] + current * t_end, atol=1e-8)
    np.testing.assert_allclose(ends[1][3:7], ends[0][3:7], atol=1e-9)
    v_still = rotation_matrix(ends[0][3:7]).T @ ends[0][7:10]
    v_moving = rotation_matrix(ends[1][3:7]).T @ ends[1][7:10]
    np.testing.assert_allclose(v_moving, v_still + current, atol=1e-8)


def test_unknown_inertia_form():
    with pytest.raises(ValueError, match="inertia_form must be one of"):
        RigidBody.from_cylinder(D0, "quad", inertia_form="euler")


def test_dropped_loads_are_the_difference_of_the_forms():
    """verification.inertia_terms measures exactly what Kirchhoff adds to Eq. 7."""
    from verification.inertia_terms import dropped_loads

    rng = np.random.default_rng(9)
    states = np.array(
        [make_state(rng.normal(size=3), rng.normal(size=4), rng.normal(size=3), rng.normal(size=3))
         for _ in range(4)]
    )  # fmt: skip
    forms = {f: RigidBody.from_cylinder(D0, "quad", inertia_form=f) for f in ("kirchhoff", "paper")}
    force, moment = dropped_loads(forms["kirchhoff"], states)
    for u, f, m in zip(states, force, moment, strict=True):
        du = {k: b.rhs(0.0, u, np.zeros((1, 3))) for k, b in forms.items()}
        diff = forms["paper"].effective_mass @ (du["kirchhoff"][7:13] - du["paper"][7:13])
        rt = rotation_matrix(u[3:7]).T
        np.testing.assert_allclose(rt @ diff[:3], f, rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(rt @ diff[3:], m, rtol=1e-10, atol=1e-9)
