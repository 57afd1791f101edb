"""Equivalent-cylinder geometry of the submerged buoys (paper §4.1, Eqs. 23-26, Table 2).

A buoy with conical lids is replaced by a cylinder of the same diameter D, volume V and
mass m. The hydrodynamic coefficients (paper Table 3, rows D^DNV, and the shared scene
reference for D1) travel with the geometry so that a scene selects a buoy by name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .errors import require_finite, require_positive

#: Cone slope k of the conical lids (paper §4.1), the same for all diameters [-].
CONE_SLOPE: float = 0.937 / 2.1


@dataclass(frozen=True)
class Cylinder:
    """Equivalent cylinder of a submerged buoy.

    Attributes:
        diameter: Cylinder diameter D [m].
        volume: Displaced volume V [m^3].
        mass: Body mass m [kg].
        cone_slope: Cone slope k of the original lids [-] (Eqs. 23, 25).
        c_m1: Transverse added-mass coefficient C_M1 (per rho V) [-].
        c_m2: Axial added-mass coefficient C_M2 (per rho V) [-].
        c_d1: Transverse sectional drag coefficient C_D1 (per D h) [-].
        c_d2: Axial drag coefficient C_D2 (on the end area pi D^2 / 4) [-].
        c_d3: Tangential shear coefficient C_D3 on the mantle [-].
        name: Label, e.g. ``"D0"``.
        z_b_table: Attachment coordinate printed in the paper's Table 2 [m], if any; used
            by :attr:`z_b` in preference to the formula of Eq. 26.
    """

    diameter: float
    volume: float
    mass: float
    cone_slope: float = CONE_SLOPE
    c_m1: float = 0.0
    c_m2: float = 0.0
    c_d1: float = 0.0
    c_d2: float = 0.0
    c_d3: float = 0.0
    name: str = ""
    z_b_table: float | None = None

    def __post_init__(self) -> None:
        require_positive("diameter", self.diameter, "[m]")
        require_positive("volume", self.volume, "[m^3]")
        require_positive("mass", self.mass, "[kg]")
        require_finite("cone_slope", self.cone_slope, "[-]", minimum=0.0)
        for coef in ("c_m1", "c_m2", "c_d1", "c_d2", "c_d3"):
            require_finite(coef, getattr(self, coef), "[-]", minimum=0.0)
        if self.volume <= 2.0 * self.cone_volume:
            raise ValueError(
                f"volume must exceed the two cone volumes 2 V_c = {2 * self.cone_volume:.4g} "
                f"m^3 (cone_slope too large for this diameter), got {self.volume!r}"
            )

    @property
    def end_area(self) -> float:
        """Cross-section area A_D = pi D^2 / 4 [m^2]."""
        return 0.25 * math.pi * self.diameter**2

    @property
    def height(self) -> float:
        """Effective cylinder height h_eff = V / A_D (Eq. 24) [m]."""
        return self.volume / self.end_area

    @property
    def slenderness(self) -> float:
        """Slenderness h_eff / D [-]."""
        return self.height / self.diameter

    @property
    def cone_volume(self) -> float:
        """Volume of one conical lid V_c = (1/3) A_D k D [m^3] (Eq. 25 with the cone's 1/3)."""
        return self.end_area * self.cone_slope * self.diameter / 3.0

    @property
    def total_height(self) -> float:
        """Height of the buoy including both cones, h_tot (Eq. 23) [m]."""
        return (self.volume - 2.0 * self.cone_volume) / self.end_area + 2.0 * self.cone_slope * (
            self.diameter
        )

    @property
    def z_b_formula(self) -> float:
        """Attachment coordinate z_B = -h_tot / 2 from Eq. 26 [m] (negative: below F)."""
        return -0.5 * self.total_height

    @property
    def z_b(self) -> float:
        """Attachment coordinate used by scenes: Table 2 value if given, else Eq. 26 [m]."""
        return self.z_b_formula if self.z_b_table is None else float(self.z_b_table)

    @property
    def inertia_transverse(self) -> float:
        """Pitch/roll inertia about the centre, uniform solid cylinder of height h_eff.

        ``I = m (3 (D/2)^2 + h_eff^2) / 12`` [kg m^2] (Table 2, I_jj).
        """
        return self.mass * (3.0 * (0.5 * self.diameter) ** 2 + self.height**2) / 12.0

    @property
    def inertia_axial(self) -> float:
        """Yaw inertia about the axis, uniform solid cylinder: ``m D^2 / 8`` [kg m^2]."""
        return self.mass * self.diameter**2 / 8.0

    @property
    def inertia(self) -> np.ndarray:
        """Principal inertia (I_ii, I_jj, I_kk) about the centre [kg m^2]."""
        it = self.inertia_transverse
        return np.array([it, it, self.inertia_axial])

    def scaled(
        self,
        c_m1: float = 1.0,
        c_m2: float = 1.0,
        c_d1: float = 1.0,
        c_d2: float = 1.0,
        c_d3: float = 1.0,
    ) -> Cylinder:
        """Return a copy with the hydrodynamic coefficients multiplied by the given factors.

        Used for the paper's sensitivity study (factors alpha = 0.75, beta = 1.25).
        """
        factors = {"c_m1": c_m1, "c_m2": c_m2, "c_d1": c_d1, "c_d2": c_d2, "c_d3": c_d3}
        new = {}
        for key, f in factors.items():
            f = require_finite(f"scale factor for {key}", f, "[-]", minimum=0.0)
            new[key] = getattr(self, key) * f
        return replace(self, **new)


#: Baseline buoy D0 (paper Table 2; coefficients Table 3, row D0^DNV).
D0 = Cylinder(
    2.1,
    8.4,
    2900.0,
    c_m1=0.61,
    c_m2=0.50,
    c_d1=0.57,
    c_d2=0.90,
    c_d3=0.1,
    name="D0",
    z_b_table=-1.837,
)
#: Buoy D1 (Table 2; coefficients interpolated in h/D, see docs/buoy.md).
D1 = Cylinder(
    1.8,
    8.4,
    2900.0,
    c_m1=0.70,
    c_m2=0.33,
    c_d1=0.58,
    c_d2=0.89,
    c_d3=0.1,
    name="D1",
    z_b_table=-2.190,
)
#: Slender buoy D2 (Table 2; coefficients Table 3, row D2^DNV).
D2 = Cylinder(
    1.4,
    8.4,
    2900.0,
    c_m1=0.86,
    c_m2=0.16,
    c_d1=0.61,
    c_d2=0.87,
    c_d3=0.1,
    name="D2",
    z_b_table=-3.145,
)

NAMED_BUOYS: dict[str, Cylinder] = {"D0": D0, "D1": D1, "D2": D2}


def named_buoy(
    name: str,
    *,
    scale_cm1: float = 1.0,
    scale_cm2: float = 1.0,
    scale_cd1: float = 1.0,
    scale_cd2: float = 1.0,
    scale_cd3: float = 1.0,
) -> Cylinder:
    """Return the paper's buoy ``name`` ("D0", "D1" or "D2") with scaled coefficients.

    Raises:
        ValueError: If ``name`` is not one of the named buoys.
    """
    if name not in NAMED_BUOYS:
        raise ValueError(f"name must be one of {', '.join(map(repr, NAMED_BUOYS))}; got {name!r}")
    return NAMED_BUOYS[name].scaled(scale_cm1, scale_cm2, scale_cd1, scale_cd2, scale_cd3)
