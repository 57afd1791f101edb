"""Rigid-body kinematics and dynamics (Eqs. 3-10, 14-17) of buoy.RigidBody."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from buoy import (
    D0,
    D2,
    RigidBody,
    UniformCurrent,
    decay_state,
    from_axis_angle,
    make_state,
    normalise,
    quaternion_rate,
    rotation_matrix,
)

RHO, G = 1025.0, 9.81
RNG = np.random.default_rng(7)


def scipy_r(b):
    """Inertial -> body matrix from scipy (scalar-last quaternion, active body->inertial)."""
    return Rotation.from_quat([b[1], b[2], b[3], b[0]]).as_matrix().T


# --- attitude -------------------------------------------------------------------------


def test_rotation_matrix_matches_scipy():
    for _ in range(20):
        b = RNG.normal(size=4)
        r = rotation_matrix(b)
        np.testing.assert_allclose(r, scipy_r(b / np.linalg.norm(b)), atol=1e-14)
        np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-14)
        assert np.linalg.det(r) == pytest.approx(1.0)


def test_axis_angle_tilt():
    theta = 0.3
    r = rotation_matrix(from_axis_angle((0, 1, 0), theta))
    np.testing.assert_allclose(r.T @ [0, 0, 1], [math.sin(theta), 0, math.cos(theta)], atol=1e-15)
    # R maps inertial components to body components: the inertial x axis seen from the body.
    r = rotation_matrix(from_axis_angle((0, 0, 1), theta))
    np.testing.assert_allclose(r @ [1, 0, 0], [math.cos(theta), -math.sin(theta), 0], atol=1e-15)


def test_quaternion_rate_matches_attitude_derivative():
    """d(R^T)/dt = R^T [omega]_x for the body angular velocity omega (Eq. 6 vs Eq. 3)."""
    b = normalise(RNG.normal(size=4))
    w = np.array([0.3, -1.1, 0.7])
    eps = 1e-6
    db = quaternion_rate(b, w)
    drt = (rotation_matrix(b + eps * db).T - rotation_matrix(b - eps * db).T) / (2 * eps)
    skew = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    np.testing.assert_allclose(drt, rotation_matrix(b).T @ skew, atol=1e-8)
    assert db @ b == pytest.approx(0.0, abs=1e-15)  # tangent to the unit sphere


def test_norm_restoring_gain():
    b = 1.1 * normalise([0.3, 0.1, -0.5, 0.8])
    db = quaternion_rate(b, (0.2, 0.1, 0.4), gain=2.0)
    n2 = b @ b
    assert 2 * b @ db == pytest.approx(2 * 2.0 * (1 - n2) * n2)


@pytest.mark.parametrize("bad", [(0, 0, 0, 0), (1, float("nan"), 0, 0), (float("inf"), 0, 0, 0)])
def test_bad_quaternion(bad):
    with pytest.raises(ValueError, match="quaternion"):
        rotation_matrix(bad)
    with pytest.raises(ValueError, match="quaternion"):
        make_state(quaternion=bad)
    body = RigidBody.from_cylinder(D0, "quad")
    state = np.zeros(13)
    state[3:7] = bad
    with pytest.raises(ValueError, match="quaternion"):
        body.rhs(0.0, state, np.zeros((1, 3)))


# --- attachment kinematics (Eqs. 16-17) -----------------------------------------------


def test_attachment_positions_tilted():
    body = RigidBody.from_cylinder(D0, "quad")
    theta = 0.25
    o = np.array([20.0, 1.0, -33.0])
    pos, vel = body.attachment_state(make_state(o, from_axis_angle((0, 1, 0), theta)))
    np.testing.assert_allclose(pos[0], o + D0.z_b * np.array([math.sin(theta), 0, math.cos(theta)]))
    np.testing.assert_allclose(vel, 0.0)


def test_attachment_velocity_is_derivative_of_position():
    pts = [(0.0, 0.0, -1.8), (0.5, -0.3, 1.0)]
    body = RigidBody.from_cylinder(D2, "quad", attachment_points=pts)
    u = make_state((1, 2, -30), RNG.normal(size=4), (0.4, -0.2, 0.3), (0.2, -0.5, 0.3))
    du = body.rhs(0.0, u, np.zeros((2, 3)))
    eps = 1e-6
    p_plus, _ = body.attachment_state(u + eps * du)
    p_minus, _ = body.attachment_state(u - eps * du)
    _, vel = body.attachment_state(u)
    np.testing.assert_allclose(vel, (p_plus - p_minus) / (2 * eps), atol=1e-7)


def test_decay_state_keeps_attachment_at_rest():
    z_b = D0.z_b
    u = decay_state((20.0, 0.0, -35.0 - z_b), (0.0, 0.0, z_b), surge_velocity=1.0)
    assert u[11] == pytest.approx(-1.0 / z_b) and u[11] > 0  # omega_y = -v_x / z_B
    body = RigidBody.from_cylinder(D0, "quad")
    _, vel = body.attachment_state(u)
    np.testing.assert_allclose(vel, 0.0, atol=1e-15)
    tilt = from_axis_angle((0, 1, 0), 0.2)
    u = decay_state((0, 0, 0), (0.0, 0.0, z_b), tilt, surge_velocity=1.0)
    _, vel = body.attachment_state(u)
    # Only the axial part of v_x survives: v_x sin(theta) along the body axis.
    assert np.linalg.norm(vel) == pytest.approx(math.sin(0.2))


# --- dynamics ---------------------------------------------------------------------------


def torque_free_body():
    q = Rotation.from_rotvec([0.3, -0.2, 0.5]).as_matrix()
    inertia = q @ np.diag([2.0, 3.0, 5.0]) @ q.T  # asymmetric, not principal in the body frame
    return RigidBody(10.0, inertia, 1.0, hydro=None, gravity=0.0)


def invariants(body, u):
    rt = scipy_r(u[3:7]).T
    v, w = u[7:10], u[10:13]
    energy = 0.5 * body.mass * v @ v + 0.5 * w @ body.inertia @ w
    return energy, rt @ (body.inertia @ w), rt @ (body.mass * v)


def test_torque_free_invariants():
    body = torque_free_body()
    u0 = make_state((0, 0, 0), (1, 0, 0, 0), (0.1, 0.2, -0.3), (1.0, 0.5, -2.0))
    period = 2 * math.pi / np.linalg.norm(u0[10:13])
    t_end = 50 * period
    sol = solve_ivp(
        lambda t, u: body.rhs(t, u), (0, t_end), u0, method="DOP853", rtol=1e-12, atol=1e-12
    )
    assert sol.success
    e0, l0, p0 = invariants(body, u0)
    drift_e = drift_l = drift_q = 0.0
    for u in sol.y.T:
        e, ang, lin = invariants(body, u)
        drift_e = max(drift_e, abs(e / e0 - 1))
        drift_l = max(drift_l, np.linalg.norm(ang - l0) / np.linalg.norm(l0))
        drift_q = max(drift_q, abs(np.linalg.norm(u[3:7]) - 1))
        np.testing.assert_allclose(lin, p0, atol=1e-10)
    print(
        f"\n50 periods, DOP853 rtol=atol=1e-12: max |dE/E| = {drift_e:.2e}, "
        f"max |dL|/|L| = {drift_l:.2e}, max ||b| - 1| = {drift_q:.2e}"
    )
    assert drift_e < 1e-9 and drift_l < 1e-9 and drift_q < 1e-10
    np.testing.assert_allclose(sol.y[:3, -1], p0 / body.mass * t_end, rtol=1e-8)


@pytest.mark.parametrize("axis, unstable", [(0, False), (1, True), (2, False)])
def test_spin_axis_stability(axis, unstable):
    body = RigidBody(10.0, [2.0, 3.0, 5.0], 1.0, gravity=0.0)
    w0 = np.full(3, 1e-4)
    w0[axis] = 1.0
    u0 = make_state(omega=w0)
    opts = {"method": "DOP853", "rtol": 1e-11, "atol": 1e-12, "max_step": 0.1}
    sol = solve_ivp(lambda t, u: body.rhs(t, u), (0, 80.0), u0, **opts)
    e_axis = np.eye(3)[axis]
    angle = []
    for u in sol.y.T:
        spin_axis = scipy_r(u[3:7]).T @ e_axis  # body axis in the inertial frame
        ang_mom = invariants(body, u)[1]
        cos = abs(spin_axis @ ang_mom) / np.linalg.norm(ang_mom)
        angle.append(math.acos(min(1.0, cos)))
    print(f"\naxis {axis}: max angle between spin axis and L = {max(angle):.2e} rad")
    if unstable:
        assert max(angle) > 1.0
    else:
        assert max(angle) < 1e-3


@pytest.mark.parametrize("theta", [0.0, 0.35, -1.0])
def test_release_from_rest(theta):
    """Net buoyancy B z split along the body axis (m + a2) and across it (m + a1)."""
    body = RigidBody.from_cylinder(D0, "quad", attachment_points=[])
    b = from_axis_angle((0, 1, 0), theta)
    du = body.rhs(0.0, make_state((0, 0, -30), b), np.zeros((0, 3)))
    net = (RHO * D0.volume - D0.mass) * G
    a1, a2 = RHO * D0.volume * D0.c_m1, RHO * D0.volume * D0.c_m2
    e_k = np.array([math.sin(theta), 0, math.cos(theta)])
    e_i = np.array([math.cos(theta), 0, -math.sin(theta)])
    expected = (
        net * math.cos(theta) / (D0.mass + a2) * e_k - net * math.sin(theta) / (D0.mass + a1) * e_i
    )
    np.testing.assert_allclose(scipy_r(b).T @ du[7:10], expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(du[np.r_[0:7, 10:13]], 0.0, atol=1e-15)
    if theta == 0.0:
        assert du[9] == pytest.approx(net / (D0.mass + D0.c_m2 * RHO * D0.volume))


def test_ballasted_buoy_rights_itself():
    theta = 0.2
    for offset, sign in ((0.3, -1.0), (-0.3, 1.0)):
        body = RigidBody.from_cylinder(D0, "quad", offset=offset, attachment_points=[])
        du = body.rhs(0.0, make_state(quaternion=from_axis_angle((0, 1, 0), theta)))
        assert np.sign(du[11]) == sign  # buoyancy above the centre of mass: restoring
        np.testing.assert_allclose(du[[10, 12]], 0.0, atol=1e-14)


def test_mooring_force_and_moment():
    body = RigidBody.from_cylinder(D0, "none", gravity=0.0)
    f = np.array([[1.5e3, -0.4e3, 2.0e3]])
    du = body.rhs(0.0, make_state(), f)
    z_b, i_t = D0.z_b, D0.inertia_transverse
    np.testing.assert_allclose(du[7:10], f[0] / D0.mass, rtol=1e-13)
    # OM x F with OM = (0, 0, z_B): (-z_B F_y, z_B F_x, 0).
    expected = [-z_b * f[0, 1] / i_t, z_b * f[0, 0] / i_t, 0.0]
    np.testing.assert_allclose(du[10:13], expected, rtol=1e-13)
    with pytest.raises(ValueError, match=r"attachment_forces must have shape \(1, 3\)"):
        body.rhs(0.0, make_state(), np.zeros((2, 3)))


def test_uniform_current_drag():
    current = UniformCurrent((0.5, 0.0, 0.0))
    body = RigidBody.from_cylinder(D0, "quad", fluid=current, gravity=0.0)
    du = body.rhs(0.0, make_state(), np.zeros((1, 3)))
    drag = 0.5 * RHO * D0.c_d1 * D0.diameter * D0.height * 0.25
    assert du[7] == pytest.approx(drag / (D0.mass + RHO * D0.volume * D0.c_m1), rel=1e-12)
    # Moving with the current: no drag.
    du = body.rhs(0.0, make_state(velocity=(0.5, 0, 0)), np.zeros((1, 3)))
    np.testing.assert_allclose(du[7:], 0.0, atol=1e-14)


def test_translation_only_mode():
    body = RigidBody.from_cylinder(D0, "xyz")
    u = make_state((1, 2, -30), from_axis_angle((1, 0, 0), 0.5), (0.3, 0.1, -0.2), (0.4, 0.1, 0))
    f = np.array([[1e3, 2e3, -3e3]])
    du = body.rhs(0.0, u, f)
    assert du.shape == (13,)
    np.testing.assert_array_equal(du[3:7], 0.0)
    np.testing.assert_array_equal(du[10:13], 0.0)
    np.testing.assert_allclose(du[0:3], u[7:10])
    a1, a2 = RHO * D0.volume * D0.c_m1, RHO * D0.volume * D0.c_m2
    k1 = 0.5 * RHO * D0.c_d1 * D0.diameter * D0.height
    k_ax = 0.5 * RHO * (D0.c_d2 * math.pi * D0.diameter**2 / 4 + D0.c_d3 * D0.diameter * D0.height)
    v = u[7:10]
    force = f[0] + [0, 0, (RHO * D0.volume - D0.mass) * G]
    force[:2] -= k1 * np.linalg.norm(v[:2]) * v[:2]
    force[2] -= k_ax * abs(v[2]) * v[2]
    np.testing.assert_allclose(du[7:10], force / [D0.mass + a1, D0.mass + a1, D0.mass + a2])
    pos, vel = body.attachment_state(u)
    np.testing.assert_allclose(pos[0], u[:3] + [0, 0, D0.z_b])
    np.testing.assert_allclose(vel[0], u[7:10])


@pytest.mark.parametrize(
    "kw, param",
    [
        ({"mass": 0.0}, "mass"),
        ({"volume": -1.0}, "volume"),
        ({"inertia": [1.0, 0.0, 1.0]}, "inertia"),
        ({"rho": 0.0}, "rho"),
        ({"gravity": -9.81}, "gravity"),
        ({"attachment_points": [[0, 0]]}, "attachment_points"),
        ({"added_mass": np.ones((5, 5))}, "added_mass"),
    ],
)
def test_bad_body_input(kw, param):
    args = {"mass": 10.0, "inertia": [1.0, 2.0, 3.0], "volume": 1.0} | kw
    mass, inertia, volume = args.pop("mass"), args.pop("inertia"), args.pop("volume")
    with pytest.raises(ValueError, match=param):
        RigidBody(mass, inertia, volume, **args)


def test_bad_model_name_and_points():
    with pytest.raises(ValueError, match="'quad', 'ind', 'xyz', 'none'"):
        RigidBody.from_cylinder(D0, "morison")
    with pytest.raises(ValueError, match="n_points"):
        RigidBody.from_cylinder(D0, "quad", n_points=-1)
