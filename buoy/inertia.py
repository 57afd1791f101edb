"""Inertial (velocity-dependent) terms of the body's equations of motion.

All three forms share the left-hand side ``M_e d/dt [v; w]`` (body-frame components, the
constant effective mass of rigid body plus added mass, Eq. A.10) and the applied loads of
Eqs. 8-10. They differ in the velocity-dependent inertial terms ``G(v, w)`` moved to the
right-hand side, ``M_e d/dt [v; w] = F - G``:

``kirchhoff`` (default; the physics). With the body-frame momenta of rigid body and entrained
fluid, ``[p; h] = M_e [v_r; w]`` (v_r the velocity relative to the fluid, the rigid-body part
with v itself), Kirchhoff's equations ``dp/dt + w x p = F`` and
``dh/dt + w x h + v x p = M`` give::

    G = [w x m v + w x p_a;  w x I w + w x h_a + v_r x p_a_lin] + M_a[:, :3] (w x u_f)

with ``[p_a; h_a] = M_a [v_r; w]`` and u_f the fluid velocity in body components (the last
term is the rotation of u_f seen from the body: d(v_r)/dt = dv/dt + w x u_f - a_f). The moment
``-v_r x p_a_lin`` is the Munk moment. In still water v_r = v; with M_a = 0 all three forms
coincide.

``paper`` (Eq. 7 as printed, frame-inconsistent): ``G = [w x m v; w x I w]``. It drops
``-M_a (w x v)`` and the Munk moment, so a force-free body with isotropic added mass does not
move in a straight line. Kept for comparison with the paper's numbers.

``moordyn`` (MoorDyn v2's body, for controlled comparisons): the added mass rotated to the
inertial frame, ``R^T M_e R a = F`` with a the inertial acceleration and no derivative of the
rotated matrix. In body components (the inertial acceleration of the relative velocity is
``R^T (dv/dt + w x v - a_f)``)::

    G = [w x m v; w x I w] + M_a[:, :3] (w x v)

no Munk moment and ``M_a (w x v)`` in place of ``w x p_a``. MoorDyn also omits the rigid
``w x I w``; it vanishes whenever w stays along a principal axis (the planar leg), and is kept
here.
"""

from __future__ import annotations

import numpy as np

from . import kernels

INERTIA_FORMS = ("kirchhoff", "paper", "moordyn")


class _Inertia:
    """Shared data: rigid-body mass m [kg], inertia I [kg m^2] and added mass M_a (6, 6).

    The terms are :func:`buoy.kernels.inertia_terms` of :attr:`kernel_id`, the form's id, or
    the rigid-body terms alone when M_a = 0 (all forms coincide then).
    """

    name = ""
    _form_id = kernels.RIGID

    def __init__(self, mass: float, inertia: np.ndarray, added_mass: np.ndarray) -> None:
        self.mass = float(mass)
        self._inertia = tuple(tuple(r) for r in np.asarray(inertia, float).tolist())
        self._ma = np.asarray(added_mass, dtype=float)
        self._has_ma = bool(np.any(self._ma != 0.0))
        self._ma_rows = self._ma.tolist()
        #: Form id of :mod:`buoy.kernels` used for this body.
        self.kernel_id = self._form_id if self._has_ma else kernels.RIGID

    def _rigid(self, v: tuple, w: tuple) -> list[float]:
        """``[w x m v; w x I w]``."""
        return list(kernels.rigid_terms(*v, *w, self.mass, self._inertia))

    def terms(self, v: tuple, w: tuple, v_r: tuple) -> list[float]:
        """Velocity-dependent inertial terms G, body frame [N, N m].

        Args:
            v: Body velocity of the centre of mass, body frame [m/s].
            w: Angular velocity, body frame [rad/s].
            v_r: Velocity relative to the fluid, ``v - u_f`` in body components [m/s].

        Returns:
            G (6 values) such that ``M_e d/dt [v; w] = F - G``.
        """
        args = (*v, *w, *v_r, self.mass, self._inertia, self._ma_rows)
        return list(kernels.inertia_terms(self.kernel_id, *args))


class PaperInertia(_Inertia):
    """Eq. 7 as printed: rigid-body gyroscopic terms only."""

    name = "paper"
    _form_id = kernels.PAPER


class KirchhoffInertia(_Inertia):
    """Kirchhoff's equations with a body-fixed added-mass matrix (module docstring)."""

    name = "kirchhoff"
    _form_id = kernels.KIRCHHOFF


class MoorDynInertia(_Inertia):
    """MoorDyn v2's form: added mass rotated to the inertial frame (module docstring)."""

    name = "moordyn"
    _form_id = kernels.MOORDYN


_FORMS = {cls.name: cls for cls in (KirchhoffInertia, PaperInertia, MoorDynInertia)}


def make_inertia(form: str, mass: float, inertia: np.ndarray, added_mass: np.ndarray) -> _Inertia:
    """The inertial terms of the named form (``kirchhoff``, ``paper`` or ``moordyn``).

    Raises:
        ValueError: For an unknown form name.
    """
    if form not in _FORMS:
        raise ValueError(f"inertia_form must be one of {list(INERTIA_FORMS)}, got {form!r}")
    return _FORMS[form](mass, inertia, added_mass)
