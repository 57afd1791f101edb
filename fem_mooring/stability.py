"""Linear stability bounds of the explicit integrators on the DG cable operator.

The bound on the CFL number C = λ Δt (2P + 1)/h (the definition of
:meth:`fem_mooring.system.CableSystem.stable_dt`) is found by von Neumann analysis:

1. the spectrum of the semi-discrete DG operator of the linear wave system
   q_t − v_s = 0, v_t − c² q_s = 0 with the local Lax–Friedrichs flux of parameter λ ≥ c
   (the cable's axial wave with λ = c, and its slower transverse waves with c < λ), on a
   uniform periodic mesh, from the Fourier symbol of one element (Legendre basis; the
   spectrum does not depend on the nodal basis);
2. the stability function R(z) of the PETSc TS scheme itself, measured by one step of that
   TS on the linear test system y' = z y (each complex z as a real 2 × 2 block), at 64
   points of a circle, which gives the coefficients of the polynomial R;
3. the largest C for which |R(Δt z)| ≤ 1 on the whole spectrum (bisection).

The same stability function gives the radius of the stability region in every direction of
the left half-plane (:func:`stability_radii`), hence the largest step for the stiff local
eigenvalues of the distributed forces, e.g. the seabed's damped spring
(:func:`stable_step`).  See ``docs/stability.md``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.polynomial import legendre

SPEED_RATIOS = (0.0, 0.25, 0.5, 0.75, 1.0)
"""Wave speed / LLF parameter ratios c/λ over which the bound is the minimum."""


def _legendre_basis(degree: int, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal Legendre polynomials on [0, 1] at ``x``: values and derivatives."""
    V = np.zeros((degree + 1, len(x)))
    D = np.zeros_like(V)
    for k in range(degree + 1):
        c = np.zeros(k + 1)
        c[k] = 1.0
        V[k] = np.sqrt(2 * k + 1) * legendre.legval(2 * x - 1, c)
        D[k] = np.sqrt(2 * k + 1) * 2 * legendre.legval(2 * x - 1, legendre.legder(c))
    return V, D


@lru_cache(maxsize=32)
def _element_matrices(degree: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """S[j, k] = ∫ φ_j' φ_k on [0, 1] and the traces φ(0), φ(1) (orthonormal Legendre)."""
    xg, wg = legendre.leggauss(degree + 2)
    xg, wg = (xg + 1) / 2, wg / 2
    V, D = _legendre_basis(degree, xg)
    p0 = _legendre_basis(degree, np.array([0.0]))[0][:, 0]
    p1 = _legendre_basis(degree, np.array([1.0]))[0][:, 0]
    return (D * wg) @ V.T, p0, p1


def dg_symbol(degree: int, theta: float, speed_ratio: float = 1.0) -> np.ndarray:
    """Fourier symbol of the LLF–DG wave operator on an element of unit size, λ = 1.

    Args:
        degree: P.
        theta: phase shift between neighbouring elements [rad].
        speed_ratio: c/λ ∈ [0, 1], wave speed over the flux's dissipation parameter.

    Returns:
        the 2(P + 1) × 2(P + 1) complex matrix G with U_t = G U for U = (q, v) modes.
    """
    S, p0, p1 = _element_matrices(degree)
    A = np.array([[0.0, -1.0], [-(speed_ratio**2), 0.0]])  # flux F = A U
    eye = np.eye(2)
    e = np.exp(1j * theta)
    G = np.kron(A, S).astype(complex)
    # right face: F̂ = ½ A (U_e(1) + U_{e+1}(0)) − ½ (U_{e+1}(0) − U_e(1)), term −F̂ φ(1)
    own, nb = np.outer(p1, p1), e * np.outer(p1, p0)
    G -= np.kron(0.5 * A, own + nb) - np.kron(0.5 * eye, nb - own)
    # left face: F̂ = ½ A (U_{e−1}(1) + U_e(0)) − ½ (U_e(0) − U_{e−1}(1)), term +F̂ φ(0)
    own, nb = np.outer(p0, p0), np.outer(p0, p1) / e
    G += np.kron(0.5 * A, nb + own) - np.kron(0.5 * eye, own - nb)
    return G


@lru_cache(maxsize=64)
def dg_spectrum(degree: int, speed_ratio: float = 1.0, n_theta: int = 128) -> np.ndarray:
    """Eigenvalues of :func:`dg_symbol` over θ ∈ [0, 2π) (for λ = 1, h = 1) [-]."""
    thetas = np.linspace(0.0, 2.0 * np.pi, n_theta, endpoint=False)
    return np.concatenate([np.linalg.eigvals(dg_symbol(degree, t, speed_ratio)) for t in thetas])


@dataclass(frozen=True)
class Scheme:
    """An explicit PETSc TS scheme: its type and the options that select the method.

    Attributes:
        ts_type: ``ssp``, ``rk`` or ``euler``.
        options: the method options, e.g. (("ts_ssp_type", "rks3"), ("ts_ssp_nstages", "4")).
    """

    ts_type: str
    options: tuple[tuple[str, str], ...] = ()

    @property
    def label(self) -> str:
        """A short name, e.g. ``ssp/rks3 (4 stages)``."""
        o = dict(self.options)
        if self.ts_type == "ssp":
            return f"ssp/{o.get('ts_ssp_type', 'rks2')} ({o.get('ts_ssp_nstages', '5')} stages)"
        if self.ts_type == "rk":
            return f"rk/{o.get('ts_rk_type', '3bs')}"
        return self.ts_type


METHOD_OPTIONS = {"ssp": ("ts_ssp_type", "ts_ssp_nstages"), "rk": ("ts_rk_type",)}
"""The options that select the method of each explicit TS type."""


def stability_function(scheme: Scheme, z: np.ndarray) -> np.ndarray:
    """R(z) of the scheme: one PETSc TS step of size 1 on y' = z y for every z.

    Each complex z is the real block [[Re z, −Im z], [Im z, Re z]] acting on (Re y, Im y).
    """
    from petsc4py import PETSc

    from . import compat

    z = np.asarray(z, dtype=complex).ravel()
    a, b = z.real.copy(), z.imag.copy()
    prefix = "fem_mooring_stability_"
    opts = PETSc.Options(prefix)
    keys = ["ts_type", "ts_adapt_type", *[k for k, _ in scheme.options]]
    opts["ts_type"] = scheme.ts_type
    opts["ts_adapt_type"] = "none"
    for k, v in scheme.options:
        opts[k] = v
    compat.alias_petsc_options(opts, keys)

    def rhs(ts, t, Y, F):
        y = Y.getArray(readonly=True).reshape(-1, 2)
        f = F.getArray().reshape(-1, 2)
        f[:, 0] = a * y[:, 0] - b * y[:, 1]
        f[:, 1] = b * y[:, 0] + a * y[:, 1]

    try:
        ts = PETSc.TS().create(comm=PETSc.COMM_SELF)
        ts.setOptionsPrefix(prefix)
        y = PETSc.Vec().createSeq(2 * z.size, comm=PETSc.COMM_SELF)
        ts.setRHSFunction(rhs, y.duplicate())
        ts.setFromOptions()
        ts.setTime(0.0)
        ts.setTimeStep(1.0)
        ts.setMaxTime(1.0)
        ts.setMaxSteps(1)
        ts.setExactFinalTime(PETSc.TS.ExactFinalTime.MATCHSTEP)
        arr = y.getArray()
        arr[0::2], arr[1::2] = 1.0, 0.0
        ts.solve(y)
        out = y.getArray(readonly=True).reshape(-1, 2)
        R = out[:, 0] + 1j * out[:, 1]
        ts.destroy()
    finally:
        for k in keys:
            opts.delValue(k)
    return R


SAMPLES = 64
RADIUS = 8.0


@lru_cache(maxsize=32)
def stability_polynomial(scheme: Scheme) -> np.ndarray:
    """Coefficients c_k of R(z) = Σ c_k z^k (ascending), from one PETSc step at 64 points.

    R is sampled on the circle |z| = 8 and transformed (exact for a polynomial of degree
    < 64, i.e. every explicit Runge–Kutta scheme with fewer stages); coefficients below
    round-off are dropped.  The result is checked against PETSc at points inside and
    outside the circle.

    Raises:
        ValueError: R is not such a polynomial (not an explicit Runge–Kutta scheme).
    """
    k = np.arange(SAMPLES)
    zs = RADIUS * np.exp(2j * np.pi * k / SAMPLES)
    Rs = stability_function(scheme, zs)
    c = np.fft.fft(Rs) / SAMPLES / RADIUS**k
    noise = 1e-13 * np.max(np.abs(Rs))
    c[np.abs(c) * RADIUS**k < noise] = 0.0
    c = np.real_if_close(c, tol=1e6)
    degree = int(np.max(np.flatnonzero(c), initial=0))
    c = np.real(c[: degree + 1]).astype(float)
    test = np.array([-2.5, 1.5j, -1.0 + 2.0j, -6.0 + 0.5j, 3.0j - 0.5])
    direct = stability_function(scheme, test)
    poly = np.polynomial.polynomial.polyval(test, c)
    if not np.allclose(poly, direct, rtol=1e-8, atol=1e-10):
        raise ValueError(f"{scheme.label}: the stability function is not a polynomial")
    return c


def _largest_scale(scheme: Scheme, z: np.ndarray, hi: float, tol: float = 1e-10) -> float:
    """Largest c ≤ hi with |R(c z)| ≤ 1 + tol on all of ``z`` (bisection to 1e-7 relative)."""
    coef = stability_polynomial(scheme)

    def stable(s):
        return bool(np.max(np.abs(np.polynomial.polynomial.polyval(s * z, coef))) <= 1.0 + tol)

    if stable(hi):
        return hi
    lo = 0.0
    while hi - lo > 1e-7 * hi:
        mid = 0.5 * (lo + hi)
        if stable(mid):
            lo = mid
        else:
            hi = mid
    return lo


@lru_cache(maxsize=128)
def cfl_bound(scheme: Scheme, degree: int) -> float:
    """Largest CFL number C = λ Δt (2P + 1)/h for which the scheme is linearly stable.

    Minimum over the LLF–DG spectra of waves with c/λ in :data:`SPEED_RATIOS`.  Zero when
    no positive step is stable (forward Euler on DG with P ≥ 1).
    """
    z = np.concatenate([dg_spectrum(degree, r) for r in SPEED_RATIOS]) / (2 * degree + 1)
    z = z[np.abs(z) > 1e-12]
    bound = _largest_scale(scheme, z, hi=50.0)
    return bound if bound > 1e-3 else 0.0


ANGLES = np.linspace(0.5 * np.pi, np.pi, 91)
"""Directions arg z of the left half-plane at which the stability radius is tabulated."""


@lru_cache(maxsize=32)
def stability_radii(scheme: Scheme) -> np.ndarray:
    """ρ(φ) for φ in :data:`ANGLES`: |R(r e^{iφ})| ≤ 1 for all 0 ≤ r ≤ ρ(φ)."""
    r = np.linspace(0.0, 1.0, 201)[1:]
    return np.array([_largest_scale(scheme, r * np.exp(1j * a), hi=100.0) for a in ANGLES])


def axis_intervals(scheme: Scheme) -> tuple[float, float]:
    """(r_real, r_imag): |R(−x)| ≤ 1 for 0 ≤ x ≤ r_real, |R(i y)| ≤ 1 for |y| ≤ r_imag."""
    radii = stability_radii(scheme)
    return float(radii[-1]), float(radii[0])


def stable_step(scheme: Scheme, eigenvalues: np.ndarray) -> float:
    """Largest Δt [s] with Δt λ inside the stability region for every λ [1/s] given.

    Eigenvalues with a positive real part (a growing physical mode) are measured by their
    modulus on the imaginary axis.  inf when there are none.
    """
    lam = np.asarray(eigenvalues, dtype=complex)
    lam = lam[np.abs(lam) > 0.0]
    if lam.size == 0:
        return np.inf
    # negative reals (drag, friction: state dependent, every step) lie on the direction
    # φ = π of the table, so their limit is the real interval over |λ|; the rest (the
    # seabed's damped spring: constant per line) goes through the table, memoised
    neg = (lam.imag == 0.0) & (lam.real < 0.0)
    out = np.inf
    if neg.any():
        out = float(stability_radii(scheme)[-1] / np.max(-lam.real[neg]))
    rest = lam[~neg]
    if rest.size:
        out = min(out, _table_step(scheme, tuple(rest.tolist())))
    return out


@lru_cache(maxsize=256)
def _table_step(scheme: Scheme, lam: tuple[complex, ...]) -> float:
    """:func:`stable_step` of eigenvalues by the tabulated stability radii."""
    lam = np.asarray(lam, dtype=complex)
    radii = stability_radii(scheme)
    phi = np.clip(np.abs(np.angle(lam)), ANGLES[0], ANGLES[-1])
    i = np.clip(np.searchsorted(ANGLES, phi), 1, len(ANGLES) - 1)
    rho = np.minimum(radii[i - 1], radii[i])  # between two directions: the smaller radius
    on = np.isclose(ANGLES[i], phi, rtol=0.0, atol=1e-12)
    rho = np.where(on, radii[i], rho)  # on a tabulated direction: its radius
    return float(np.min(rho / np.abs(lam)))


__all__ = [
    "METHOD_OPTIONS",
    "SPEED_RATIOS",
    "Scheme",
    "ANGLES",
    "axis_intervals",
    "cfl_bound",
    "dg_spectrum",
    "dg_symbol",
    "stability_function",
    "stability_polynomial",
    "stability_radii",
    "stable_step",
]
