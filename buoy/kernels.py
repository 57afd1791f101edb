"""The buoy's per-right-hand-side physics, written once (paper Eqs. 3, 5-13, 16-22).

Every function here works on floats, on sequences indexed ``a[i]`` / ``a[i][j]`` (Python
lists or NumPy arrays) and on NumPy arrays written ``out[i] = ...`` / ``out[i, j] = ...``,
in the subset of Python that numba compiles: no Python objects, the model choices passed as
the integer ids below, the constants as sequences. The classes of :mod:`buoy.body`,
:mod:`buoy.hydro`, :mod:`buoy.inertia` and :mod:`buoy.quaternion` call these functions
directly (plain Python, nothing compiled); :mod:`buoy.compiled` applies numba to the same
function objects. Functions marked :func:`kernel` may call each other; all of them live in
this one file, whose time stamp numba's on-disk cache checks.

Frames and symbols as in :mod:`buoy.body`: R = R(b) maps inertial to body components,
``u`` is the state ``[O_X, b, v^b, omega^b]`` (Eq. 14), forces and the fluid kinematics
``flow = [v^f, a^f]`` are inertial, everything else is in body components.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

#: A float sequence or NumPy array (1-D, or 2-D read as rows ``a[i][j]``).
Array = Any

#: Hydrodynamic model ids (:mod:`buoy.hydro`).
NONE, QUAD, IND, XYZ = 0, 1, 2, 3
#: Inertia form ids (:mod:`buoy.inertia`); with M_a = 0 every form is RIGID.
KIRCHHOFF, PAPER, MOORDYN = 0, 1, 2
RIGID = PAPER
#: Fluid kinds: at rest, steady (no acceleration load), unsteady.
STILL, STEADY, UNSTEADY = 0, 1, 2

#: Slots of the body constants ``p``.
P_NET_BUOYANCY = 0  # (rho V - m) g [N], along +z inertial
P_BUOYANCY = 1  # rho V g [N]
P_GAIN = 2  # norm-restoring gain of the quaternion rate [1/s]
P_MASS = 3  # m [kg]
P_OB = 4  # OB, slots 4-6 [m]
N_BODY = 7
#: Slots of the hydrodynamic constants ``hp``.
H_TRANSVERSE = 0  # 1/2 rho D C_D1 h [kg/m] ("ind", "xyz")
H_ROLL = 1  # -1/2 rho D C_D1 h^4 / 32 [kg m^2] ("ind")
H_AXIAL = 2  # 1/2 rho D (C_D2 pi D / 4 + C_D3 h) [kg/m] (Eq. 11)
H_YAW = 3  # 1/2 rho D C_D3 h D^3 / 8 [kg m^2] (Eq. 11)
H_OFFSET = 4  # delta [m]
N_HYDRO = 5

KERNELS: list[Callable] = []


def kernel(func: Callable) -> Callable:
    """Register ``func`` as a kernel (callable from compiled kernels) and return it unchanged."""
    KERNELS.append(func)
    return func


@kernel
def rotation(b0: float, b1: float, b2: float, b3: float, n2: float) -> tuple:
    """R(b) of Eq. 3, row-major (9 floats), for ``n2 = |b|^2 > 0`` (b need not be unit)."""
    s = 1.0 / n2
    r00 = (b0 * b0 + b1 * b1 - b2 * b2 - b3 * b3) * s
    r11 = (b0 * b0 - b1 * b1 + b2 * b2 - b3 * b3) * s
    r22 = (b0 * b0 - b1 * b1 - b2 * b2 + b3 * b3) * s
    s2 = 2.0 * s
    r01, r10 = (b1 * b2 + b0 * b3) * s2, (b1 * b2 - b0 * b3) * s2
    r02, r20 = (b1 * b3 - b0 * b2) * s2, (b1 * b3 + b0 * b2) * s2
    r12, r21 = (b2 * b3 + b0 * b1) * s2, (b2 * b3 - b0 * b1) * s2
    return r00, r01, r02, r10, r11, r12, r20, r21, r22


@kernel
def quat_rate(
    b0: float, b1: float, b2: float, b3: float, wx: float, wy: float, wz: float, c: float
) -> tuple:
    """Quaternion rate of Eq. 6 plus ``c b``, with ``c = gain (1 - |b|^2)`` [1/s] (4 floats)."""
    return (
        0.5 * (-b1 * wx - b2 * wy - b3 * wz) + c * b0,
        0.5 * (b0 * wx - b3 * wy + b2 * wz) + c * b1,
        0.5 * (b3 * wx + b0 * wy - b1 * wz) + c * b2,
        0.5 * (-b2 * wx + b1 * wy + b0 * wz) + c * b3,
    )


@kernel
def cross(ax: float, ay: float, az: float, bx: float, by: float, bz: float) -> tuple:
    """a x b (3 floats)."""
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


# --- hydrodynamic loads (buoy.hydro) ---------------------------------------------------


@kernel
def quad_loads(
    ux: float, uy: float, uz: float, wx: float, wy: float, wz: float, hp: Array, quad: Array
) -> tuple:
    """Quadrature Morison drag, Eqs. 11-13: force [N] and moment [N m] about G (6 floats).

    ``quad`` holds the GLL heights z_k [m], the weights w_k 1/2 rho D C_D1 h/2 [kg/m^2 m]
    and ``w_k z_k``; ``u`` is the relative velocity [m/s], ``w`` the angular velocity [rad/s].
    """
    zq, wq, wzq = quad[0], quad[1], quad[2]
    f0 = f1 = m0 = m1 = 0.0
    for k in range(len(zq)):
        vx = ux - wy * zq[k]
        vy = uy + wx * zq[k]
        sp = math.hypot(vx, vy)
        fx = vx * sp
        fy = vy * sp
        f0 += wq[k] * fx
        f1 += wq[k] * fy
        m0 += wzq[k] * fy
        m1 += wzq[k] * fx
    return f0, f1, hp[H_AXIAL] * abs(uz) * uz, -m0, m1, -hp[H_YAW] * abs(wz) * wz


@kernel
def ind_loads(ux: float, uy: float, uz: float, wx: float, wy: float, wz: float, hp: Array) -> tuple:
    """Independent Morison drag, Eqs. 19-20, force acting at the geometric centre (6 floats)."""
    d = hp[H_OFFSET]
    cx = ux - wy * d
    cy = uy + wx * d
    k = hp[H_TRANSVERSE] * math.sqrt(cx * cx + cy * cy)
    fx = k * cx
    fy = k * cy
    km = hp[H_ROLL] * math.sqrt(wx * wx + wy * wy)
    return (
        fx,
        fy,
        hp[H_AXIAL] * abs(uz) * uz,
        km * wx - d * fy,
        km * wy + d * fx,
        -hp[H_YAW] * abs(wz) * wz,
    )


@kernel
def xyz_loads(ux: float, uy: float, uz: float, hp: Array) -> tuple:
    """Translation-only Morison drag, Eqs. 21-22: force [N], zero moment (6 floats)."""
    k = hp[H_TRANSVERSE] * math.sqrt(ux * ux + uy * uy)
    return k * ux, k * uy, hp[H_AXIAL] * abs(uz) * uz, 0.0, 0.0, 0.0


@kernel
def hydro_loads(
    model: int, ux: float, uy: float, uz: float, wx: float, wy: float, wz: float, hp: Array,
    quad: Array,
) -> tuple:  # fmt: skip
    """Drag force [N] and moment [N m] about G, body frame, of the model id (6 floats)."""
    if model == QUAD:
        return quad_loads(ux, uy, uz, wx, wy, wz, hp, quad)
    if model == IND:
        return ind_loads(ux, uy, uz, wx, wy, wz, hp)
    if model == XYZ:
        return xyz_loads(ux, uy, uz, hp)
    return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0


# --- small products -------------------------------------------------------------------


@kernel
def matvec3(m: Array, a0: float, a1: float, a2: float) -> tuple:
    """``m @ a`` for a (3, 3) ``m`` (3 floats)."""
    r0, r1, r2 = m[0], m[1], m[2]
    return (
        r0[0] * a0 + r0[1] * a1 + r0[2] * a2,
        r1[0] * a0 + r1[1] * a1 + r1[2] * a2,
        r2[0] * a0 + r2[1] * a1 + r2[2] * a2,
    )


@kernel
def matvec63(m: Array, a0: float, a1: float, a2: float) -> tuple:
    """``m[:, :3] @ a`` for six rows ``m`` (6 floats)."""
    r0, r1, r2, r3, r4, r5 = m[0], m[1], m[2], m[3], m[4], m[5]
    return (
        r0[0] * a0 + r0[1] * a1 + r0[2] * a2,
        r1[0] * a0 + r1[1] * a1 + r1[2] * a2,
        r2[0] * a0 + r2[1] * a1 + r2[2] * a2,
        r3[0] * a0 + r3[1] * a1 + r3[2] * a2,
        r4[0] * a0 + r4[1] * a1 + r4[2] * a2,
        r5[0] * a0 + r5[1] * a1 + r5[2] * a2,
    )


@kernel
def matvec6(m: Array, a0: float, a1: float, a2: float, a3: float, a4: float, a5: float) -> tuple:
    """``m @ a`` for a (6, 6) ``m`` (6 floats)."""
    r0, r1, r2, r3, r4, r5 = m[0], m[1], m[2], m[3], m[4], m[5]
    return (
        r0[0] * a0 + r0[1] * a1 + r0[2] * a2 + r0[3] * a3 + r0[4] * a4 + r0[5] * a5,
        r1[0] * a0 + r1[1] * a1 + r1[2] * a2 + r1[3] * a3 + r1[4] * a4 + r1[5] * a5,
        r2[0] * a0 + r2[1] * a1 + r2[2] * a2 + r2[3] * a3 + r2[4] * a4 + r2[5] * a5,
        r3[0] * a0 + r3[1] * a1 + r3[2] * a2 + r3[3] * a3 + r3[4] * a4 + r3[5] * a5,
        r4[0] * a0 + r4[1] * a1 + r4[2] * a2 + r4[3] * a3 + r4[4] * a4 + r4[5] * a5,
        r5[0] * a0 + r5[1] * a1 + r5[2] * a2 + r5[3] * a3 + r5[4] * a4 + r5[5] * a5,
    )


# --- velocity-dependent inertial terms (buoy.inertia) ----------------------------------


@kernel
def rigid_terms(
    vx: float, vy: float, vz: float, wx: float, wy: float, wz: float, mass: float, inertia: Array
) -> tuple:
    """``[w x m v; w x I w]`` [N, N m] (6 floats); ``inertia`` is I (3, 3) [kg m^2]."""
    hx, hy, hz = matvec3(inertia, wx, wy, wz)
    ax, ay, az = cross(wx, wy, wz, vx, vy, vz)
    bx, by, bz = cross(wx, wy, wz, hx, hy, hz)
    return mass * ax, mass * ay, mass * az, bx, by, bz


@kernel
def plus(g: Array, a: Array) -> tuple:
    """``g + a`` for two sequences of 6 floats."""
    return g[0] + a[0], g[1] + a[1], g[2] + a[2], g[3] + a[3], g[4] + a[4], g[5] + a[5]


@kernel
def kirchhoff_terms(
    g: Array, vx: float, vy: float, vz: float, wx: float, wy: float, wz: float, rx: float,
    ry: float, rz: float, ma: Array,
) -> tuple:  # fmt: skip
    """Kirchhoff's terms: rigid ``g`` + ``[w x p_a; w x h_a + v_r x p_a]`` + M_a[:, :3] (w x u_f).

    ``[p_a; h_a] = M_a [v_r; w]`` with ``v_r = r`` [m/s]; u_f = v - v_r (6 floats).
    """
    p0, p1, p2, p3, p4, p5 = matvec6(ma, rx, ry, rz, wx, wy, wz)
    ax, ay, az = cross(wx, wy, wz, p0, p1, p2)
    bx, by, bz = cross(wx, wy, wz, p3, p4, p5)
    cx, cy, cz = cross(rx, ry, rz, p0, p1, p2)
    out = (g[0] + ax, g[1] + ay, g[2] + az, g[3] + bx + cx, g[4] + by + cy, g[5] + bz + cz)
    fx, fy, fz = vx - rx, vy - ry, vz - rz
    if fx != 0.0 or fy != 0.0 or fz != 0.0:  # rotation of the fluid velocity seen from the body
        ex, ey, ez = cross(wx, wy, wz, fx, fy, fz)
        out = plus(out, matvec63(ma, ex, ey, ez))
    return out


@kernel
def inertia_terms(
    form: int, vx: float, vy: float, vz: float, wx: float, wy: float, wz: float, rx: float,
    ry: float, rz: float, mass: float, inertia: Array, ma: Array,
) -> tuple:  # fmt: skip
    """Velocity-dependent inertial terms G [N, N m] of the form id, body frame (6 floats).

    ``v`` body velocity [m/s], ``w`` angular velocity [rad/s], ``r = v - u_f`` the velocity
    relative to the fluid [m/s], ``mass`` m [kg], ``inertia`` I (3, 3) [kg m^2], ``ma`` M_a
    (6, 6); ``M_e d/dt [v; w] = F - G`` (:mod:`buoy.inertia`).
    """
    g = rigid_terms(vx, vy, vz, wx, wy, wz, mass, inertia)
    if form == KIRCHHOFF:
        return kirchhoff_terms(g, vx, vy, vz, wx, wy, wz, rx, ry, rz, ma)
    if form == MOORDYN:
        ax, ay, az = cross(wx, wy, wz, vx, vy, vz)
        return plus(g, matvec63(ma, ax, ay, az))
    return g


# --- kinematics and the body's right-hand side (buoy.body) -----------------------------


@kernel
def attachment_kinematics(
    pos: Array, vel: Array, u: Array, om: Array, translation_only: int
) -> float:
    """Attachment positions [m] and velocities [m/s], inertial, into ``pos``, ``vel`` (n, 3).

    ``M_i = O_X + R^T OM_i``, ``dM_i/dt = R^T (v + w x OM_i)`` (Eqs. 16-17); R = I and w = 0
    when ``translation_only``. Returns |b|^2 (1.0 when ``translation_only``: b is unused);
    writes nothing unless it is finite and > 0.
    """
    x, y, z, vx, vy, vz = u[0], u[1], u[2], u[7], u[8], u[9]
    if translation_only:
        for i in range(len(om)):
            pos[i, 0], pos[i, 1], pos[i, 2] = x + om[i][0], y + om[i][1], z + om[i][2]
            vel[i, 0], vel[i, 1], vel[i, 2] = vx, vy, vz
        return 1.0
    b0, b1, b2, b3, wx, wy, wz = u[3], u[4], u[5], u[6], u[10], u[11], u[12]
    n2 = b0 * b0 + b1 * b1 + b2 * b2 + b3 * b3
    if not 0.0 < n2 < math.inf:
        return n2
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation(b0, b1, b2, b3, n2)
    for i in range(len(om)):
        px, py, pz = om[i][0], om[i][1], om[i][2]
        qx, qy, qz = vx + wy * pz - wz * py, vy + wz * px - wx * pz, vz + wx * py - wy * px
        pos[i, 0] = x + (px * r00 + py * r10 + pz * r20)
        pos[i, 1] = y + (px * r01 + py * r11 + pz * r21)
        pos[i, 2] = z + (px * r02 + py * r12 + pz * r22)
        vel[i, 0] = qx * r00 + qy * r10 + qz * r20
        vel[i, 1] = qx * r01 + qy * r11 + qz * r21
        vel[i, 2] = qx * r02 + qy * r12 + qz * r22
    return n2


@kernel
def translation_rhs(
    out: Array, u: Array, forces: Array, flow: Array, fluid: int, p: Array, hp: Array,
    minv3: Array, fi: Array,
) -> None:  # fmt: skip
    """Translation-only dynamics (Eqs. 21-22) into ``out`` (13): R = I, b and w frozen."""
    vx, vy, vz = u[7], u[8], u[9]
    fx, fy, fz = 0.0, 0.0, p[P_NET_BUOYANCY]
    for i in range(len(forces)):
        t = forces[i]
        fx, fy, fz = fx + t[0], fy + t[1], fz + t[2]
    ux, uy, uz = -vx, -vy, -vz
    if fluid != STILL:
        ux, uy, uz = ux + flow[0], uy + flow[1], uz + flow[2]
        if fluid == UNSTEADY:
            ex, ey, ez, _, _, _ = matvec63(fi, flow[3], flow[4], flow[5])
            fx, fy, fz = fx + ex, fy + ey, fz + ez
    d = xyz_loads(ux, uy, uz, hp)
    ax, ay, az = matvec3(minv3, fx + d[0], fy + d[1], fz + d[2])
    out[0], out[1], out[2], out[3], out[4], out[5], out[6] = vx, vy, vz, 0.0, 0.0, 0.0, 0.0
    out[7], out[8], out[9], out[10], out[11], out[12] = ax, ay, az, 0.0, 0.0, 0.0


@kernel
def applied_loads(u: Array, forces: Array, p: Array, om: Array, r: Array) -> tuple:
    """Net buoyancy (Eq. 8) and mooring loads (Eq. 9) about G, body frame [N, N m] (6 floats).

    ``forces`` T_i [N] and ``om`` OM_i [m], shape (n, 3); ``r`` is R(b) row-major.
    """
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    nb = p[P_NET_BUOYANCY]
    fx, fy, fz = nb * r02, nb * r12, nb * r22
    bb = p[P_BUOYANCY]
    ex, ey, ez = bb * r02, bb * r12, bb * r22
    ox, oy, oz = p[P_OB], p[P_OB + 1], p[P_OB + 2]
    mx, my, mz = oy * ez - oz * ey, oz * ex - ox * ez, ox * ey - oy * ex
    for i in range(len(om)):
        px, py, pz = om[i][0], om[i][1], om[i][2]
        tx, ty, tz = forces[i][0], forces[i][1], forces[i][2]
        ax = r00 * tx + r01 * ty + r02 * tz
        ay = r10 * tx + r11 * ty + r12 * tz
        az = r20 * tx + r21 * ty + r22 * tz
        fx, fy, fz = fx + ax, fy + ay, fz + az
        mx, my, mz = mx + py * az - pz * ay, my + pz * ax - px * az, mz + px * ay - py * ax
    return fx, fy, fz, mx, my, mz


@kernel
def body_rhs(
    out: Array, u: Array, forces: Array, flow: Array, model: int, form: int, fluid: int, p: Array,
    hp: Array, quad: Array, om: Array, minv: Array, minv3: Array, inertia: Array, ma: Array,
    fi: Array,
) -> float:  # fmt: skip
    """dU/dt (Eqs. 5-10 with the drag of Eqs. 11-13/19-22) into ``out`` (13); returns |b|^2.

    Args (sequences; NumPy arrays for the compiled path):
        out: dU/dt, written only if ``0 < |b|^2 < inf``.
        u: State U (13). forces: T_i, inertial (n, 3) [N].
        flow: Fluid velocity [m/s] and acceleration [m/s^2] at the centre of mass, inertial
            (6); read only when ``fluid`` is STEADY (velocity) or UNSTEADY (both).
        model, form, fluid: Hydrodynamic model, inertia form and fluid kind ids.
        p: Body constants (``P_*``). hp: Hydrodynamic constants (``H_*``).
        quad: GLL heights, weights, weights x heights (3, n_points) of ``"quad"``.
        om: OM_i (n, 3) [m]. minv: M_e^-1 (6, 6). minv3: ``M_e[:3, :3]^-1`` (3, 3).
        inertia: I (3, 3) [kg m^2]. ma: M_a (6, 6).
        fi: Load per unit fluid acceleration, ``M_a[:, :3] + [rho V I; rho V [OB]x]`` (6, 3).
    """
    b0, b1, b2, b3 = u[3], u[4], u[5], u[6]
    n2 = b0 * b0 + b1 * b1 + b2 * b2 + b3 * b3
    if not 0.0 < n2 < math.inf:
        return n2
    if model == XYZ:
        translation_rhs(out, u, forces, flow, fluid, p, hp, minv3, fi)
        return n2
    vx, vy, vz, wx, wy, wz = u[7], u[8], u[9], u[10], u[11], u[12]
    r = rotation(b0, b1, b2, b3, n2)
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    fx, fy, fz, mx, my, mz = applied_loads(u, forces, p, om, r)
    # Relative fluid velocity at the origin and fluid-acceleration loads (Eq. 10).
    ux, uy, uz = -vx, -vy, -vz
    if fluid != STILL:
        ux += r00 * flow[0] + r01 * flow[1] + r02 * flow[2]
        uy += r10 * flow[0] + r11 * flow[1] + r12 * flow[2]
        uz += r20 * flow[0] + r21 * flow[1] + r22 * flow[2]
        if fluid == UNSTEADY:
            ax, ay, az = flow[3], flow[4], flow[5]
            e = matvec63(
                fi,
                r00 * ax + r01 * ay + r02 * az,
                r10 * ax + r11 * ay + r12 * az,
                r20 * ax + r21 * ay + r22 * az,
            )
            fx, fy, fz, mx, my, mz = plus((fx, fy, fz, mx, my, mz), e)
    d = hydro_loads(model, ux, uy, uz, wx, wy, wz, hp, quad)
    g = inertia_terms(form, vx, vy, vz, wx, wy, wz, -ux, -uy, -uz, p[P_MASS], inertia, ma)
    acc = matvec6(
        minv,
        fx + d[0] - g[0],
        fy + d[1] - g[1],
        fz + d[2] - g[2],
        mx + d[3] - g[3],
        my + d[4] - g[4],
        mz + d[5] - g[5],
    )
    db = quat_rate(b0, b1, b2, b3, wx, wy, wz, p[P_GAIN] * (1.0 - n2))
    out[0] = r00 * vx + r10 * vy + r20 * vz
    out[1] = r01 * vx + r11 * vy + r21 * vz
    out[2] = r02 * vx + r12 * vy + r22 * vz
    out[3], out[4], out[5], out[6] = db[0], db[1], db[2], db[3]
    out[7], out[8], out[9], out[10], out[11], out[12] = acc
    return n2


# --- forward-difference derivatives (buoy.linear, for an implicit solver) --------------


@kernel
def body_rhs_jacobian(
    r0: Array, dU: Array, dT: Array, r: Array, u: Array, forces: Array, flow: Array,
    model: int, form: int, fluid: int, p: Array, hp: Array, quad: Array, om: Array,
    minv: Array, minv3: Array, inertia: Array, ma: Array, fi: Array, state_step: float,
    force_step: float,
) -> float:  # fmt: skip
    """dU/dt into ``r0`` (13) and its forward differences in U into ``dU`` (13, 13) and in
    the attachment forces into ``dT`` (13, n, 3), of :func:`body_rhs` itself
    (:func:`buoy.linear.rhs_jacobian`: steps ``state_step max(1, |U_j|)`` and
    ``force_step max(1, |T_ic|)``). ``r``: scratch (13); ``u`` and ``forces`` are changed
    during the call and restored. Returns |b|^2 of the first evaluation whose quaternion
    is unusable (nothing further written), else that of U.
    """
    n2 = body_rhs(r0, u, forces, flow, model, form, fluid, p, hp, quad, om, minv, minv3,
                  inertia, ma, fi)  # fmt: skip
    if not 0.0 < n2 < math.inf:
        return n2
    for j in range(13):
        uj = u[j]
        u[j] = uj + state_step * max(1.0, abs(uj))
        h = u[j] - uj
        m2 = body_rhs(r, u, forces, flow, model, form, fluid, p, hp, quad, om, minv, minv3,
                      inertia, ma, fi)  # fmt: skip
        u[j] = uj
        if not 0.0 < m2 < math.inf:
            return m2
        for i in range(13):
            dU[i, j] = (r[i] - r0[i]) / h
    for a in range(len(forces)):
        for c in range(3):
            fc = forces[a, c]
            forces[a, c] = fc + force_step * max(1.0, abs(fc))
            h = forces[a, c] - fc
            body_rhs(r, u, forces, flow, model, form, fluid, p, hp, quad, om, minv, minv3,
                     inertia, ma, fi)  # fmt: skip
            forces[a, c] = fc
            for i in range(13):
                dT[i, a, c] = (r[i] - r0[i]) / h
    return n2


@kernel
def attachment_jacobian(
    pos0: Array, vel0: Array, D: Array, pos: Array, vel: Array, u: Array, om: Array,
    translation_only: int, state_step: float,
) -> float:  # fmt: skip
    """Attachment positions and velocities into ``pos0``, ``vel0`` (n, 3) and their forward
    differences in U into ``D`` (n, 6, 13; rows 0-2 the position, 3-5 the velocity) of
    :func:`attachment_kinematics` itself (:func:`buoy.linear.attachment_jacobian`).
    ``pos``, ``vel``: scratch (n, 3); ``u`` is changed during the call and restored.
    Returns |b|^2 of the first evaluation whose quaternion is unusable, else that of U.
    """
    n2 = attachment_kinematics(pos0, vel0, u, om, translation_only)
    if not 0.0 < n2 < math.inf:
        return n2
    for j in range(13):
        uj = u[j]
        u[j] = uj + state_step * max(1.0, abs(uj))
        h = u[j] - uj
        m2 = attachment_kinematics(pos, vel, u, om, translation_only)
        u[j] = uj
        if not 0.0 < m2 < math.inf:
            return m2
        for i in range(len(om)):
            for c in range(3):
                D[i, c, j] = (pos[i, c] - pos0[i, c]) / h
                D[i, 3 + c, j] = (vel[i, c] - vel0[i, c]) / h
    return n2
