"""Six-degree-of-freedom submerged rigid body (paper §2.2, Eqs. 4-10, 14-17).

The body frame has its origin at the centre of mass and, for a cylinder, k along the
axis (pointing up at rest). ``R(b)`` maps inertial to body components (Eq. 3). The state
is ``U = [O_X, b, v^b, omega^b]`` (Eq. 14, :mod:`buoy.state`). Gravity acts along -z of
the inertial frame. The equations of motion are::

    M_e d/dt [v; w] = F_fluid_inertia + F_b + F_d + sum F_i - G(v, w)

with the constant effective mass ``M_e`` (rigid body + added mass, :mod:`buoy.mass`),
buoyancy and gravity ``F_b = [(rho V - m) g R z; OB x rho V g R z]`` (Eq. 8), drag ``F_d``
from the hydrodynamic model, mooring loads ``F_i = [R T_i; OM_i x R T_i]`` (Eq. 9, T_i
inertial) and, for a moving fluid, ``[rho V a_f; OB x rho V a_f] + M_a[:, :3] a_f``
(Froude-Krylov and fluid-acceleration added mass, Eqs. 10, A.1-A.2). ``G`` holds the
velocity-dependent inertial terms of the chosen form (:mod:`buoy.inertia`): Kirchhoff's
equations by default (added mass included, Munk moment), or the paper's Eq. 7 as printed
(``inertia_form="paper"``: rigid-body gyroscopic terms only, frame-inconsistent when
M_a != 0), or MoorDyn v2's form (``"moordyn"``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .errors import require_finite, require_points, require_positive, require_vector
from .fluid import Fluid, StillWater
from .geometry import Cylinder
from .hydro import NoHydro, make_hydro_model
from .inertia import make_inertia
from .mass import added_mass_matrix, effective_mass_inverse, inertia_matrix
from .quaternion import rotation_matrix

_INF = math.inf
_IDENTITY = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)


class RigidBody:
    """Submerged rigid body with Morison hydrodynamics and point mooring attachments.

    Args:
        mass: Body mass m [kg].
        inertia: Inertia about the centre of mass, body frame [kg m^2]: principal values
            (3,) or a symmetric positive definite tensor (3, 3).
        volume: Displaced volume V [m^3].
        hydro: Hydrodynamic model (:func:`buoy.hydro.make_hydro_model`); default none.
        added_mass: Added-mass matrix M_a (6, 6) about the centre of mass; default zero.
        centre_of_buoyancy: OB, body frame [m].
        attachment_points: OM_i, body frame, shape (n_att, 3) [m].
        rho: Fluid density [kg/m^3].
        gravity: Acceleration of gravity g >= 0 [m/s^2] (0 switches gravity and buoyancy off).
        fluid: Ambient flow with ``velocity(x, t)`` and ``acceleration(x, t)``; still water
            by default.
        mass_inverse: Precomputed inverse of M_e (e.g. the closed form of Eq. A.12); checked
            against M_e once. Computed numerically once if omitted.
        quaternion_gain: Gain of the norm-restoring term in the quaternion rate [1/s].
        inertia_form: Velocity-dependent inertial terms: ``"kirchhoff"`` (default),
            ``"paper"`` (Eq. 7 as printed) or ``"moordyn"`` (:mod:`buoy.inertia`).
    """

    def __init__(
        self,
        mass: float,
        inertia: np.ndarray | Sequence[float],
        volume: float,
        *,
        hydro: NoHydro | None = None,
        added_mass: np.ndarray | None = None,
        centre_of_buoyancy: Sequence[float] = (0.0, 0.0, 0.0),
        attachment_points: np.ndarray | Sequence[Sequence[float]] = (),
        rho: float = 1025.0,
        gravity: float = 9.81,
        fluid: Fluid | None = None,
        mass_inverse: np.ndarray | None = None,
        quaternion_gain: float = 1.0,
        inertia_form: str = "kirchhoff",
    ) -> None:
        self.mass = require_positive("mass", mass, "[kg]")
        self.volume = require_positive("volume", volume, "[m^3]")
        self.inertia = inertia_matrix(inertia)
        self.rho = require_positive("rho", rho, "[kg/m^3]")
        self.gravity = require_finite("gravity", gravity, "[m/s^2]", minimum=0.0)
        self.quaternion_gain = require_finite("quaternion_gain", quaternion_gain, "[1/s]", 0.0)
        self.hydro = NoHydro() if hydro is None else hydro
        self.fluid = StillWater() if fluid is None else fluid
        self.centre_of_buoyancy = require_vector("centre_of_buoyancy", centre_of_buoyancy)
        self.attachment_points = require_points("attachment_points", attachment_points)
        self.translation_only = bool(self.hydro.translation_only)

        ma = np.zeros((6, 6)) if added_mass is None else np.asarray(added_mass, dtype=float)
        if ma.shape != (6, 6) or not np.all(np.isfinite(ma)) or not np.allclose(ma, ma.T):
            raise ValueError("added_mass must be a finite symmetric (6, 6) matrix")
        self.added_mass = ma
        me = ma.copy()
        me[:3, :3] += self.mass * np.eye(3)
        me[3:, 3:] += self.inertia
        if not np.linalg.eigvalsh(me).min() > 0.0:
            raise ValueError("effective mass matrix (mass + added_mass) must be positive definite")
        self.effective_mass = me
        minv = np.linalg.inv(me) if mass_inverse is None else np.asarray(mass_inverse, float)
        if minv.shape != (6, 6) or not np.allclose(minv @ me, np.eye(6), atol=1e-9):
            raise ValueError("mass_inverse is not the inverse of the effective mass matrix")
        self.mass_inverse = minv
        # Translation-only mode (Eqs. 21-22): rotation locked, translational block only.
        self._minv3 = np.linalg.inv(me[:3, :3])
        self.inertia_form = inertia_form
        self._inertial_terms = make_inertia(inertia_form, self.mass, self.inertia, ma)
        self._setup_fast_path()

    def _setup_fast_path(self) -> None:
        g, rv = self.gravity, self.rho * self.volume
        self._net_buoyancy = (rv - self.mass) * g  # [N], along +z inertial
        self._buoyancy = rv * g  # [N]
        self._ob = tuple(self.centre_of_buoyancy.tolist())
        self._om = [tuple(p) for p in self.attachment_points.tolist()]
        self._still = bool(getattr(self.fluid, "still", False))
        self._steady = bool(getattr(self.fluid, "steady", False))
        # Fluid-acceleration load per unit a_f (body frame): Froude-Krylov + added mass.
        ob = self.centre_of_buoyancy
        skew = np.array([[0.0, -ob[2], ob[1]], [ob[2], 0.0, -ob[0]], [-ob[1], ob[0], 0.0]])
        self._fluid_inertia = self.added_mass[:, :3] + np.vstack((rv * np.eye(3), rv * skew))

    @classmethod
    def from_cylinder(
        cls,
        cylinder: Cylinder,
        model: str = "quad",
        *,
        n_points: int = 7,
        offset: float = 0.0,
        attachment_points: np.ndarray | Sequence[Sequence[float]] | None = None,
        rho: float = 1025.0,
        **kw: float,
    ) -> RigidBody:
        """Build a buoy from an equivalent cylinder (Table 2) and a model name.

        Args:
            cylinder: Geometry, mass and coefficients, e.g. :data:`buoy.geometry.D0`.
            model: ``"quad"``, ``"ind"``, ``"xyz"`` or ``"none"``.
            n_points: GLL points of the ``"quad"`` model, >= 2.
            offset: delta, centre of buoyancy above the centre of mass [m] (App. A).
            attachment_points: OM_i [m]; default a single point at (0, 0, z_B).
            rho: Fluid density [kg/m^3].
            **kw: Passed to :class:`RigidBody` (``gravity``, ``fluid``, ...).
        """
        hydro = make_hydro_model(model, cylinder, rho=rho, offset=offset, n_points=n_points)
        if attachment_points is None:
            attachment_points = [(0.0, 0.0, cylinder.z_b)]
        use_am = hydro.added_mass
        ma = None
        if use_am:
            c = cylinder
            ma = added_mass_matrix(c.volume, c.height, c.c_m1, c.c_m2, rho, offset)
        return cls(
            cylinder.mass,
            cylinder.inertia,
            cylinder.volume,
            hydro=hydro,
            added_mass=ma,
            centre_of_buoyancy=(0.0, 0.0, offset),
            attachment_points=attachment_points,
            rho=rho,
            mass_inverse=effective_mass_inverse(cylinder, rho, offset, use_am),
            **kw,
        )

    @property
    def n_attachments(self) -> int:
        """Number of attachment points."""
        return len(self._om)

    def attachment_state(self, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Inertial position and velocity of every attachment point (Eqs. 16-17).

        ``M_i = O_X + R^T OM_i`` and ``dM_i/dt = R^T (v + omega x OM_i)``. In the
        translation-only mode R = I and omega = 0.

        Args:
            state: U, shape (13,).

        Returns:
            ``(positions [m], velocities [m/s])``, each of shape (n_att, 3).
        """
        u = np.asarray(state, dtype=float)
        om = self.attachment_points
        v, w = u[7:10], u[10:13]
        if self.translation_only:
            return u[0:3] + om, np.broadcast_to(v, om.shape).copy()
        rot = rotation_matrix(u[3:7])  # rows of (om @ rot) are R^T OM_i
        if not len(om):
            return om.copy(), om.copy()
        wx, wy, wz = w
        ox, oy, oz = om[:, 0], om[:, 1], om[:, 2]
        vel_body = np.empty_like(om)  # v + w x OM, written out (np.cross is slow on (n, 3))
        vel_body[:, 0] = v[0] + wy * oz - wz * oy
        vel_body[:, 1] = v[1] + wz * ox - wx * oz
        vel_body[:, 2] = v[2] + wx * oy - wy * ox
        return u[0:3] + om @ rot, vel_body @ rot

    def rhs(
        self, t: float, state: np.ndarray, attachment_forces: np.ndarray | None = None
    ) -> np.ndarray:
        """Time derivative of the state, dU/dt (Eqs. 5-7).

        Args:
            t: Time [s] (passed to the fluid kinematics).
            state: U, shape (13,).
            attachment_forces: Forces T_i acting on the body at the attachment points,
                inertial frame, shape (n_att, 3) [N]; None means no forces.

        Returns:
            dU/dt, shape (13,).
        """
        x, y, z, b0, b1, b2, b3, vx, vy, vz, wx, wy, wz = state.tolist()
        n2 = b0 * b0 + b1 * b1 + b2 * b2 + b3 * b3
        if not 0.0 < n2 < _INF:
            raise ValueError(f"quaternion in the state must be finite and non-zero, got {n2=}")
        forces = () if attachment_forces is None else attachment_forces.tolist()
        if len(forces) != len(self._om):
            raise ValueError(
                f"attachment_forces must have shape ({len(self._om)}, 3), got {len(forces)} rows"
            )
        if self.translation_only:
            return self._rhs_translation(t, x, y, z, vx, vy, vz, forces)
        s = 1.0 / n2
        r00 = (b0 * b0 + b1 * b1 - b2 * b2 - b3 * b3) * s
        r11 = (b0 * b0 - b1 * b1 + b2 * b2 - b3 * b3) * s
        r22 = (b0 * b0 - b1 * b1 - b2 * b2 + b3 * b3) * s
        s2 = 2.0 * s
        r01, r10 = (b1 * b2 + b0 * b3) * s2, (b1 * b2 - b0 * b3) * s2
        r02, r20 = (b1 * b3 - b0 * b2) * s2, (b1 * b3 + b0 * b2) * s2
        r12, r21 = (b2 * b3 + b0 * b1) * s2, (b2 * b3 - b0 * b1) * s2

        # Net buoyancy (Eq. 8): force along the inertial z axis, body components R z.
        nb = self._net_buoyancy
        fx, fy, fz = nb * r02, nb * r12, nb * r22
        bb = self._buoyancy
        ex, ey, ez = bb * r02, bb * r12, bb * r22
        ox, oy, oz = self._ob
        mx, my, mz = oy * ez - oz * ey, oz * ex - ox * ez, ox * ey - oy * ex

        # Mooring loads (Eq. 9).
        for (px, py, pz), (tx, ty, tz) in zip(self._om, forces):
            ax = r00 * tx + r01 * ty + r02 * tz
            ay = r10 * tx + r11 * ty + r12 * tz
            az = r20 * tx + r21 * ty + r22 * tz
            fx, fy, fz = fx + ax, fy + ay, fz + az
            mx, my, mz = mx + py * az - pz * ay, my + pz * ax - px * az, mz + px * ay - py * ax

        # Relative fluid velocity at the origin and fluid-acceleration loads (Eq. 10).
        ux, uy, uz = -vx, -vy, -vz
        if not self._still:
            rot = (r00, r01, r02, r10, r11, r12, r20, r21, r22)
            ux, uy, uz, extra = self._fluid_terms(t, (x, y, z), ux, uy, uz, rot)
            fx, fy, fz, mx, my, mz = (a + b for a, b in zip((fx, fy, fz, mx, my, mz), extra))

        # Drag (Eqs. 11-13 or 19-20).
        d = self.hydro._loads(ux, uy, uz, wx, wy, wz)

        # Velocity-dependent inertial terms (Kirchhoff, Eq. 7 as printed, or MoorDyn's).
        g = self._inertial_terms.terms((vx, vy, vz), (wx, wy, wz), (-ux, -uy, -uz))
        rhs6 = (
            fx + d[0] - g[0],
            fy + d[1] - g[1],
            fz + d[2] - g[2],
            mx + d[3] - g[3],
            my + d[4] - g[4],
            mz + d[5] - g[5],
        )
        acc = (self.mass_inverse @ rhs6).tolist()

        # Kinematics (Eqs. 5-6) with the norm-restoring term.
        c = self.quaternion_gain * (1.0 - n2)
        return np.array(
            [
                r00 * vx + r10 * vy + r20 * vz,
                r01 * vx + r11 * vy + r21 * vz,
                r02 * vx + r12 * vy + r22 * vz,
                0.5 * (-b1 * wx - b2 * wy - b3 * wz) + c * b0,
                0.5 * (b0 * wx - b3 * wy + b2 * wz) + c * b1,
                0.5 * (b3 * wx + b0 * wy - b1 * wz) + c * b2,
                0.5 * (-b2 * wx + b1 * wy + b0 * wz) + c * b3,
                *acc,
            ]
        )

    def _fluid_terms(
        self, t: float, pos: tuple, ux: float, uy: float, uz: float, r: tuple
    ) -> tuple[float, float, float, Sequence[float]]:
        """Add the fluid velocity to (ux, uy, uz); loads of the fluid acceleration."""
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
        fx, fy, fz = self.fluid.velocity(pos, t)
        ux += r00 * fx + r01 * fy + r02 * fz
        uy += r10 * fx + r11 * fy + r12 * fz
        uz += r20 * fx + r21 * fy + r22 * fz
        if self._steady:
            return ux, uy, uz, (0.0,) * 6
        rot = np.array(r).reshape(3, 3)
        a_body = rot @ np.asarray(self.fluid.acceleration(pos, t), dtype=float)
        return ux, uy, uz, (self._fluid_inertia @ a_body).tolist()

    def _rhs_translation(
        self, t: float, x: float, y: float, z: float, vx: float, vy: float, vz: float, forces: list
    ) -> np.ndarray:
        """Translation-only dynamics (Eqs. 21-22): R = I, omega = 0, b and omega frozen."""
        fx, fy, fz = 0.0, 0.0, self._net_buoyancy
        for tx, ty, tz in forces:
            fx, fy, fz = fx + tx, fy + ty, fz + tz
        ux, uy, uz = -vx, -vy, -vz
        if not self._still:
            ux, uy, uz, extra = self._fluid_terms(t, (x, y, z), ux, uy, uz, _IDENTITY)
            fx, fy, fz = fx + extra[0], fy + extra[1], fz + extra[2]
        d = self.hydro._loads(ux, uy, uz, 0.0, 0.0, 0.0)
        acc = (self._minv3 @ (fx + d[0], fy + d[1], fz + d[2])).tolist()
        return np.array([vx, vy, vz, 0.0, 0.0, 0.0, 0.0, *acc, 0.0, 0.0, 0.0])
