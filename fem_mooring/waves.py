"""Linear (Airy) waves and JONSWAP seas: the wave kinematics, written once for UFL and NumPy.

A :class:`WaveField` is a sum of Airy components of amplitude a, angular frequency ω,
wave number k (from the dispersion relation ω² = g k tanh(k h), :func:`wave_number`),
heading β and phase φ, with the phase function θ = ω t − k (x cos β + y sin β) + φ:

    η = ρ(t) Σ a cos θ,
    u_h = ρ(t) Σ a ω C(z) cos θ  (along β),   w = −ρ(t) Σ a ω S(z) sin θ,
    C = cosh k(z + h)/sinh kh,   S = sinh k(z + h)/sinh kh,

z upwards from the mean surface (seabed at z = −h).  C and S are evaluated as
(e^{kz} ± e^{−2kh} e^{−kz})/(1 − e^{−2kh}), which does not overflow in deep water; for
kh > 37 the e^{−2kh} terms are dropped (below 1e-16 of the surface amplitude).  The
acceleration is the local ∂u/∂t of linear theory, ρ ∂u/∂t + ρ' u (convective terms are
second order).  ρ(t) is the cosine ramp ½(1 − cos π t/t_r) over ``ramp_time`` t_r.

Above the mean surface: ``stretching = "wheeler"`` evaluates the fields at
z' = (z − η) h/(h + η) (Wheeler 1970), ``"none"`` at z itself; in both, the evaluation
point is capped at z = 0, so the fields above the surface are those at the (stretched)
surface.  The accelerations are those of the linear field at z' (the time derivative of
the stretching itself is not included).

The same function :func:`kinematics` builds the UFL expression that the form compiles
(parameters as literal floats, t a ``fem.Constant``) and evaluates the NumPy arrays: it
takes the operations as a namespace (:data:`UFL` or :data:`NP`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
import ufl

#: kh above which the dispersion relation and the depth functions take their deep-water
#: forms (tanh kh = 1 and e^{−kh} below 1e-16).
DEEP_KH = 37.0
#: Miche's breaking limit H/L ≤ MICHE tanh(kh) of a regular wave.
MICHE = 0.142
#: The limiting steepness Hs/Lp ≤ SEA_STEEPNESS tanh(k_p h) of a JONSWAP sea (DNV-RP-C205:
#: 1/15 in deep water, with Miche's depth factor).
SEA_STEEPNESS = 1.0 / 15.0

NP = SimpleNamespace(
    cos=np.cos,
    sin=np.sin,
    exp=np.exp,
    minimum=np.minimum,
    select=lambda cond, a, b: np.where(cond, a, b),
    lt=np.less,
    vector=lambda c: np.stack(np.broadcast_arrays(*c), axis=-1),
)
UFL = SimpleNamespace(
    cos=ufl.cos,
    sin=ufl.sin,
    exp=ufl.exp,
    minimum=ufl.min_value,
    select=ufl.conditional,
    lt=ufl.lt,
    vector=ufl.as_vector,
)


def wave_number(omega: float, depth: float, g: float = 9.81, tol: float = 1e-12) -> float:
    """k [1/m] with ω² = g k tanh(k h): Newton's method to a relative residual ``tol``.

    Deep water (ω² h/g ≥ DEEP_KH, so kh ≥ DEEP_KH and tanh kh = 1 to round-off): k = ω²/g.

    Args:
        omega: ω [rad/s] > 0.  depth: h [m] > 0.  g: gravity [m/s^2].
    """
    if omega <= 0.0 or depth <= 0.0:
        raise ValueError(f"need omega > 0 and depth > 0, got {omega=}, {depth=}")
    w2 = omega * omega
    k_deep = w2 / g
    if k_deep * depth >= DEEP_KH:
        return k_deep
    k = k_deep / math.sqrt(math.tanh(k_deep * depth))  # within a few % for every kh
    for _ in range(50):
        th = math.tanh(k * depth)
        f = g * k * th - w2
        if abs(f) <= tol * w2 * 1e-2:
            break
        k -= f / (g * th + g * k * depth * (1.0 - th * th))
    return k


def dispersion_residual(k: float, omega: float, depth: float, g: float = 9.81) -> float:
    """|g k tanh(kh) − ω²|/ω² [-]."""
    return abs(g * k * math.tanh(k * depth) - omega * omega) / (omega * omega)


def jonswap(omega, hs: float, tp: float, gamma: float = 3.3):
    """JONSWAP spectral density S(ω) [m² s/rad] (DNV-RP-C205 §3.5.5).

    S = (1 − 0.287 ln γ) (5/16) Hs² ω_p⁴ ω⁻⁵ exp(−5/4 (ω/ω_p)⁻⁴) γ^exp(−(ω − ω_p)²/(2σ²ω_p²)),
    σ = 0.07 (ω ≤ ω_p), 0.09 (ω > ω_p), ω_p = 2π/T_p.

    Args:
        omega: ω [rad/s] (array).  hs: Hs [m].  tp: T_p [s].  gamma: peak enhancement γ [-].
    """
    w = np.asarray(omega, float)
    wp = 2.0 * math.pi / tp
    sigma = np.where(w <= wp, 0.07, 0.09)
    pm = 5.0 / 16.0 * hs**2 * wp**4 * w**-5.0 * np.exp(-1.25 * (w / wp) ** -4.0)
    return (
        (1.0 - 0.287 * math.log(gamma))
        * pm
        * gamma ** np.exp(-0.5 * ((w - wp) / (sigma * wp)) ** 2)
    )


@dataclass(frozen=True)
class Component:
    """One Airy component: amplitude a [m], ω [rad/s], k [1/m], heading β [rad], phase φ [rad]."""

    amplitude: float
    omega: float
    k: float
    heading: float
    phase: float


@dataclass(frozen=True)
class WaveField:
    """A sum of Airy components over water of depth h (see the module docstring).

    Attributes:
        components: the :class:`Component` s.  depth: h [m].  stretching: ``"wheeler"``
            or ``"none"``.  ramp_time: t_r of the cosine ramp [s] (0: none).
        kind: ``"airy"`` or ``"jonswap"`` (a label).  period: T or T_p [s].
    """

    components: tuple[Component, ...]
    depth: float
    stretching: str = "wheeler"
    ramp_time: float = 0.0
    kind: str = "airy"
    period: float = 0.0

    @property
    def speed_bound(self) -> float:
        """An upper bound of |u| [m/s] anywhere: Σ a ω coth(kh) (the surface value)."""
        return sum(c.amplitude * c.omega / math.tanh(c.k * self.depth) for c in self.components)

    @property
    def significant_height(self) -> float:
        """4 (Σ a²/2)^½ [m] of the components."""
        return 4.0 * math.sqrt(sum(0.5 * c.amplitude**2 for c in self.components))

    def _ramp(self, ns, t):
        tr = self.ramp_time
        if tr <= 0.0:
            return 1.0, 0.0
        arg = math.pi / tr * t
        up = ns.lt(t, tr)
        return (
            ns.select(up, 0.5 * (1.0 - ns.cos(arg)), 1.0),
            ns.select(up, 0.5 * math.pi / tr * ns.sin(arg), 0.0),
        )

    def _phases(self, ns, x, y, t):
        return [
            c.omega * t - c.k * (math.cos(c.heading) * x + math.sin(c.heading) * y) + c.phase
            for c in self.components
        ]

    def elevation(self, ns, x, y, t):
        """η [m] at horizontal position (x, y) [m] and time t [s] (operations ``ns``)."""
        ramp, _ = self._ramp(ns, t)
        th = self._phases(ns, x, y, t)
        return ramp * sum(c.amplitude * ns.cos(p) for c, p in zip(self.components, th, strict=True))

    def kinematics(self, ns, x, y, z, t):
        """(velocity, acceleration) [m/s, m/s^2], each (u, v, w), at (x, y, z) [m] and t [s]."""
        ramp, dramp = self._ramp(ns, t)
        th = self._phases(ns, x, y, t)
        h = self.depth
        if self.stretching == "wheeler":
            eta = ramp * sum(
                c.amplitude * ns.cos(p) for c, p in zip(self.components, th, strict=True)
            )
            z = (z - eta) * h / (h + eta)
        z = ns.minimum(z, 0.0)
        vel, acc = [0.0] * 3, [0.0] * 3
        for c, p in zip(self.components, th, strict=True):
            cb, sb = math.cos(c.heading), math.sin(c.heading)
            kh = c.k * h
            e2 = 0.0 if kh > DEEP_KH else math.exp(-2.0 * kh)
            E = ns.exp(c.k * z)
            C = (E + e2 / E) / (1.0 - e2) if e2 else E
            S = (E - e2 / E) / (1.0 - e2) if e2 else E
            aw, aw2 = c.amplitude * c.omega, c.amplitude * c.omega**2
            cos, sin = ns.cos(p), ns.sin(p)
            uh, duh = aw * C * cos, -aw2 * C * sin
            w, dw = -aw * S * sin, -aw2 * S * cos
            vel = [vel[0] + cb * uh, vel[1] + sb * uh, vel[2] + w]
            acc = [acc[0] + cb * duh, acc[1] + sb * duh, acc[2] + dw]
        return (
            [ramp * v for v in vel],
            [ramp * a + dramp * v for a, v in zip(acc, vel, strict=True)],
        )

    # ------------------------------------------------------------- front ends -----
    def velocity(self, x, t):
        """u [m/s] as a UFL 3-vector at the position expression ``x`` and time ``t``."""
        return UFL.vector(self.kinematics(UFL, x[0], x[1], x[2], t)[0])

    def acceleration(self, x, t):
        """∂u/∂t [m/s^2] as a UFL 3-vector."""
        return UFL.vector(self.kinematics(UFL, x[0], x[1], x[2], t)[1])

    def velocity_np(self, x, t: float) -> np.ndarray:
        """u [m/s] at points ``x`` (..., 3) [m] and time ``t`` [s] (NumPy)."""
        x = np.asarray(x, float)
        return NP.vector(self.kinematics(NP, x[..., 0], x[..., 1], x[..., 2], t)[0])

    def acceleration_np(self, x, t: float) -> np.ndarray:
        """∂u/∂t [m/s^2] at points ``x`` (..., 3) [m] (NumPy)."""
        x = np.asarray(x, float)
        return NP.vector(self.kinematics(NP, x[..., 0], x[..., 1], x[..., 2], t)[1])

    def elevation_np(self, x, y, t) -> np.ndarray:
        """η [m] (NumPy)."""
        return np.asarray(self.elevation(NP, np.asarray(x, float), np.asarray(y, float), t))


def airy(
    height: float,
    period: float,
    depth: float,
    *,
    g: float = 9.81,
    direction: float = 0.0,
    phase: float = 0.0,
    stretching: str = "wheeler",
    ramp_time: float = 0.0,
) -> WaveField:
    """A regular wave of height H [m] and period T [s]; direction, phase in degrees."""
    om = 2.0 * math.pi / period
    comp = Component(
        0.5 * height, om, wave_number(om, depth, g), math.radians(direction), math.radians(phase)
    )
    return WaveField((comp,), depth, stretching, ramp_time, "airy", period)


def jonswap_sea(
    hs: float,
    tp: float,
    depth: float,
    *,
    g: float = 9.81,
    gamma: float = 3.3,
    direction: float = 0.0,
    seed: int = 0,
    components: int = 30,
    frequency_range: tuple[float, float] | None = None,
    stretching: str = "wheeler",
    ramp_time: float = 0.0,
) -> WaveField:
    """A realisation of a JONSWAP sea: N components at the midpoints ω_i of N equal bins
    of ``frequency_range`` [rad/s] (default [0.5, 3] ω_p), a_i = (2 S(ω_i) Δω)^½, phases
    uniform in [0, 2π) from ``numpy.random.default_rng(seed)``.  The realisation repeats
    after 2π/Δω [s]."""
    wp = 2.0 * math.pi / tp
    lo, hi = frequency_range or (0.5 * wp, 3.0 * wp)
    dw = (hi - lo) / components
    om = lo + dw * (np.arange(components) + 0.5)
    amp = np.sqrt(2.0 * jonswap(om, hs, tp, gamma) * dw)
    phase = np.random.default_rng(seed).uniform(0.0, 2.0 * math.pi, components)
    beta = math.radians(direction)
    comps = tuple(
        Component(float(a), float(w), wave_number(float(w), depth, g), beta, float(p))
        for a, w, p in zip(amp, om, phase, strict=True)
    )
    return WaveField(comps, depth, stretching, ramp_time, "jonswap", tp)


class BodyWaves:
    """The buoy library's fluid (:class:`buoy.fluid.Fluid`) for waves plus a uniform current.

    Args:
        waves: the :class:`WaveField`.  current: uniform current [m/s].
    """

    still = False
    steady = False

    def __init__(self, waves: WaveField, current=(0.0, 0.0, 0.0)) -> None:
        self.waves = waves
        self.current = np.asarray(current, float)

    def velocity(self, x, t: float) -> tuple[float, float, float]:
        """Fluid velocity at ``x`` [m], time ``t`` [s], inertial [m/s]."""
        return tuple(float(c) for c in self.current + self.waves.velocity_np(x, t))

    def acceleration(self, x, t: float) -> tuple[float, float, float]:
        """Fluid acceleration at ``x`` [m] and ``t`` [s], inertial [m/s^2]."""
        return tuple(float(c) for c in self.waves.acceleration_np(x, t))
