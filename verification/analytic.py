"""Closed-form references for the cable solver's analytic checks.

* :func:`elastic_catenary`: the elastic catenary with a frictionless seabed (the classic
  equations also used by MAP++/MoorPy), solved for the fairlead forces.
* :func:`taut_string_period`: transverse period of mode n, 2 L sqrt(γ0 (1 + ε0)/T0)/n.
* :func:`axial_transit_time`: L/c with c = sqrt(EA/γ0), the axial wave speed in unstretched
  metres per second (equal to L (1 + ε0) over the physical speed c (1 + ε0)).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import fsolve


def elastic_catenary(xf: float, zf: float, length: float, ea: float, w: float):
    """Fairlead horizontal and vertical force (H, V) [N] of an elastic catenary.

    Args:
        xf: horizontal span anchor→fairlead [m].  zf: vertical rise (> 0) [m].
        length: unstretched length [m].  ea: axial stiffness [N].
        w: submerged weight per unstretched length [N/m].

    The anchor is on a frictionless seabed; the part of the line resting on it has length
    L_B = L − V/w when V < w L.
    """

    def eqs(p):
        h, v = p
        h = abs(h) + 1e-9
        if v < w * length:  # part on the seabed
            lb = length - v / w
            x = lb + h / w * math.asinh(v / h) + h * length / ea
            z = h / w * (math.sqrt(1 + (v / h) ** 2) - 1) + v**2 / (2 * ea * w)
        else:
            va = v - w * length
            x = h / w * (math.asinh(v / h) - math.asinh(va / h)) + h * length / ea
            z = (
                h / w * (math.sqrt(1 + (v / h) ** 2) - math.sqrt(1 + (va / h) ** 2))
                + (v * length - w * length**2 / 2) / ea
            )
        return [x - xf, z - zf]

    h0 = max(w * length / 4, 1.0)
    sol, info, ier, msg = fsolve(
        eqs, [h0, w * zf + 0.5 * w * length * 0.5], full_output=True, xtol=1e-13
    )
    if ier != 1:
        raise RuntimeError(f"catenary: {msg}")
    h, v = abs(sol[0]), sol[1]
    return float(h), float(v)


def taut_string_period(
    length: float, gamma0: float, tension: float, strain: float, mode: int = 1
) -> float:
    """Transverse period [s] of mode n of a taut string of unstretched length L.

    1/f with f = (n/2ℓ) sqrt(T/γ) on the stretched length ℓ = L (1 + ε0) and the mass per
    stretched length γ = γ0/(1 + ε0): 2 L sqrt(γ0 (1 + ε0)/T0)/n.
    """
    return 2.0 * length * math.sqrt(gamma0 * (1.0 + strain) / tension) / mode


def axial_transit_time(length: float, ea: float, gamma0: float) -> float:
    """Time [s] for an axial wave to cross a line: L/c with c = sqrt(EA/γ0) in s-units."""
    return length / math.sqrt(ea / gamma0)


def submerged_weight(gamma0: float, diameter: float, rho: float, g: float = 9.81) -> float:
    """w = g (γ0 − ρ π d²/4) [N/m] for a line whose volume is π d²/4 per metre."""
    return g * (gamma0 - rho * np.pi * diameter**2 / 4.0)
