"""Morison hydrodynamic load models for a submerged cylinder (paper Eqs. 11-13, 19-22).

Every model is a small object with one public method, :meth:`loads`, mapping the relative
kinematics at the centre of mass (body frame) to the drag force and moment about the
centre of mass (body frame). The relative section velocity at height z on the axis is
``v*(z) = v_rel - omega x (z k)`` with ``v_rel = v0^f - v^b``. Added mass is not part of
these objects: it is constant in the body frame and lives in the mass matrix
(:mod:`buoy.mass`). ``translation_only`` tells the rigid body to lock rotation (Eqs. 21-22);
``added_mass`` tells it whether the cylinder's added mass applies.

The cylinder spans ``z in [delta - h/2, delta + h/2]`` about the centre of mass, where
``delta`` is the centre-of-buoyancy offset (0 in the paper's Eqs. 12-13).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.polynomial import legendre

from . import kernels
from .errors import require_choice, require_finite, require_int, require_positive
from .geometry import Cylinder


def gauss_lobatto_legendre(n_points: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Lobatto-Legendre nodes and weights on [-1, 1].

    Args:
        n_points: Number of points, >= 2 (exact for polynomials of degree 2 n - 3).

    Returns:
        ``(nodes, weights)``, each of shape (n_points,), nodes ascending.
    """
    n = require_int("n_points", n_points, 2)
    p = legendre.Legendre.basis(n - 1)
    inner = np.sort(p.deriv().roots().real) if n > 2 else np.zeros(0)
    x = np.concatenate(([-1.0], inner, [1.0]))
    w = 2.0 / (n * (n - 1) * p(x) ** 2)
    return x, w


class NoHydro:
    """No fluid loads and no added mass (vacuum tests); model name ``"none"``."""

    name = "none"
    translation_only = False
    added_mass = False
    #: Model id of :mod:`buoy.kernels`.
    kernel_id = kernels.NONE
    #: Constants of :func:`buoy.kernels.hydro_loads`: ``hp`` (``H_*`` slots) and the rows of
    #: the quadrature (heights [m], weights, weights x heights), empty unless ``"quad"``.
    _hp: tuple | list = (0.0,) * kernels.N_HYDRO
    _quad: tuple | list = ((), (), ())

    def _loads(
        self, ux: float, uy: float, uz: float, wx: float, wy: float, wz: float
    ) -> tuple[float, float, float, float, float, float]:
        return kernels.hydro_loads(self.kernel_id, ux, uy, uz, wx, wy, wz, self._hp, self._quad)

    def loads(
        self, v_rel: Sequence[float], omega: Sequence[float]
    ) -> tuple[np.ndarray, np.ndarray]:
        """Return zero force [N] and moment [N m]."""
        return np.zeros(3), np.zeros(3)


class _CylinderDrag(NoHydro):
    """Common data of the Morison drag models (Eq. 11).

    Args:
        diameter: D [m].
        height: h [m].
        c_d1: Transverse drag coefficient C_D1 [-].
        c_d2: Axial drag coefficient C_D2 [-] (end area pi D^2/4).
        c_d3: Tangential shear coefficient C_D3 [-].
        rho: Fluid density [kg/m^3].
        offset: delta, geometric centre above the centre of mass [m].
    """

    added_mass = True

    def __init__(
        self,
        diameter: float,
        height: float,
        c_d1: float,
        c_d2: float,
        c_d3: float = 0.0,
        rho: float = 1025.0,
        offset: float = 0.0,
    ) -> None:
        d = self.diameter = require_positive("diameter", diameter, "[m]")
        h = self.height = require_positive("height", height, "[m]")
        rho = self.rho = require_positive("rho", rho, "[kg/m^3]")
        self.c_d1 = require_finite("c_d1", c_d1, "[-]", minimum=0.0)
        self.c_d2 = require_finite("c_d2", c_d2, "[-]", minimum=0.0)
        self.c_d3 = require_finite("c_d3", c_d3, "[-]", minimum=0.0)
        self.offset = require_finite("offset", offset, "[m]")
        half_rho_d = 0.5 * rho * d
        #: 1/2 rho D C_D1, transverse drag per unit length and |v|v [kg/m^2].
        self._k1 = half_rho_d * self.c_d1
        #: 1/2 rho D (C_D2 pi D / 4 + C_D3 h), axial drag per |v_k| v_k [kg/m] (Eq. 11).
        self._k_axial = half_rho_d * (self.c_d2 * math.pi * d / 4.0 + self.c_d3 * h)
        #: 1/2 rho D C_D3 h D^3 / 8, yaw drag per |w_k| w_k [kg m^2] (Eq. 11).
        self._k_yaw = half_rho_d * self.c_d3 * h * d**3 / 8.0
        hp = [0.0] * kernels.N_HYDRO
        hp[kernels.H_TRANSVERSE] = self._k1 * h  # "ind", "xyz": h |u_perp| u_perp (Eq. 19)
        hp[kernels.H_ROLL] = -self._k1 * h**4 / 32.0  # "ind": -h^4/32 |w_perp| w_perp (Eq. 20)
        hp[kernels.H_AXIAL] = self._k_axial
        hp[kernels.H_YAW] = self._k_yaw
        hp[kernels.H_OFFSET] = self.offset
        self._hp = hp

    @classmethod
    def from_cylinder(cls, cylinder: Cylinder, **kw: float) -> _CylinderDrag:
        """Build the model from a :class:`~buoy.geometry.Cylinder` (extra keywords pass on)."""
        c = cylinder
        return cls(c.diameter, c.height, c.c_d1, c.c_d2, c.c_d3, **kw)

    def loads(
        self, v_rel: Sequence[float], omega: Sequence[float]
    ) -> tuple[np.ndarray, np.ndarray]:
        """Drag force and moment about the centre of mass, body frame.

        Args:
            v_rel: Fluid minus body velocity at the centre of mass, body frame [m/s].
            omega: Body angular velocity, body frame [rad/s].

        Returns:
            ``(force [N], moment [N m])``, each of shape (3,).
        """
        ux, uy, uz = (float(c) for c in v_rel)
        wx, wy, wz = (float(c) for c in omega)
        out = self._loads(ux, uy, uz, wx, wy, wz)
        return np.array(out[:3]), np.array(out[3:])


class QuadDrag(_CylinderDrag):
    """Quadrature Morison drag, Eqs. 11-13 (model ``"quad"``).

    Q1 = int |v*_perp| v*_perp dz and Q2 = int z |v*_perp| (k x v*_perp) dz are evaluated
    with Gauss-Lobatto-Legendre quadrature over the cylinder height.

    Args:
        n_points: Number of GLL points (default 7 as in the paper), >= 2.
        **kw: See :class:`_CylinderDrag`.
    """

    name = "quad"
    kernel_id = kernels.QUAD

    def __init__(self, *args: float, n_points: int = 7, **kw: float) -> None:
        super().__init__(*args, **kw)
        x, w = gauss_lobatto_legendre(n_points)
        self.n_points = int(n_points)
        half = 0.5 * self.height
        self._z = self.offset + half * x
        w = half * w * self._k1
        self._w = w
        self._wz = w * self._z
        self._quad = [self._z.tolist(), w.tolist(), self._wz.tolist()]


class IndependentDrag(_CylinderDrag):
    """Independent Morison drag, Eqs. 19-20 (model ``"ind"``).

    Translation and rotation are treated separately: ``Q1 = h |u_perp| u_perp`` with the
    relative velocity u at the geometric centre and ``Q2 = -|omega_perp| omega_perp h^4 / 32``;
    for a ballasted buoy the force acting at the geometric centre adds ``delta k x F``.
    """

    name = "ind"
    kernel_id = kernels.IND


class TranslationDrag(_CylinderDrag):
    """Translation-only Morison body, Eqs. 21-22 (model ``"xyz"``).

    The cylinder stays vertical (R = I, omega = 0); it keeps its directional drag (C_D1
    transverse, C_D2/C_D3 axial) and, in the mass matrix, its directional added mass.
    The moment is zero because rotation is locked.
    """

    name = "xyz"
    translation_only = True
    kernel_id = kernels.XYZ


HYDRO_MODELS: dict[str, type] = {
    "quad": QuadDrag,
    "ind": IndependentDrag,
    "xyz": TranslationDrag,
    "none": NoHydro,
}


def make_hydro_model(name: str, cylinder: Cylinder | None = None, **kw: float) -> NoHydro:
    """Build a hydrodynamic model by name.

    Args:
        name: One of ``"quad"``, ``"ind"``, ``"xyz"``, ``"none"``.
        cylinder: If given, geometry and drag coefficients are taken from it.
        **kw: Constructor arguments (``rho``, ``offset``, ``n_points``, or the geometry
            and coefficients when ``cylinder`` is None). ``n_points`` is validated for
            every model and used by ``"quad"`` only.

    Raises:
        ValueError: For an unknown ``name`` (the message lists the allowed names) or bad
            parameters.
    """
    require_choice("hydro model name", name, HYDRO_MODELS)
    cls = HYDRO_MODELS[name]
    if cls is NoHydro:
        return NoHydro()
    if "n_points" in kw:
        n_points = require_int("n_points", kw.pop("n_points"), 2)
        if cls is QuadDrag:
            kw["n_points"] = n_points
    if cylinder is not None:
        return cls.from_cylinder(cylinder, **kw)
    return cls(**kw)
