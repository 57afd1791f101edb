"""The elastic catenary in closed form: the static shape of a line between two points.

A line of unstretched length L [m], submerged weight w [N/m] per unstretched metre and
axial stiffness EA [N] (T = EA ε) hangs in the vertical plane through its ends.  With the
unstretched coordinate s, the horizontal tension H [N] is constant and the vertical
component of the tension vector T q/|q| grows with the weight carried,

    V(s) = V_0 + w (s − L_B)⁺,      T(s) = (H² + V(s)²)^½,

where V_0 is the vertical component at s = 0 (negative when the line leaves that end
downwards) and L_B is the length resting on a frictionless seabed (0 for a suspended line).
Integrating dx/ds = H/T + H/EA and dz/ds = V/T + V/EA from the end at s = 0 (Irvine 1981,
Eqs. 2.4–2.5),

    x(s) = H s/EA + min(s, L_B) + (H/w) [asinh(V(s)/H) − asinh(V_0/H)],
    z(s) = (V_0 σ + w σ²/2)/EA + (T(s) − T(L_B))/w,        σ = (s − L_B)⁺.

The two end conditions x(L) = X, z(L) = Z (the horizontal span X > 0 and the rise Z of the
far end) fix the two unknowns: (H, V_0) of a suspended line (:func:`suspended`), or
(H, L_B) with V_0 = 0 of a line whose start rests on the seabed (:func:`grounded`).  Each
is solved by nested one-dimensional safeguarded root finding, so that it converges from
any slack ratio L/chord, taut or slack.  :func:`between` places the solution between two
points in space.  Plain NumPy; it knows nothing of the finite elements.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

TOL = 1e-13
"""Relative tolerance of the unknowns V_0 (to w L + H) and L_s (to L) [-]."""
LOG_TOL = 1e-14
"""Tolerance of log H [-]."""


@dataclass(frozen=True)
class Catenary:
    """A solved elastic catenary in its vertical plane (s = 0 at the origin).

    Attributes:
        H: horizontal tension [N].  V0: vertical tension component at s = 0 [N].
        length: L [m].  weight: w [N/m].  EA: axial stiffness [N].
        grounded_length: L_B, the length resting on the seabed from s = 0 [m].
    """

    H: float
    V0: float
    length: float
    weight: float
    EA: float
    grounded_length: float = 0.0

    def vertical(self, s):
        """V(s) [N], the vertical component of the tension vector."""
        return self.V0 + self.weight * np.maximum(np.asarray(s, float) - self.grounded_length, 0.0)

    def tension(self, s):
        """T(s) = (H² + V(s)²)^½ [N]."""
        return np.hypot(self.H, self.vertical(s))

    @property
    def end_tensions(self) -> tuple[float, float, float]:
        """(H, V(0), V(L)) [N]: the horizontal and the two end vertical components."""
        return self.H, float(self.vertical(0.0)), float(self.vertical(self.length))

    def position(self, s) -> tuple[np.ndarray, np.ndarray]:
        """(x(s), z(s)) [m] relative to the end at s = 0 (equations above)."""
        s = np.asarray(s, float)
        H, w, EA, lb = self.H, self.weight, self.EA, self.grounded_length
        V = self.vertical(s)
        sig = np.maximum(s - lb, 0.0)
        x = H * s / EA + np.minimum(s, lb) + (H / w) * (np.arcsinh(V / H) - math.asinh(self.V0 / H))
        z = (self.V0 * sig + 0.5 * w * sig**2) / EA + (np.hypot(H, V) - math.hypot(H, self.V0)) / w
        return x, z

    def strain_vector(self, s) -> tuple[np.ndarray, np.ndarray]:
        """(q_x, q_z) = (1 + T/EA) (H, V)/T, the components of q = ∂r/∂s [-]."""
        V = self.vertical(s)
        T = np.hypot(self.H, V)
        f = (1.0 + T / self.EA) / T
        return self.H * f, V * f


def _root(f: Callable[[float], float], lo: float, hi: float, xtol: float) -> float:
    """Root of f on a bracket [lo, hi] with f(lo) ≤ 0 ≤ f(hi), to the bracket width
    ``xtol``: Illinois regula falsi, with a bisection whenever the bracket does not halve."""
    flo, fhi = f(lo), f(hi)
    if not (flo <= 0.0 <= fhi):
        raise ValueError("catenary: root not bracketed")
    side = 0
    for _ in range(400):
        width = hi - lo
        x = hi - fhi * (hi - lo) / (fhi - flo) if fhi != flo else 0.5 * (lo + hi)
        if not lo < x < hi:
            x = 0.5 * (lo + hi)
        fx = f(x)
        if fx == 0.0:
            return x
        if fx < 0.0:
            lo, flo = x, fx
            if side == -1:
                fhi *= 0.5
            side = -1
        else:
            hi, fhi = x, fx
            if side == 1:
                flo *= 0.5
            side = 1
        if hi - lo > 0.5 * width:  # slow progress: bisect once
            m = 0.5 * (lo + hi)
            fm = f(m)
            if fm < 0.0:
                lo, flo = m, fm
            else:
                hi, fhi = m, fm
            side = 0
        if hi - lo <= xtol:
            break
    return 0.5 * (lo + hi)


def _expand(f: Callable[[float], float], lo: float, hi: float) -> tuple[float, float]:
    """Widen [lo, hi] (lo < hi) until f(lo) < 0 < f(hi) for an increasing f."""
    for _ in range(200):
        if f(lo) < 0.0:
            break
        lo -= 2.0 * (hi - lo)
    for _ in range(200):
        if f(hi) > 0.0:
            break
        hi += 2.0 * (hi - lo)
    return lo, hi


def _check(length: float, weight: float, EA: float, span_h: float) -> None:
    for name, value in (("length", length), ("weight", weight), ("EA", EA), ("span", span_h)):
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"catenary: {name} must be finite and > 0, got {value!r}")


def suspended(length: float, weight: float, EA: float, span_h: float, span_v: float) -> Catenary:
    """The suspended elastic catenary (no seabed): solve x(L) = X, z(L) = Z for (H, V_0).

    For a fixed H, z(L) is strictly increasing in V_0,

        ∂z(L)/∂V_0 = L/EA + (V(L)/T(L) − V_0/T(0))/w > 0,

    and unbounded both ways, so V_0(H) is the unique root of z(L) = Z.  The remaining
    condition x(L; H, V_0(H)) = X is then solved for log H, from H → 0 (x(L) → 0) to H → ∞
    (x(L) → ∞).  Taut lines (L below the chord) are included: they stretch.

    Args:
        length: L [m].  weight: w [N/m] (> 0).  EA: [N].
        span_h: horizontal span X > 0 from the end at s = 0 to the end at s = L [m].
        span_v: rise Z of the end at s = L over the end at s = 0 [m] (any sign).

    Raises:
        ValueError: a non-positive length, weight, stiffness or horizontal span.
    """
    _check(length, weight, EA, span_h)
    L, w, X, Z = float(length), float(weight), float(span_h), float(span_v)

    def cat(H: float, V0: float) -> Catenary:
        return Catenary(H, V0, L, w, EA)

    def v0_of(H: float) -> float:
        def fz(V0: float) -> float:
            return float(cat(H, V0).position(L)[1]) - Z

        lo, hi = _expand(fz, -w * L - H, H)
        return _root(fz, lo, hi, TOL * (w * L + H))

    def fx(logH: float) -> float:
        H = math.exp(logH)
        return float(cat(H, v0_of(H)).position(L)[0]) - X

    W = w * L
    lo, hi = _expand(fx, math.log(W) - 2.0, math.log(W) + 2.0)
    H = math.exp(_root(fx, lo, hi, LOG_TOL))
    return cat(H, v0_of(H))


def grounded(length: float, weight: float, EA: float, span_h: float, span_v: float) -> Catenary:
    """A line whose start rests on a frictionless seabed: solve for (H, L_B), V_0 = 0.

    The grounded part carries the constant tension H (strain H/EA); the suspended part
    L_s = L − L_B starts tangent to the seabed.  The end conditions are

        X = L_B + H L/EA + (H/w) asinh(w L_s/H),
        Z = w L_s²/(2 EA) + ((H² + w² L_s²)^½ − H)/w.

    For a fixed H the second is increasing in L_s (root in [0, (Z² + 2 Z H/w)^½]); the
    first is then solved for log H.  As H → 0 the line hangs straight down to the seabed,
    x(L) → L − Z, so a tensioned solution needs X > L − Z.

    Args:
        length, weight, EA: as in :func:`suspended`.  span_h: X > 0 [m].
        span_v: rise Z > 0 of the far end over the seabed [m].

    Raises:
        ValueError: no grounded solution: Z ≤ 0, X ≤ L − Z (the line would pile up on the
            seabed), or the line lifts off its start (use :func:`suspended`).
    """
    _check(length, weight, EA, span_h)
    L, w, X, Z = float(length), float(weight), float(span_h), float(span_v)
    if Z <= 0.0:
        raise ValueError(f"catenary: the far end must be above the seabed, rise {Z:g} m")
    if X <= L - Z:
        raise ValueError(
            f"catenary: span {X:g} m is not above L − Z = {L - Z:g} m; the line has no "
            "tensioned equilibrium (it would pile up on the seabed)"
        )

    def ls_of(H: float) -> float:
        def fz(ls: float) -> float:
            return 0.5 * w * ls * ls / EA + (math.hypot(H, w * ls) - H) / w - Z

        return _root(fz, 0.0, math.sqrt(Z * Z + 2.0 * Z * H / w), TOL * L)

    def x_of(H: float, ls: float) -> float:
        return L - ls + H * L / EA + (H / w) * math.asinh(w * ls / H)

    def fx(logH: float) -> float:
        H = math.exp(logH)
        return x_of(H, ls_of(H)) - X

    if L <= Z:
        raise ValueError("catenary: the line is shorter than the rise; it is suspended")
    # the root lies below the H at which the whole line is just suspended (L_s = L; a
    # soft line may never lift off completely) and below the first H with x(L) > X
    hi = math.log(w * L)
    while fx(hi) <= 0.0 and ls_of(math.exp(hi)) < L:
        if hi > 700.0:
            raise ValueError("catenary: no grounded solution (the span is out of reach)")
        hi += 1.0
    if ls_of(math.exp(hi)) >= L:
        lo = hi - 1.0
        while ls_of(math.exp(lo)) >= L:  # L_s → Z < L as H → 0
            lo -= 1.0
        hi = _root(lambda lh: ls_of(math.exp(lh)) - L, lo, hi, LOG_TOL)
        if fx(hi) < 0.0:
            raise ValueError("catenary: the line lifts off its start; it is suspended")
    lo = hi - 1.0
    while fx(lo) > 0.0 and lo > -700.0:
        lo -= 1.0
    H = math.exp(_root(fx, lo, hi, LOG_TOL))
    ls = ls_of(H)
    return Catenary(H, 0.0, L, w, EA, grounded_length=max(L - ls, 0.0))


@dataclass(frozen=True)
class Placed:
    """A catenary placed between two points A (s = 0) and B (s = L) in space.

    Attributes:
        catenary: the solution in its plane, from the end at s = 0 of that solution.
        origin: that end's position [m] (a grounded line: on its resting level).
        e_h: the horizontal unit vector towards the other end.  reversed: whether the
            solution runs from B to A (s ↦ L − s).
    """

    catenary: Catenary
    origin: np.ndarray
    e_h: np.ndarray
    reversed: bool = False

    def _s(self, s):
        s = np.asarray(s, float)
        return self.catenary.length - s if self.reversed else s

    def position(self, s) -> np.ndarray:
        """r(s) [m], shape (len(s), 3)."""
        c = self.catenary
        sc = self._s(s)
        x, z = c.position(sc)
        return self.origin + np.outer(x, self.e_h) + np.outer(z, (0.0, 0.0, 1.0))

    def strain_vector(self, s) -> np.ndarray:
        """q(s) = ∂r/∂s [-], shape (len(s), 3)."""
        qh, qz = self.catenary.strain_vector(self._s(s))
        q = np.outer(qh, self.e_h) + np.outer(qz, (0.0, 0.0, 1.0))
        return -q if self.reversed else q

    def tension_vector(self, s) -> np.ndarray:
        """The tension vector T q/|q| [N] along increasing s, shape (len(s), 3)."""
        c = self.catenary
        sc = self._s(s)
        t = np.outer(np.full_like(sc, c.H), self.e_h) + np.outer(c.vertical(sc), (0, 0, 1.0))
        return -t if self.reversed else t


def between(
    A,
    B,
    length: float,
    weight: float,
    EA: float,
    seabed_z: float | None = None,
    sink: float = 0.0,
) -> Placed:
    """The elastic catenary from A (s = 0) to B (s = L).

    With a seabed (``seabed_z``), a line whose lower end lies on it (or below it) is solved
    with a grounded length (:func:`grounded`) when the suspended solution would leave that
    end downwards (V < 0 there, i.e. below the seabed); otherwise it is suspended.  The
    grounded part lies at ``seabed_z − sink`` and the rise is measured from there.

    Args:
        A, B: end positions [m].  length: L [m].  weight: w [N/m].  EA: [N].
        seabed_z: seabed height [m], or None for no contact.
        sink: depth of a grounded part below ``seabed_z`` [m] (the static penetration
            w/(k_b d) of a penalty contact).

    Raises:
        ValueError: ends on one vertical, or no tensioned equilibrium (see :func:`grounded`).
    """
    A, B = np.asarray(A, float), np.asarray(B, float)
    rev = B[2] < A[2]
    lo, hi = (B, A) if rev else (A, B)
    d = hi - lo
    dh = np.array([d[0], d[1], 0.0])
    X = float(np.linalg.norm(dh))
    if X <= 1e-9 * max(length, 1.0):
        raise ValueError("catenary: the ends are on one vertical")
    e_h = dh / X
    cat = suspended(length, weight, EA, X, float(d[2]))
    if seabed_z is not None and lo[2] <= seabed_z + 1e-6 * max(abs(seabed_z), 1.0):
        if cat.V0 < 0.0:  # it would leave the seabed downwards: part of it rests there
            base = seabed_z - sink
            cat = grounded(length, weight, EA, X, float(hi[2] - base))
            lo = np.array([lo[0], lo[1], base])
    return Placed(cat, lo, e_h, reversed=bool(rev))


__all__ = ["LOG_TOL", "TOL", "Catenary", "Placed", "between", "grounded", "suspended"]
