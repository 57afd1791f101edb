"""Buoy histories and buoy descriptions for the inverse model (:mod:`buoy.identify`).

A :class:`BodySeries` is a sampled state history (Eq. 14) with the mooring forces at the
attachment points; a :class:`BuoyDescription` is what the inverse model needs to know of the
buoy (mass, inertia, volume, cylinder, attachments, water). ``body_attrs`` describes a
forward :class:`buoy.RigidBody` for result files.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .body import RigidBody
from .mass import inertia_matrix


class IdentificationError(ValueError):
    """The data cannot give the coefficients; the message is one line naming why."""


@dataclass(frozen=True)
class BuoyDescription:
    """What the inverse model needs to know of the buoy (all SI, body frame).

    Attributes:
        mass: m [kg]. inertia: (3, 3) about the centre of mass [kg m^2]. volume: V [m^3].
        diameter: D [m]. height: h [m]. offset: delta, centre of buoyancy above the centre
        of mass [m]. attachment_points: OM_i, (n_att, 3) [m]. rho: [kg/m^3].
        gravity: g [m/s^2]. n_points: GLL points of the quad model. c_d3: the fixed shear
        coefficient C_D3 [-] (0.1 in the paper). name: label.
    """

    mass: float
    inertia: np.ndarray
    volume: float
    diameter: float
    height: float
    attachment_points: np.ndarray
    offset: float = 0.0
    rho: float = 1025.0
    gravity: float = 9.81
    n_points: int = 7
    c_d3: float = 0.1
    name: str = ""

    @classmethod
    def from_cylinder(cls, cylinder, attachment_points=None, **kw) -> BuoyDescription:
        """From a :class:`buoy.geometry.Cylinder`; attachment default (0, 0, z_B)."""
        pts = [(0.0, 0.0, cylinder.z_b)] if attachment_points is None else attachment_points
        kw.setdefault("c_d3", cylinder.c_d3)
        return cls(
            mass=cylinder.mass,
            inertia=np.diag(cylinder.inertia),
            volume=cylinder.volume,
            diameter=cylinder.diameter,
            height=cylinder.height,
            attachment_points=np.asarray(pts, float).reshape(-1, 3),
            name=kw.pop("name", cylinder.name),
            **kw,
        )

    @classmethod
    def from_body(cls, body: RigidBody, name: str = "") -> BuoyDescription:
        """From a :class:`RigidBody` with a cylinder drag model (``quad``, ``ind``)."""
        h = body.hydro
        if not hasattr(h, "diameter"):
            raise IdentificationError(f"body {name!r}: hydro model {h.name!r} has no cylinder")
        return cls(
            mass=body.mass,
            inertia=np.array(body.inertia),
            volume=body.volume,
            diameter=h.diameter,
            height=h.height,
            attachment_points=np.array(body.attachment_points),
            offset=h.offset,
            rho=body.rho,
            gravity=body.gravity,
            n_points=getattr(h, "n_points", 7),
            c_d3=h.c_d3,
            name=name,
        )

    def as_attrs(self) -> dict:
        """Plain values (for HDF5 attributes or JSON); :meth:`from_attrs` reads them back."""
        out = {k: getattr(self, k) for k in self.__dataclass_fields__}
        out["inertia"] = np.asarray(self.inertia, float)
        out["attachment_points"] = np.asarray(self.attachment_points, float)
        return out

    @classmethod
    def from_attrs(cls, attrs) -> BuoyDescription:
        """Inverse of :meth:`as_attrs`."""
        kw = {k: attrs[k] for k in cls.__dataclass_fields__ if k in attrs}
        kw["inertia"] = inertia_matrix(np.asarray(kw["inertia"], float))
        kw["attachment_points"] = np.asarray(kw["attachment_points"], float).reshape(-1, 3)
        kw["n_points"] = int(kw.get("n_points", 7))
        kw["name"] = str(kw.get("name", ""))
        for k in ("mass", "volume", "diameter", "height", "offset", "rho", "gravity", "c_d3"):
            if k in kw:
                kw[k] = float(kw[k])
        return cls(**kw)


@dataclass
class BodySeries:
    """A buoy history: the state of Eq. 14 and the mooring forces at the attachments.

    Attributes:
        time: (n,) [s], uniform. position: O_X, (n, 3) inertial [m]. quaternion: b, (n, 4).
        velocity: v^b, (n, 3) body frame [m/s]. omega: w^b, (n, 3) body frame [rad/s].
        forces: T_i, (n, n_att, 3), inertial [N]: the force of the lines on the body at
        each attachment point.
    """

    time: np.ndarray
    position: np.ndarray
    quaternion: np.ndarray
    velocity: np.ndarray
    omega: np.ndarray
    forces: np.ndarray

    @classmethod
    def from_states(cls, time, states, forces) -> BodySeries:
        """From (n, 13) states U (Eq. 14) and (n, n_att, 3) forces."""
        u = np.asarray(states, float)
        return cls(
            np.asarray(time, float),
            u[:, 0:3],
            u[:, 3:7],
            u[:, 7:10],
            u[:, 10:13],
            np.asarray(forces, float),
        )

    def states(self) -> np.ndarray:
        """The (n, 13) states."""
        return np.hstack((self.position, self.quaternion, self.velocity, self.omega))

    def select(self, mask: np.ndarray) -> BodySeries:
        """The samples where ``mask`` is true."""
        return BodySeries(*(getattr(self, k)[mask] for k in self.__dataclass_fields__))


def body_attrs(body: RigidBody, name: str = "") -> dict:
    """A forward body's description (``BuoyDescription.as_attrs``) and its coefficients
    (``model``, ``inertia_form``, ``still_water``, ``c_m1``, ``c_m2``, ``c_d1``, ``c_d2``),
    for result files.
    Bodies without a cylinder drag model get ``model`` and ``inertia_form`` only."""
    still = bool(getattr(body.fluid, "still", False))
    out = {"model": body.hydro.name, "inertia_form": body.inertia_form, "still_water": still}
    if not hasattr(body.hydro, "diameter"):
        return out
    out.update(BuoyDescription.from_body(body, name).as_attrs())
    rv = body.rho * body.volume
    out.update(
        c_m1=body.added_mass[0, 0] / rv,
        c_m2=body.added_mass[2, 2] / rv,
        c_d1=body.hydro.c_d1,
        c_d2=body.hydro.c_d2,
    )
    return out
