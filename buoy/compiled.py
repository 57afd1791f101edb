"""The buoy kernels compiled by numba: the functions of :mod:`buoy.kernels`, not a copy.

Importing this module imports numba and registers every :func:`buoy.kernels.kernel` with
``numba.extending.register_jitable`` (the function object is unchanged for Python callers;
compiled callers get its compiled form), then wraps the entry points with
``numba.njit(cache=True)``. Nothing compiles until an entry point is first called; numba
then keeps the machine code in its on-disk cache (``__pycache__`` next to
``buoy/kernels.py``, or ``$NUMBA_CACHE_DIR``), so later processes load it. The cache is
invalidated by numba from the time stamp of ``buoy/kernels.py``, which holds every kernel.

Entry points take NumPy arrays (float64, C order) wherever :mod:`buoy.kernels` says
"sequence", and Python ints for the ids.
"""

from __future__ import annotations

import numba
from numba.extending import register_jitable

from . import kernels

for _func in kernels.KERNELS:
    if _func.__module__ != kernels.__name__:  # pragma: no cover - guards the cache key
        raise RuntimeError(f"kernel {_func.__qualname__} must live in buoy/kernels.py")
    register_jitable(_func)

#: dU/dt into ``out``, returns |b|^2 (:func:`buoy.kernels.body_rhs`).
body_rhs = numba.njit(cache=True)(kernels.body_rhs)
#: Attachment positions and velocities (:func:`buoy.kernels.attachment_kinematics`).
attachment_kinematics = numba.njit(cache=True)(kernels.attachment_kinematics)
#: Drag loads of a model id (:func:`buoy.kernels.hydro_loads`).
hydro_loads = numba.njit(cache=True)(kernels.hydro_loads)
#: Inertial terms of a form id (:func:`buoy.kernels.inertia_terms`).
inertia_terms = numba.njit(cache=True)(kernels.inertia_terms)
#: dU/dt and its differences in U and the forces (:func:`buoy.kernels.body_rhs_jacobian`).
body_rhs_jacobian = numba.njit(cache=True)(kernels.body_rhs_jacobian)
#: Attachment kinematics and its differences in U (:func:`buoy.kernels.attachment_jacobian`).
attachment_jacobian = numba.njit(cache=True)(kernels.attachment_jacobian)
