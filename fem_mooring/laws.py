"""Constitutive laws T(ε, ε̇) of the cable material (paper Eq. 1, Table 1).

Every law is written once as a polynomial in ε that works on UFL expressions and on NumPy
arrays alike; the slack rule (T = 0 when ε ≤ 0, and T never negative) is applied by the
caller through :func:`fem_mooring.laws.clamp_ufl` or :func:`clamp_np`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import ufl

from .line_kernels import polynomial, polynomial_slope


@dataclass(frozen=True)
class Law:
    """A tension law T(ε, ε̇) = Σ_i C_i ε^i + ξ ε̇ for ε > 0 and T = 0 otherwise.

    Attributes:
        coefficients: C_1..C_n [N] (C_1 is the small-strain stiffness EA).
        damping: internal damping ξ [N s].
        name: the law's name in scene files.
    """

    coefficients: tuple[float, ...]
    damping: float = 0.0
    name: str = "polynomial"

    def elastic(self, eps):
        """Elastic tension Σ C_i ε^i [N] (Horner), for UFL or NumPy ``eps``
        (:func:`fem_mooring.line_kernels.polynomial`)."""
        return polynomial(self.coefficients, eps)

    def tangent(self, eps):
        """Tangent stiffness dT/dε = Σ i C_i ε^(i-1) [N]
        (:func:`fem_mooring.line_kernels.polynomial_slope`)."""
        return polynomial_slope(self.coefficients, eps)

    @property
    def reference_stiffness(self) -> float:
        """dT/dε at ε = 0⁺ [N]; the floor of the wave speed used by the numerical flux."""
        return float(self.coefficients[0])

    @property
    def viscous(self) -> bool:
        """Whether the law depends on the strain rate."""
        return self.damping != 0.0

    def tension_np(self, eps, epsdot=0.0):
        """T(ε, ε̇) [N] with the slack rule, NumPy version."""
        eps = np.asarray(eps, dtype=float)
        t = self.elastic(eps) + self.damping * np.asarray(epsdot, dtype=float)
        return np.where(eps > 0.0, np.maximum(t, 0.0), 0.0)

    def max_tangent_np(self, eps) -> float:
        """Largest tangent stiffness over the given strains, floored at the reference [N]."""
        eps = np.asarray(eps, dtype=float)
        k = self.tangent(np.maximum(eps, 0.0))
        return float(max(np.max(k, initial=0.0), self.reference_stiffness))


@dataclass(frozen=True)
class LawSpec:
    """Parameters of a law as read from a scene (see :func:`make_law`)."""

    name: str
    params: dict = field(default_factory=dict)


LAW_NAMES = ("linear", "viscoelastic", "polynomial")


def make_law(name: str, *, EA: float | None = None, coefficients=None, damping: float = 0.0) -> Law:
    """Build a law by name.

    Args:
        name: ``linear`` (T = EA ε), ``viscoelastic`` (EA ε + ξ ε̇) or ``polynomial``
            (Σ C_i ε^i + ξ ε̇, paper Table 1).
        EA: axial stiffness [N] for ``linear`` and ``viscoelastic``.
        coefficients: C_1..C_n [N] for ``polynomial``.
        damping: ξ [N s] (``viscoelastic`` and ``polynomial``).

    Raises:
        ValueError: unknown name or missing parameters.
    """
    if name == "linear":
        if damping:
            raise ValueError("law 'linear' takes no damping; use 'viscoelastic'")
        return Law((float(EA),), 0.0, name)
    if name == "viscoelastic":
        return Law((float(EA),), float(damping), name)
    if name == "polynomial":
        return Law(tuple(float(c) for c in coefficients), float(damping), name)
    raise ValueError(f"law: unknown name {name!r}; allowed: {', '.join(LAW_NAMES)}")


def clamp_ufl(eps, tension, compression_stiffness=None):
    """Slack rule in UFL: ``max(tension, 0)`` for ε > 0, else 0 (or κ ε if regularised)."""
    taut = ufl.max_value(tension, 0.0)
    slack = 0.0 * eps if compression_stiffness is None else compression_stiffness * eps
    return ufl.conditional(ufl.gt(eps, 0.0), taut, slack)
