"""Body and added mass of a submerged cylinder (paper Eqs. 10, 15 and Appendix A).

Body frame at the centre of mass, k along the cylinder axis. The centre of buoyancy, which
is also the geometric centre of the equivalent cylinder, sits at ``OB = delta k``; the
cylinder spans ``z in [delta - h/2, delta + h/2]``. Strip theory with transverse added mass
``rho C_M1 A`` per unit length (A = V / h) and a lumped axial added mass ``rho V C_M2``
gives, with ``a1 = rho V C_M1``, ``a2 = rho V C_M2`` and ``alpha = h^2/12 + delta^2``
(Eq. A.10)::

    M_a = [[a1, 0, 0, 0, a1 d, 0], [0, a1, 0, -a1 d, 0, 0], [0, 0, a2, 0, 0, 0],
           [0, -a1 d, 0, a1 alpha, 0, 0], [a1 d, 0, 0, 0, a1 alpha, 0], [0]*6]

The effective mass ``M_e = diag(m, m, m, I_perp, I_perp, I_k) + M_a`` is constant in the
body frame, so its inverse is computed once (Eqs. A.12-A.13, corrected; see docs/buoy.md).
At delta = 0 it reduces to the diagonal of Eq. 15 with the corrected third entry
``m + rho V C_M2`` and the rotational entries ``I_perp + rho V C_M1 h^2 / 12``.
"""

from __future__ import annotations

import numpy as np

from .errors import require_finite, require_positive
from .geometry import Cylinder


def rigid_body_mass_matrix(mass: float, inertia: np.ndarray) -> np.ndarray:
    """6x6 rigid-body mass matrix about the centre of mass, ``blockdiag(m I3, I)``.

    Args:
        mass: Body mass m [kg], > 0.
        inertia: Inertia tensor [kg m^2], shape (3,) (principal values) or (3, 3)
            (symmetric positive definite), in the body frame about the centre of mass.

    Returns:
        Mass matrix, shape (6, 6) [kg, kg m, kg m^2].
    """
    m = require_positive("mass", mass, "[kg]")
    inertia_tensor = inertia_matrix(inertia)
    out = np.zeros((6, 6))
    out[:3, :3] = m * np.eye(3)
    out[3:, 3:] = inertia_tensor
    return out


def inertia_matrix(inertia: np.ndarray) -> np.ndarray:
    """Validate an inertia given as principal values (3,) or a tensor (3, 3) [kg m^2].

    Raises:
        ValueError: If the tensor is not finite, not symmetric or not positive definite.
    """
    arr = np.asarray(inertia, dtype=float)
    if arr.shape == (3,):
        arr = np.diag(arr)
    if arr.shape != (3, 3) or not np.all(np.isfinite(arr)):
        raise ValueError(f"inertia must be finite with shape (3,) or (3, 3), got {arr.shape}")
    if not np.allclose(arr, arr.T, rtol=1e-12, atol=1e-12 * np.abs(arr).max()):
        raise ValueError("inertia tensor must be symmetric")
    eig = np.linalg.eigvalsh(arr)
    if not eig.min() > 0.0:
        raise ValueError(
            f"inertia must be positive definite (all principal moments > 0 [kg m^2]), "
            f"got principal moments {eig.tolist()}"
        )
    return arr


def added_mass_matrix(
    volume: float, height: float, c_m1: float, c_m2: float, rho: float, offset: float = 0.0
) -> np.ndarray:
    """Cylinder added-mass matrix about the centre of mass, Eq. A.10.

    Args:
        volume: Displaced volume V [m^3].
        height: Cylinder height h [m].
        c_m1: Transverse added-mass coefficient C_M1 [-].
        c_m2: Axial added-mass coefficient C_M2 [-].
        rho: Fluid density [kg/m^3].
        offset: Centre of buoyancy above the centre of mass, delta (OB = delta k) [m].

    Returns:
        M_a, shape (6, 6), symmetric positive semi-definite (zero yaw entry).
    """
    vol = require_positive("volume", volume, "[m^3]")
    h = require_positive("height", height, "[m]")
    rho = require_positive("rho", rho, "[kg/m^3]")
    c1 = require_finite("c_m1", c_m1, "[-]", minimum=0.0)
    c2 = require_finite("c_m2", c_m2, "[-]", minimum=0.0)
    d = require_finite("offset", offset, "[m]")
    a1 = rho * vol * c1
    alpha = h * h / 12.0 + d * d
    out = np.zeros((6, 6))
    out[0, 0] = out[1, 1] = a1
    out[2, 2] = rho * vol * c2
    out[3, 3] = out[4, 4] = a1 * alpha
    out[0, 4] = out[4, 0] = a1 * d
    out[1, 3] = out[3, 1] = -a1 * d
    return out


def effective_mass_matrix(
    cylinder: Cylinder, rho: float, offset: float = 0.0, added_mass: bool = True
) -> np.ndarray:
    """Effective mass M_e = rigid body + added mass of a cylinder (Eqs. 15, A.10-A.11).

    Args:
        cylinder: Buoy geometry, mass and coefficients.
        rho: Fluid density [kg/m^3].
        offset: delta, centre of buoyancy above the centre of mass [m].
        added_mass: If False, return the rigid-body matrix only (vacuum).

    Returns:
        M_e, shape (6, 6).
    """
    out = rigid_body_mass_matrix(cylinder.mass, cylinder.inertia)
    if added_mass:
        out += added_mass_matrix(
            cylinder.volume, cylinder.height, cylinder.c_m1, cylinder.c_m2, rho, offset
        )
    return out


def effective_mass_inverse(
    cylinder: Cylinder, rho: float, offset: float = 0.0, added_mass: bool = True
) -> np.ndarray:
    """Closed-form inverse of the effective mass matrix (Eqs. A.12-A.13, corrected).

    The (surge, pitch) and (sway, roll) pairs form 2x2 blocks ``[[m + a1, +-a1 d],
    [+-a1 d, I_perp + a1 alpha]]`` with the common determinant
    ``lambda = m I_perp + a1 I_perp + a1 m (h^2/12 + d^2) + a1^2 h^2/12`` (Eq. A.13 with
    C_M1 read as a1 = rho V C_M1); heave and yaw are decoupled.

    Returns:
        M_e^{-1}, shape (6, 6).
    """
    rho = require_positive("rho", rho, "[kg/m^3]")
    d = require_finite("offset", offset, "[m]")
    m = cylinder.mass
    i_perp = cylinder.inertia_transverse
    h = cylinder.height
    a1 = rho * cylinder.volume * cylinder.c_m1 if added_mass else 0.0
    a2 = rho * cylinder.volume * cylinder.c_m2 if added_mass else 0.0
    if not added_mass:
        d = 0.0
    lam = m * i_perp + a1 * i_perp + a1 * m * (h * h / 12.0 + d * d) + a1 * a1 * h * h / 12.0
    rot = i_perp + a1 * (h * h / 12.0 + d * d)
    out = np.zeros((6, 6))
    out[0, 0] = out[1, 1] = rot / lam
    out[3, 3] = out[4, 4] = (m + a1) / lam
    out[0, 4] = out[4, 0] = -a1 * d / lam
    out[1, 3] = out[3, 1] = a1 * d / lam
    out[2, 2] = 1.0 / (m + a2)
    out[5, 5] = 1.0 / cylinder.inertia_axial
    return out
