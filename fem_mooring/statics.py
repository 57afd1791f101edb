"""Static equilibrium of the lines: a Newton (SNES) solve of the spatial residual with v = 0.

Unknowns are r and q of every line (v is constrained to zero).  The equations are the
equilibrium of the same tension flux and forces as in dynamics, plus the compatibility
q = ∂r/∂s in local-DG form with the end positions as boundary traces:

    ∫ q·φ + ∫ r·φ' − Σ_F {r}·[[φ]] − Σ_ends r_b·φ n = 0,
    −∫ T q/|q|·φ' + Σ_F {T q/|q|}·[[φ]] − Σ_F η [[r]]·[[φ]] + Σ_ends F_end·φ + ∫ f·φ = 0,

with the interior penalty η = K (P + 1)²/h that makes the local-DG system definite (it
vanishes on the exact solution).  Newton starts from each line's elastic catenary
(:func:`catenary_guess`, :mod:`fem_mooring.catenary`) and falls back on a stiffness
continuation and then a pseudo-transient continuation (:class:`StaticSolver`); see
``docs/theory.md`` §6.
"""

from __future__ import annotations

import numpy as np
import ufl
from petsc4py import PETSc

from . import catenary, compat
from .errors import NumericalFailure
from .mesh import END, START


def static_residual(system, ptc=None, r_prev=None):
    """UFL static residual of every line (with the pseudo-transient term if ``ptc``)."""
    phi = ufl.TestFunction(system.V)
    dx, dxm, dS, ds = system._measures()
    n = compat.facet_normal(system.mesh)[0]
    npl = n("+")
    F = None
    for line in system.lines:
        k = line.index
        st = system.state(line, system.u, system.udot)
        pr, pv, pq = (ufl.as_vector([phi[a + i] for i in range(3)]) for a in (0, 3, 6))
        # η = C_1 (P + 1)²/h, with 1/h a constant so a new mesh size does not recompile
        line.inv_h = getattr(line, "inv_h", None) or compat.constant(system.mesh, 1.0 / line.h)
        eta = line.law_constants[0] * (system.degree + 1) ** 2 * line.inv_h
        Tvec = line.tension.flux(st)
        r, q = st.r, st.q
        f = ufl.inner(st.v, pv) * dxm(k)
        f += ufl.inner(q, pq) * dx(k) + ufl.inner(r, pq.dx(0)) * dx(k)
        f -= ufl.inner(ufl.avg(r) * npl, pq("+") - pq("-")) * dS(k)
        f -= ufl.inner(Tvec, pr.dx(0)) * dx(k)
        f += ufl.inner(ufl.avg(Tvec) * npl, pr("+") - pr("-")) * dS(k)
        f -= eta * ufl.inner(r("+") - r("-"), pr("+") - pr("-")) * dS(k)
        for end, tag in zip(line.ends, (START + k, END + k), strict=True):
            f -= ufl.inner(end.static_position(st) * n, pq) * ds(tag)
            f += ufl.inner(end.static_force(st, n, Tvec, eta), pr) * ds(tag)
        for term in line.terms:
            f += term.residual(st, pr, dx(k))
        if line.spec.source is not None:
            f += ufl.inner(line.spec.source(system, line), pr) * dx(k)
        if ptc is not None:
            rp = ufl.as_vector([r_prev[i] for i in range(3)])
            f -= ptc * ufl.inner(r - rp, pr) * dxm(k)
        F = f if F is None else F + f
    return F


def initial_guess(system, x: np.ndarray | None = None) -> np.ndarray:
    """Straight line between the ends if the line is taut, else a shape of length L.

    A slack line whose start lies on the seabed is laid on the seabed and then straight to
    its other end (the catenary's touchdown shape); otherwise it sags in a parabola.  Every
    shape is stretched by a small strain, so that Newton starts with T > 0 everywhere.  This
    is the start of a run without statics; the static solve starts from
    :func:`catenary_guess`.
    """
    x = np.zeros(system.size) if x is None else x
    X = x.reshape(-1, 9)
    for k, line in enumerate(system.lines):
        A, B = (_end_position(line, e) for e in (line.spec.start, line.spec.end))
        r, q = _fallback_shape(system, line.spec, A, B, line.s_nodes.ravel())
        X[system.line_nodes[k].ravel()] = np.hstack([r, np.zeros_like(r), q])
    return x


def catenary_guess(system, x: np.ndarray | None = None, scales=None) -> np.ndarray:
    """The elastic catenary of every line between its end positions (the static solve's
    initial guess); :func:`initial_guess`'s shape for a line that has none.

    A line with weight, two position ends and a horizontal span gets its elastic catenary
    (:func:`catenary_of`; with a grounded length when its lower end is on the seabed and it
    has the ``seabed`` term): the static solution up to the discretisation error.

    Args:
        system: the cable system.  x: the state to fill (default: a new one).
        scales: per line, a factor on the stiffness of its law (default 1).
    """
    x = initial_guess(system, x)
    X = x.reshape(-1, 9)
    for k, line in enumerate(system.lines):
        s = line.s_nodes.ravel()
        scale = 1.0 if scales is None else float(scales[k])
        try:
            cat = catenary_of(system, line, scale=scale)
        except ValueError:
            continue
        tv = cat.tension_vector(s)
        T = np.linalg.norm(tv, axis=1)
        eps = np.array([_strain_of(line.spec.law, t / scale) for t in T])
        q = tv * ((1.0 + eps) / T)[:, None]
        X[system.line_nodes[k].ravel()] = np.hstack([cat.position(s), np.zeros_like(q), q])
    return x


def net_weight(system, spec) -> float:
    """Submerged weight w = γ0 g (1 − ρ/ρ_c) per unstretched length [N/m] (0 without the
    ``gravity`` term)."""
    if "gravity" not in spec.terms:
        return 0.0
    env = system.env_data
    return spec.gamma0 * env.g * (1.0 - env.rho / spec.density)


def catenary_of(system, line, A=None, B=None, scale: float = 1.0) -> catenary.Placed:
    """The elastic catenary of a line between its end positions (``A``, ``B``, default: the
    ends' current positions), with the line's submerged weight and its law's secant
    stiffness at the catenary's mean tension (its EA for a linear law), times ``scale``.

    Raises:
        ValueError: no catenary: no weight, an end that is not a position (a force end), the
            ends on one vertical, or no tensioned equilibrium.
    """
    spec = line.spec
    if any(e.kind in ("force", "free") for e in (spec.start, spec.end)):
        raise ValueError("catenary: a force end")
    A = _end_position(line, spec.start) if A is None else np.asarray(A, float)
    B = _end_position(line, spec.end) if B is None else np.asarray(B, float)
    w = net_weight(system, spec)
    if not w > 0.0:
        raise ValueError("catenary: the line has no net weight")
    law = spec.law
    bed = spec.terms.get("seabed")
    if bed is not None and not bed["stiffness"] > 0.0:
        bed = None  # a seabed without stiffness holds nothing up
    depth = system.env_data.depth
    sink = w / (bed["stiffness"] * spec.diameter) if bed else 0.0
    EA = scale * law.reference_stiffness
    for _ in range(1 if len(law.coefficients) == 1 else 4):
        cat = catenary.between(A, B, spec.length, w, EA, -depth if bed else None, sink)
        T = float(np.mean(cat.catenary.tension(np.linspace(0.0, spec.length, 17))))
        EA = T / _strain_of(law, T / scale)
    return cat


def _strain_of(law, T: float) -> float:
    """ε > 0 with T(ε) = T [N] of the elastic law (increasing on [0, 0.1] for scene laws)."""
    if len(law.coefficients) == 1:
        return T / law.reference_stiffness
    lo, hi = 0.0, T / law.reference_stiffness
    while law.elastic(hi) < T and hi < 1.0:
        hi *= 2.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if law.elastic(mid) < T else (lo, mid)
    return 0.5 * (lo + hi)


def _fallback_shape(system, spec, A, B, s):
    """A straight line if taut, else a slack shape of length L, stretched by a small strain
    so that Newton starts with T > 0 everywhere (a definite Jacobian)."""
    L = spec.length
    span = B - A
    if np.linalg.norm(span) >= L:
        return A + np.outer(s / L, span), np.tile(span / L, (len(s), 1))
    w = spec.gamma0 * system.env_data.g
    eps_g = min(max(1e-4, w * L / spec.law.reference_stiffness), 0.01)
    r, q = _shape(
        A, B, L * (1.0 + eps_g), s * (1.0 + eps_g), system.env_data.depth, "seabed" in spec.terms
    )
    return r, q * (1.0 + eps_g)


def _end_position(line, which_spec) -> np.ndarray:
    """Current position of an end: its constant (bodies and motions update it) or the spec."""
    end = line.ends[0 if which_spec is line.spec.start else 1]
    value = getattr(getattr(end, "position", None), "value", None)
    if value is not None and np.shape(value) == (3,):
        return np.array(value, dtype=float)
    return np.asarray(which_spec.position, float)


def _shape(A, B, L, s, depth, seabed):
    span = B - A
    h = np.linalg.norm(span)
    if h < 1e-12:
        raise NumericalFailure("static guess: the line's ends coincide")
    on_bed = seabed and abs(A[2] + depth) < 1e-6 * max(depth, 1.0)
    horiz = np.array([span[0], span[1], 0.0])
    hl = np.linalg.norm(horiz)
    if on_bed and hl > 0 and L > h:
        e = horiz / hl
        dz = span[2]
        lb = (L**2 - hl**2 - dz**2) / (2.0 * (L - hl))  # length lying on the seabed
        lb = min(max(lb, 0.0), hl)
        up = B - (A + lb * e)
        lu = L - lb
        r = np.where(
            (s < lb)[:, None], A + np.outer(s, e), A + lb * e + np.outer((s - lb) / lu, up)
        )
        q = np.where((s < lb)[:, None], e, up / lu)
        return r, q
    # parabolic sag downwards in the vertical plane through the ends, arc length ≈ L
    u = span / h
    down = np.array([0.0, 0.0, -1.0]) - u * (-u[2])
    nd = np.linalg.norm(down)
    down = down / nd if nd > 1e-9 else np.array([1.0, 0.0, 0.0])
    sag = np.sqrt(max(3.0 * h * (L - h) / 8.0, 0.0))
    xi = s / L
    r = A + np.outer(xi, span) + np.outer(4.0 * sag * xi * (1.0 - xi), down)
    q = np.outer(np.ones_like(xi), span / L) + np.outer(4.0 * sag * (1.0 - 2.0 * xi) / L, down)
    return r, q


def static_end_tension(system, k: int, which: int, x: np.ndarray) -> np.ndarray:
    """Tension vector [N] along increasing s at an end of line k in a static state ``x``:
    the static numerical flux T̂ with T̂ n = T q/|q| n + η (r_b − r) (the end's reaction).

    Its horizontal part and z component are what the closed-form catenary gives at that
    end.  The flux converges faster than the trace T q/|q| alone: for a stiff line
    (EA/T ≫ 1) the trace's strain carries the shape error of q times EA.
    """
    line = system.lines[k]
    val = system.end_values(k, which, x)
    r, q = val[0:3], val[6:9]
    stretch = float(np.linalg.norm(q))
    tv = float(line.spec.law.tension_np(stretch - 1.0)) / stretch * q
    eta = line.spec.law.reference_stiffness * (system.degree + 1) ** 2 / line.h
    rb = np.asarray(line.ends[which].position.value, float)
    n = -1.0 if which == 0 else 1.0
    return (tv * n + eta * (rb - r)) * n


DIRECT_MAX_IT = 15
"""Newton iterations allowed to each of stage 1's two solves (κ = 1, then κ = 0) before
the stiffness continuation."""
SOFT_STRAIN = 0.01
"""Largest catenary strain of a line at the start of the stiffness continuation [-]."""


class StaticSolver:
    """Newton solve of the static residual from the lines' elastic catenaries.

    Three stages, each tried when the one before it fails:

    1. Newton from :func:`catenary_guess` (or from ``x0``) with the smooth law (κ = 1, see
       stage 2), then with the true law (κ = 0) from that solution, each solve allowed
       :data:`DIRECT_MAX_IT` iterations.  An equilibrium in tension is the same for both
       laws, so the second solve is one or two iterations; the first has no zero-stiffness
       mechanism where an iterate dips into compression (a slack grounded line near its
       touchdown, where H is small).  A line that resolves its catenary converges here in a
       few iterations.
    2. Stiffness continuation: every law scaled down so that the line's catenary strain is
       :data:`SOFT_STRAIN`, with the compression stiffness κ = 1 (T = C_1 ε also for ε < 0:
       a smooth law); the scale is raised tenfold per step (halving the step after a failed
       solve) to 1, then κ is set to 0.  A stiff line (EA/T ≫ 1) on a coarse mesh has
       shape errors larger than its strain, so that Newton's quadratic range, a tangent
       rotation of about (2 T/EA)^½, is smaller than the step from the interpolated
       catenary to the discrete solution; a soft line widens it.
    3. Pseudo-transient continuation: each step solves F(x) − β (r − r_k) = 0 from the
       previous iterate r_k, with the regularisation β [N/m²] lowered tenfold after every
       converged step and raised after a failed one; the last solve has β = 0.

    Every stage ends with the true static residual (full stiffness, κ = 0, β = 0).  The
    line search is ``l2`` (a secant minimisation of ‖F‖² along the Newton step): on slack
    grounded lines, whose touchdown bend radius H/w is below the element length, it needs
    a fraction of the iterations of backtracking (``bt``), e.g. 278 against 2308 at
    L/chord = 1.38 on 24 elements (``tests/verification/test_catenary.py``).  PETSc options
    of the SNES take the prefix ``static_`` (``-static_snes_monitor``).

    Attributes:
        iterations: Newton iterations of all stages, failed solves included.
        stiffness_steps: converged solves of stage 2.  continuation_steps: of stage 3.
    """

    def __init__(self, system, prefix: str = "static_"):
        from dolfinx import fem

        self.system = system
        du = ufl.TrialFunction(system.V)
        self.ptc = compat.constant(system.mesh, 0.0)
        self.r_prev = fem.Function(system.V)
        F = static_residual(system, self.ptc, self.r_prev)
        self.F = compat.compile_form(F)
        self.J = compat.compile_form(ufl.derivative(F, system.u, du))
        self.A = compat.create_matrix(self.J)
        self.b = compat.create_vector(self.F)
        snes = PETSc.SNES().create(PETSc.COMM_SELF)
        snes.setOptionsPrefix(prefix)
        opts = PETSc.Options(prefix)
        # the residual's round-off floor scales with the stiffest line's penalty η
        kmax = max(ln.spec.law.reference_stiffness for ln in system.lines)
        atol = 1e-12 * kmax * (system.degree + 1) ** 2
        defaults = {
            "snes_linesearch_type": "l2",
            "snes_max_it": 40,
            "ksp_type": "preonly",
            "pc_type": "lu",
            "snes_rtol": 1e-10,
            "snes_atol": atol,
            "snes_stol": 0.0,
        }
        ins = []
        for k, v in defaults.items():
            if not opts.hasName(k):
                opts.setValue(k, v)
                ins.append(k)
        snes.setFunction(self._f, system.new_vector())
        snes.setJacobian(self._j, self.A)
        snes.setFromOptions()
        for k in ins:
            opts.delValue(k)
        self.snes = snes
        self.iterations = 0
        self.stiffness_steps = 0
        self.continuation_steps = 0
        self.max_it = snes.getTolerances()[3]
        lines = [ln.spec for ln in system.lines]
        g = system.env_data.g
        self.beta0 = max(sp.gamma0 * g + sp.law.reference_stiffness / sp.length**2 for sp in lines)

    def _f(self, snes, X, F):
        self.system.u.x.array[:] = X.getArray(readonly=True)
        compat.assemble_vector(self.b, self.F)
        F.getArray()[:] = self.b.getArray()

    def _j(self, snes, X, J, P):
        self.system.u.x.array[:] = X.getArray(readonly=True)
        compat.assemble_matrix(P, self.J)

    def _solve(self, x: np.ndarray, max_it: int | None = None) -> bool:
        X = self.system.new_vector()
        X.getArray()[:] = x
        self.snes.setTolerances(max_it=self.max_it if max_it is None else max_it)
        with compat.petsc_callbacks():
            self.snes.solve(None, X)
        self.iterations += self.snes.getIterationNumber()
        ok = self.snes.getConvergedReason() > 0 and np.all(np.isfinite(X.getArray()))
        if ok:
            x[:] = X.getArray()
        return ok

    def solve(
        self, x0: np.ndarray | None = None, t: float = 0.0, max_steps: int = 200
    ) -> np.ndarray:
        """Static equilibrium at time t from ``x0`` (default :func:`catenary_guess`).

        Raises:
            NumericalFailure: when no stage converges.
        """
        s = self.system
        s.update_time(t)
        s.udot.x.array[:] = 0.0
        for line in s.lines:
            line.kappa.value = 0.0
        self.ptc.value = 0.0
        x = catenary_guess(s) if x0 is None else np.array(x0, dtype=float)
        x.reshape(-1, 9)[:, 3:6] = 0.0
        guess = x.copy()
        if not self._direct(x):
            x = self._stiffness_continuation()
            if x is None:
                x = self._pseudo_transient(guess, max_steps)
        x.reshape(-1, 9)[:, 3:6] = 0.0
        return x

    def _direct(self, x: np.ndarray) -> bool:
        """Stage 1 (see the class): Newton with the smooth law (κ = 1), then with the true
        law (κ = 0) from its solution; ``x`` holds the result when both converge."""
        trial = x.copy()
        budget = min(self.max_it, DIRECT_MAX_IT)
        try:
            for line in self.system.lines:
                line.kappa.value = 1.0
            if not self._solve(trial, budget):
                return False
        finally:
            for line in self.system.lines:
                line.kappa.value = 0.0
        if not self._solve(trial, budget):
            return False
        x[:] = trial
        return True

    def _soft_scales(self) -> np.ndarray:
        """Per line, the stiffness factor that gives its catenary the strain SOFT_STRAIN
        (1: already that soft, or no catenary)."""
        out = np.ones(len(self.system.lines))
        for k, line in enumerate(self.system.lines):
            try:
                cat = catenary_of(self.system, line)
            except ValueError:
                continue
            tmax = float(np.max(cat.catenary.tension([0.0, line.spec.length])))
            out[k] = min(1.0, tmax / (SOFT_STRAIN * line.spec.law.reference_stiffness))
        return out

    def _stiffness_continuation(self, max_fail: int = 6) -> np.ndarray | None:
        """Stage 2 (see the class): the state, or None when a step fails ``max_fail`` times."""
        s = self.system
        consts = [[float(c.value) for c in ln.law_constants] for ln in s.lines]
        s0 = self._soft_scales()
        log_s0 = np.log10(s0)
        x = catenary_guess(s, scales=s0)
        done, step, fails = 0.0, 1.0, 0  # progress θ ∈ [0, 1]: scale = s0^(1 − θ)
        try:
            for line in s.lines:
                line.kappa.value = 1.0
            while True:
                theta = 1.0 if done >= 1.0 else min(done + step / max(-log_s0.min(), 1.0), 1.0)
                for ln, c0, ls in zip(s.lines, consts, log_s0, strict=True):
                    for c, v in zip(ln.law_constants[: len(ln.spec.law.coefficients)], c0):
                        c.value = v * 10.0 ** (ls * (1.0 - theta))
                trial = x.copy()
                if self._solve(trial):
                    x, done, fails = trial, theta, 0
                    self.stiffness_steps += 1
                    if done >= 1.0:
                        break
                else:
                    fails += 1
                    step *= 0.5
                    if fails > max_fail:
                        return None
            for line in s.lines:
                line.kappa.value = 0.0
            return x if self._solve(x) else None
        finally:
            for ln, c0 in zip(s.lines, consts, strict=True):
                for c, v in zip(ln.law_constants, c0):
                    c.value = v
            for line in s.lines:
                line.kappa.value = 0.0

    def _pseudo_transient(self, x: np.ndarray, max_steps: int) -> np.ndarray:
        """Stage 3 (see the class) from ``x``."""
        beta = self.beta0
        for _ in range(max_steps):
            self.ptc.value = beta
            self.r_prev.x.array[:] = x
            trial = x.copy()
            if self._solve(trial):
                x = trial
                self.continuation_steps += 1
                beta *= 0.1
                if beta < 1e-6 * self.beta0:
                    self.ptc.value = 0.0
                    trial = x.copy()
                    if self._solve(trial):
                        self.ptc.value = 0.0
                        return trial
                    beta = 1e-3 * self.beta0
            else:
                beta *= 10.0
        self.ptc.value = 0.0
        raise NumericalFailure(
            "static solve: no convergence after pseudo-transient continuation "
            f"({max_steps} steps); check that the line can span its ends"
        )
