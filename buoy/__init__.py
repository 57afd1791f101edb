"""Rigid-body submerged-buoy library (Palm & Eskilsson 2020, §2.2-§3.4, App. A).

Plain NumPy (optionally compiled by numba, :mod:`buoy.compiled`), independent of FEniCSx.
A buoy is a :class:`RigidBody` with the 13-component state ``U = [O_X, b, v^b, omega^b]``
(Eq. 14); a coupled solver calls :meth:`RigidBody.attachment_state`
(positions and velocities out) and
:meth:`RigidBody.rhs` (attachment forces in). See ``docs/buoy.md``.
"""

from .body import RigidBody
from .fluid import Fluid, StillWater, UniformCurrent
from .geometry import CONE_SLOPE, D0, D1, D2, NAMED_BUOYS, Cylinder, named_buoy
from .hydro import (
    HYDRO_MODELS,
    IndependentDrag,
    NoHydro,
    QuadDrag,
    TranslationDrag,
    gauss_lobatto_legendre,
    make_hydro_model,
)
from .mass import (
    added_mass_matrix,
    effective_mass_inverse,
    effective_mass_matrix,
    rigid_body_mass_matrix,
)
from .quaternion import from_axis_angle, normalise, quaternion_rate, rotation_matrix
from .state import OMEGA, POSITION, QUATERNION, STATE_SIZE, VELOCITY, decay_state, make_state

__all__ = [
    "CONE_SLOPE",
    "D0",
    "D1",
    "D2",
    "HYDRO_MODELS",
    "NAMED_BUOYS",
    "OMEGA",
    "POSITION",
    "QUATERNION",
    "STATE_SIZE",
    "VELOCITY",
    "Cylinder",
    "Fluid",
    "IndependentDrag",
    "NoHydro",
    "QuadDrag",
    "RigidBody",
    "StillWater",
    "TranslationDrag",
    "UniformCurrent",
    "added_mass_matrix",
    "decay_state",
    "effective_mass_inverse",
    "effective_mass_matrix",
    "from_axis_angle",
    "gauss_lobatto_legendre",
    "make_hydro_model",
    "make_state",
    "named_buoy",
    "normalise",
    "quaternion_rate",
    "rigid_body_mass_matrix",
    "rotation_matrix",
]
