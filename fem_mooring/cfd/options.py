"""Typed options of a CFD case and their validation (docs/cfd.md, "Options").

The mesh levels follow the spirit of the paper's Table B.6: one background cell size and
one surface refinement level per level, from about 3e4 to 1e5 cells for buoy D0. The
prismatic layers on the body are sized from the motion's largest speed and a target y+
(``mesh.layer_spec``).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

from buoy.geometry import NAMED_BUOYS, Cylinder

from ..errors import SceneError


@dataclass(frozen=True)
class MeshLevel:
    """One mesh level: background hexahedra refined towards the body.

    Attributes:
        cell: background cell size [m].
        surface: snappyHexMesh refinement level on the body (cell / 2**surface there).
        region: refinement level of the box the body sweeps through.
        layers: least number of prismatic layers on the body (0 for none); the count
            itself follows from the speed and the target y+ (``mesh.layer_spec``).
    """

    cell: float
    surface: int
    region: int
    layers: int

    @property
    def body_cell(self) -> float:
        """Cell size at the body before layers [m]."""
        return self.cell / 2**self.surface


#: RANS models: OpenFOAM's name -> (its second turbulence field, the wall function of nut).
#: ``kOmegaSST`` with the standard (log-law) wall functions; ``realizableKE`` is the paper's
#: (Section 2.5: realizable k-epsilon "with continuous wall functions"), here Spalding's
#: law, continuous across the buffer layer.
TURBULENCE_MODELS: dict[str, tuple[str, str]] = {
    "kOmegaSST": ("omega", "nutkWallFunction"),
    "realizableKE": ("epsilon", "nutUSpaldingWallFunction"),
}

#: Mesh levels (``tiny`` is the few-thousand-cell case of the default test suite).
MESH_LEVELS: dict[str, MeshLevel] = {
    "tiny": MeshLevel(cell=2.0, surface=2, region=1, layers=0),
    "M1": MeshLevel(cell=0.9, surface=3, region=1, layers=3),
    "M2": MeshLevel(cell=0.7, surface=3, region=1, layers=3),
    "M3": MeshLevel(cell=0.55, surface=3, region=1, layers=3),
}


def _check_range(name: str, value, lo: float, hi: float, unit: str) -> float:
    """``value`` as a float in [lo, hi], or a :class:`SceneError` naming ``cfd.<name>``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise SceneError(
            f"cfd.{name}", f"must be a number in [{lo:g}, {hi:g}] {unit}; got {value!r}"
        ) from None
    if not (math.isfinite(v) and lo <= v <= hi):
        raise SceneError(f"cfd.{name}", f"must be in [{lo:g}, {hi:g}] {unit}; got {value!r}")
    return v


@dataclass(frozen=True)
class CaseOptions:
    """Everything a case depends on besides the trajectory.

    Attributes:
        buoy: ``"D0"``, ``"D1"`` or ``"D2"`` (paper Table 2).
        mesh: a key of :data:`MESH_LEVELS`.
        amplitude: largest displacement of the body from its start [m]; sizes the domain.
        end_time: simulated time [s].
        max_co: largest Courant number of the adaptive time step [-].
        max_dt: largest time step [s].
        write_interval: interval of the restart (time-directory) writes [s].
        rho: water density [kg/m^3] (the ``forces`` object's ``rhoInf``).
        nu: kinematic viscosity [m^2/s].
        upstream: free length on either side of the swept zone along x, in diameters [-].
        lateral: half-width of the box along y, in diameters, and along z, in the larger
            of the diameter and the half-height [-].
        n_outer: PIMPLE outer correctors per step [-].
        layer_expansion: growth ratio of the prismatic layers [-].
        speed: largest speed of a point of the body along the motion [m/s]; with ``yplus``
            it sizes the first layer (``mesh.layer_spec``).
        yplus: target y+ of the first cell centre on the body at ``speed`` [-].
        turbulence: a key of :data:`TURBULENCE_MODELS` (the RANS model).
    """

    buoy: str = "D0"
    mesh: str = "M1"
    amplitude: float = 1.0
    end_time: float = 20.0
    max_co: float = 1.0
    max_dt: float = 0.025
    write_interval: float = 1.0
    rho: float = 1025.0
    nu: float = 1.0e-6
    upstream: float = 6.0
    lateral: float = 4.5
    n_outer: int = 2
    layer_expansion: float = 1.3
    speed: float = 1.0
    yplus: float = 100.0
    turbulence: str = "kOmegaSST"

    _RANGES = {
        "amplitude": (0.0, 50.0, "[m]"),
        "end_time": (1e-6, 1e5, "[s]"),
        "max_co": (0.05, 10.0, "[-]"),
        "max_dt": (1e-6, 10.0, "[s]"),
        "write_interval": (1e-6, 1e5, "[s]"),
        "rho": (500.0, 2000.0, "[kg/m^3]"),
        "nu": (1e-8, 1e-2, "[m^2/s]"),
        "upstream": (2.0, 50.0, "[-]"),
        "lateral": (2.0, 50.0, "[-]"),
        "n_outer": (1, 50, "[-]"),
        "layer_expansion": (1.05, 2.0, "[-]"),
        "speed": (1e-3, 50.0, "[m/s]"),
        "yplus": (1.0, 1000.0, "[-]"),
    }

    def __post_init__(self) -> None:
        if self.buoy not in NAMED_BUOYS:
            raise SceneError(
                "cfd.buoy", f"must be one of {', '.join(NAMED_BUOYS)}; got {self.buoy!r}"
            )
        if self.mesh not in MESH_LEVELS:
            raise SceneError(
                "cfd.mesh", f"must be one of {', '.join(MESH_LEVELS)}; got {self.mesh!r}"
            )
        if self.turbulence not in TURBULENCE_MODELS:
            raise SceneError(
                "cfd.turbulence",
                f"must be one of {', '.join(TURBULENCE_MODELS)}; got {self.turbulence!r}",
            )
        for name, (lo, hi, unit) in self._RANGES.items():
            v = _check_range(name, getattr(self, name), lo, hi, unit)
            if name == "n_outer":
                if v != int(v):
                    raise SceneError(
                        "cfd.n_outer", f"must be an integer in [1, 50]; got {self.n_outer!r}"
                    )
                v = int(v)
            object.__setattr__(self, name, v)

    @property
    def cylinder(self) -> Cylinder:
        """The equivalent cylinder (paper Eqs. 23-26, Table 2)."""
        return NAMED_BUOYS[self.buoy]

    @property
    def level(self) -> MeshLevel:
        """The mesh level."""
        return MESH_LEVELS[self.mesh]

    def to_dict(self) -> dict:
        """Plain values, for the case's ``fem_mooring_case.json``."""
        return {f.name: v for f, v in zip(fields(self), asdict(self).values(), strict=True)}

    @classmethod
    def from_mapping(cls, values: dict) -> CaseOptions:
        """Options from ``key=value`` pairs; an unknown key is a :class:`SceneError`."""
        known = {f.name for f in fields(cls)}
        for k in values:
            if k not in known:
                raise SceneError(f"cfd.{k}", f"unknown option; known: {', '.join(sorted(known))}")
        return cls(**values)
