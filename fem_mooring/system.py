"""The semi-discrete DG cable system M(u) u_t = R(u) for every line of a scene.

All lines share one mesh and one function space (:mod:`fem_mooring.mesh`), so the residual
is one compiled form and one assembly call.  The unknown of each line is the 9-vector
u = (r, v, q) in DG(P) with nodes at Gauss points (diagonal mass).  See ``docs/theory.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import ufl
from dolfinx import fem
from petsc4py import PETSc

from . import compat
from .backend import make_implicit, make_rhs, resolve
from .ends import Force, Motion
from .errors import NumericalFailure
from .fluid import Fluid
from .line import EndSpec, LineSpec
from .mesh import END, START, build_mesh
from .system_queries import CableQueries, _lagrange
from .terms import AddedMass, CableState, Source, Tension, make_term
from .viscosity import ArtificialViscosity, ViscositySpec


@dataclass
class Environment:
    """Gravity, water and seabed.

    Attributes:
        g: gravitational acceleration [m/s^2].
        rho: water density [kg/m^3].
        depth: water depth [m]; the seabed is at z = −depth.
    """

    g: float = 9.81
    rho: float = 1025.0
    depth: float = 90.0


class _Consts:
    """Attribute bag of ``fem.Constant`` values."""

    def __init__(self, domain, **values):
        for k, v in values.items():
            setattr(self, k, compat.constant(domain, v))


def _vec(u, a):
    return ufl.as_vector([u[a + i] for i in range(3)])


class LineModel:
    """One line in the shared system: constants, terms, ends and its node layout."""

    def __init__(self, spec: LineSpec, index: int, system: CableSystem):
        self.spec, self.index = spec, index
        dom = system.mesh
        self.props = _Consts(dom, gamma0=spec.gamma0, diameter=spec.diameter, density=spec.density)
        law = spec.law
        params = list(law.coefficients) + ([law.damping] if law.viscous else [])
        self.law_constants = [compat.constant(dom, c) for c in params]
        self.kappa = compat.constant(dom, 0.0)
        self.tension = Tension(law, self.law_constants, self.kappa)
        self.added_mass = None
        self.terms = []
        for name, p in spec.terms.items():
            if name == "added_mass":
                self.added_mass = AddedMass(**p)
            else:
                self.terms.append(make_term(name, **p))
        self.ends = [self._make_end(e, dom, system) for e in (spec.start, spec.end)]

    def _make_end(self, e: EndSpec, dom, system):
        if e.kind in ("fixed", "motion"):
            if e.velocity_expr is not None:
                return Motion(e.position_expr(system, self), e.velocity_expr(system, self))
            pos = compat.constant(dom, np.asarray(e.position, float))
            vel = compat.constant(dom, np.zeros(3))
            motion = e.motion
            if e.kind == "fixed":
                motion = None
            return Motion(pos, vel, motion)
        if e.kind in ("force", "free"):
            f = np.zeros(3) if e.force is None else np.asarray(e.force, float)
            return Force(compat.constant(dom, f))
        raise ValueError(f"end kind {e.kind!r}; allowed: fixed, motion, force, free")

    @property
    def needs_strain_rate(self) -> bool:
        return self.tension.needs_strain_rate


class CableSystem(CableQueries):
    """All lines of a scene as one DG system.

    Args:
        lines: the :class:`LineSpec` of every line.
        degree: polynomial degree P ≥ 1 (same for all lines).
        env: :class:`Environment`.
        fluid: :class:`fem_mooring.fluid.Fluid` (still water by default).
        quadrature_degree: degree of the rule for the non-mass terms (default 2P + 2:
            P + 2 Gauss points, one more than the nodes, to limit aliasing; with shock
            capturing 2P + 1: the nodes themselves, see below).
        viscosity: shock capturing by artificial viscosity (:mod:`fem_mooring.viscosity`);
            None (the default) leaves it out of the form.  It also makes the default rule
            the nodal one (degree 2P + 1), on which the volume terms of the tension flux
            and the nodal energy balance each other exactly (``docs/stability.md`` §3).
        backend: how the explicit right-hand side is evaluated (:mod:`fem_mooring.backend`):
            ``"dolfinx"`` (DOLFINx's assembler) or ``"compiled"`` (the same FFCx kernels
            in compiled loops); None: :data:`fem_mooring.backend.DEFAULT` where it can
            run, else ``"dolfinx"`` (the reason in ``backend_note``).
    """

    #: the implicit Jacobian's stored entries on the compiled backend (``time.
    #: jacobian_sparsity``): ``"probed"`` or ``"blocks"``
    jacobian_sparsity = "probed"

    def __init__(
        self,
        lines: list[LineSpec],
        *,
        degree: int,
        env: Environment | None = None,
        fluid: Fluid | None = None,
        quadrature_degree: int | None = None,
        viscosity: ViscositySpec | None = None,
        backend: str | None = None,
        slack_ramp: float = 0.0,
    ):
        self.specs = lines
        #: δ of :func:`fem_mooring.terms.rate_ramp` (0: the law's rate term as written)
        self.slack_ramp = float(slack_ramp)
        self.degree = P = int(degree)
        self.env_data = env or Environment()
        self.fluid = fluid or Fluid(density=self.env_data.rho)
        self.mesh, self.ctags, self.ftags, self.line_meshes = build_mesh(
            [ln.length for ln in lines], [ln.elements for ln in lines]
        )
        dom = self.mesh
        self.V = compat.dg_vector_space(dom, P, 9)
        self.u = fem.Function(self.V, name="u")
        self.udot = fem.Function(self.V, name="udot")
        self.t = compat.constant(dom, 0.0)
        e = self.env_data
        self.env = _Consts(dom, g=e.g, rho=e.rho, seabed_z=-e.depth, load_factor=1.0)
        self.qdeg = quadrature_degree or (2 * P + 2 if viscosity is None else 2 * P + 1)
        self.lines = [LineModel(s, k, self) for k, s in enumerate(lines)]
        self.shock = None if viscosity is None else ArtificialViscosity(self, viscosity)
        if self.shock is not None:  # element-wise artificial Kelvin–Voigt damping ν γ0
            for line in self.lines:
                line.tension.extra_damping = self.shock.nu * line.props.gamma0
        for line in self.lines:
            line.tension.ramp = self.slack_ramp or None
        self._build_forms()
        self._build_layout()
        self._check_assembly()
        if self.shock is not None:
            self.shock.setup()
        #: why the default backend was not used (None: it was, or one was asked for)
        self.backend_note: str | None = None
        self._backend_required = backend is not None
        self.rhs_backend = make_rhs(resolve(backend), self, required=backend is not None)
        self.backend = self.rhs_backend.name
        self._implicit_backend = None

    # ---------------------------------------------------------------- forms ----------
    def state(self, line: LineModel, u, udot) -> CableState:
        """UFL state of one line from the fields ``u`` and ``udot``."""
        x = ufl.SpatialCoordinate(self.mesh)
        return CableState(
            r=_vec(u, 0),
            v=_vec(u, 3),
            q=_vec(u, 6),
            qdot=_vec(udot, 6),
            t=self.t,
            s=x[0] - self.line_meshes[line.index].offset,
            props=line.props,
            env=self.env,
            fluid=self.fluid,
        )

    def _measures(self):
        md = {"quadrature_degree": self.qdeg}
        dx = ufl.Measure("dx", domain=self.mesh, subdomain_data=self.ctags, metadata=md)
        dxm = ufl.Measure(
            "dx",
            domain=self.mesh,
            subdomain_data=self.ctags,
            metadata={"quadrature_degree": 2 * self.degree + 1},
        )
        dS = ufl.Measure("dS", domain=self.mesh, subdomain_data=self.ftags, metadata=md)
        ds = ufl.Measure("ds", domain=self.mesh, subdomain_data=self.ftags, metadata=md)
        return dx, dxm, dS, ds

    def _polynomial_measure(self):
        """The cell measure for integrands that are products of two DG(P) fields (degree 2P).

        Both rules integrate them exactly when the volume rule has degree ≥ 2P, so they take
        the volume rule and the form keeps one rule per cell; below that, the nodal rule.
        """
        dx, dxm, _, _ = self._measures()
        return dx if self.qdeg >= 2 * self.degree else dxm

    def line_residual(self, line: LineModel, u, udot, phi):
        """Residual pieces (R_r, R_q, R_v) of one line (paper Eqs. 1–2 in DG form)."""
        dx, _, dS, ds = self._measures()
        k = line.index
        st = self.state(line, u, udot)
        pr, pv, pq = _vec(phi, 0), _vec(phi, 3), _vec(phi, 6)
        n = compat.facet_normal(self.mesh)[0]
        npl = n("+")
        g0 = line.props.gamma0
        Tvec = line.tension.flux(st)
        lam = line.tension.wave_speed(st)
        lam_f = ufl.max_value(lam("+"), lam("-"))
        v, q = st.v, st.q

        R_r = ufl.inner(v, pr) * self._polynomial_measure()(k)

        Fq = -ufl.avg(v) * npl + 0.5 * lam_f * (q("+") - q("-"))
        R_q = -ufl.inner(v, pq.dx(0)) * dx(k) - ufl.inner(Fq, pq("+") - pq("-")) * dS(k)

        Fv = -ufl.avg(Tvec) * npl + 0.5 * lam_f * g0 * (v("+") - v("-"))
        R_v = -ufl.inner(Tvec, pv.dx(0)) * dx(k) - ufl.inner(Fv, pv("+") - pv("-")) * dS(k)

        for end, tag in zip(line.ends, (START + k, END + k), strict=True):
            R_q += ufl.inner(end.q_flux(st, n, lam, Tvec), pq) * ds(tag)
            R_v += ufl.inner(end.momentum_flux(st, n, lam, Tvec), pv) * ds(tag)
        for term in line.terms:
            R_v += term.residual(st, pv, dx(k))
        if line.spec.source is not None:
            R_v += Source(line.spec.source(self, line)).residual(st, pv, dx(k))
        return R_r, R_q, R_v

    def line_mass(self, line: LineModel, u, udot, phi):
        """Mass form Σ ∫ (r_t·φ_r + (γ0 v_t + m_a (I − t tᵀ) v_t)·φ_v + q_t·φ_q) (Gauss rule).

        The added-mass part (not polynomial: t = q/|q|) is integrated by the nodal rule, which
        the explicit right-hand side inverts node by node; the rest is exact on either rule.
        """
        _, dxm, _, _ = self._measures()
        k = line.index
        st = self.state(line, u, udot)
        rt, vt, qt = _vec(udot, 0), _vec(udot, 3), _vec(udot, 6)
        pr, pv, pq = _vec(phi, 0), _vec(phi, 3), _vec(phi, 6)
        inertia = line.props.gamma0 * vt
        m = (ufl.inner(rt, pr) + ufl.inner(inertia, pv) + ufl.inner(qt, pq)) * (
            self._polynomial_measure()(k)
        )
        if line.added_mass is not None:
            m += ufl.inner(line.added_mass.inertia(st, vt), pv) * dxm(k)
        return m

    def _build_forms(self):
        phi = ufl.TestFunction(self.V)
        du = ufl.TrialFunction(self.V)
        R_r = R_q = R_v = M = None
        for line in self.lines:
            rr, rq, rv = self.line_residual(line, self.u, self.udot, phi)
            m = self.line_mass(line, self.u, self.udot, phi)
            R_r = rr if R_r is None else R_r + rr
            R_q = rq if R_q is None else R_q + rq
            R_v = rv if R_v is None else R_v + rv
            M = m if M is None else M + m
        self.viscous = any(ln.needs_strain_rate for ln in self.lines)
        self.ufl_residual = R_r + R_q + R_v
        if self.viscous:
            self.form_q = compat.compile_form(R_q)
            self.form_rv = compat.compile_form(R_r + R_v)
            #: (compiled, UFL) forms of the explicit residual, in evaluation order
            self.explicit_forms = [(self.form_q, R_q), (self.form_rv, R_r + R_v)]
        else:
            self.form_all = compat.compile_form(self.ufl_residual)
            self.explicit_forms = [(self.form_all, self.ufl_residual)]
        self.ufl_implicit = M - self.ufl_residual
        self.shift = compat.constant(self.mesh, 1.0)
        self._ufl_jacobian = ufl.derivative(self.ufl_implicit, self.u, du) + self.shift * (
            ufl.derivative(self.ufl_implicit, self.udot, du)
        )
        self._implicit_forms = None
        self.balance: tuple[np.ndarray, ...] | None = None
        ones = ufl.as_vector([1.0] * 9)
        _, dxm, _, _ = self._measures()
        weight_form = compat.compile_form(ufl.inner(ones, phi) * dxm)
        w = compat.assemble_vector(compat.create_vector(weight_form), weight_form)
        self.node_weight = w.getArray().reshape(-1, 9)[:, 0].copy()
        self.b = compat.create_vector(self.form_q if self.viscous else self.form_all)
        self.b2 = compat.create_vector(self.form_q if self.viscous else self.form_all)

    @property
    def ufl_jacobian(self):
        """UFL form of J = ∂F/∂u + a ∂F/∂u_t (a: :attr:`shift`)."""
        return self._ufl_jacobian

    def implicit_forms(self):
        """Compiled (F, J) of the implicit form F(t, u, u_t) = M(u) u_t − R(u) (lazy)."""
        if self._implicit_forms is None:
            F = compat.compile_form(self.ufl_implicit)
            J = compat.compile_form(self._ufl_jacobian)
            self._implicit_forms = (F, J)
        return self._implicit_forms

    # --------------------------------------------------------------- layout ----------
    def _build_layout(self):
        xs = compat.dof_coordinates(self.V)
        P = self.degree
        n_nodes = self.node_weight.size
        self.n_nodes, self.size = n_nodes, 9 * n_nodes
        gam = np.zeros(n_nodes)
        ma = np.zeros(n_nodes)
        self.line_nodes = []
        for line, lm in zip(self.lines, self.line_meshes, strict=True):
            nodes = np.empty((lm.elements, P + 1), dtype=np.int64)
            for i, c in enumerate(lm.cells):
                d = compat.cell_dofs(self.V, c)
                nodes[i] = d[np.argsort(xs[d])]
            self.line_nodes.append(nodes)
            gam[nodes] = line.spec.gamma0
            if line.added_mass is not None:
                p = line.spec.terms["added_mass"]
                ma[nodes] = p["cmn"] * self.env_data.rho * np.pi * line.spec.diameter**2 / 4.0
            # reference coordinates of the nodes (Gauss points) and end-evaluation weights
            h = lm.length / lm.elements
            xi = (xs[nodes[0]] - lm.offset) / h
            line.ref_nodes = xi
            line.end_weights = np.array([_lagrange(xi, 0.0), _lagrange(xi, 1.0)])
            line.h = h
            line.s_nodes = xs[nodes] - lm.offset
        self.node_gamma = gam
        self.node_added_mass = ma
        self.has_added_mass = bool(np.any(ma > 0))
        self._inv_w = 1.0 / self.node_weight

    def _check_assembly(self) -> None:
        """Build-time self-check of the assembly against analytic per-line integrals.

        One small form with the measures of the system's forms (nodal and volume cell rules,
        interior facets, the line ends) is assembled; per line k it must give the nodal mass
        Σ_i ∫ γ0 φ_i = γ0 L_k, the length ∫ 1 = L_k on the volume rule, one partition of unity
        per interior facet (N_k − 1) and, at each end, the trace weights φ_i(0), φ_i(1) of
        the end element (``end_weights``, the weights of the end force).  A DOLFINx that hands
        a kernel the wrong cells fails here, before any time step.

        Raises:
            NumericalFailure: naming the line, the integral, the values and the DOLFINx version.
        """
        dx, dxm, dS, ds = self._measures()
        phi = ufl.TestFunction(self.V)
        form = None
        for line in self.lines:
            k = line.index
            f = line.props.gamma0 * phi[3] * dxm(k) + phi[4] * dx(k) + phi[6]("+") * dS(k)
            f += phi[0] * ds(START + k) + phi[1] * ds(END + k)
            form = f if form is None else form + f
        compiled = compat.compile_form(form)
        b = compat.assemble_vector(compat.create_vector(compiled), compiled)
        B = b.getArray().reshape(-1, 9)
        for line, nodes in zip(self.lines, self.line_nodes, strict=True):
            L, N = line.spec.length, line.spec.elements
            start = np.zeros(nodes.shape)
            end = np.zeros(nodes.shape)
            start[0], end[-1] = line.end_weights
            checks = [
                ("nodal mass ∫ γ0 [kg]", B[nodes, 3].sum(), line.spec.gamma0 * L),
                ("length ∫ 1 on the volume rule [m]", B[nodes, 4].sum(), L),
                ("interior-facet traces [-]", B[nodes, 6].sum(), N - 1.0),
                ("start-end trace weights [-]", B[nodes, 0], start),
                ("end-end trace weights [-]", B[nodes, 1], end),
            ]
            for what, got, want in checks:
                scale = max(np.max(np.abs(want)), 1.0)
                if not np.allclose(got, want, rtol=1e-10, atol=1e-10 * scale):
                    raise NumericalFailure(
                        f"assembly self-check failed on line {line.spec.name!r}: {what} is "
                        f"{np.round(got, 12).tolist()}, expected {np.round(want, 12).tolist()}; "
                        f"DOLFINx {compat.dolfinx.__version__} assembles these forms wrongly"
                        " (a kernel given the wrong cells?), so no result would be valid"
                    )

    # ----------------------------------------------------------------- RHS -----------
    def prepare_step(self, x: np.ndarray) -> None:
        """Before a time step from state ``x``: update the artificial viscosity (if any)."""
        if self.shock is not None:
            self.shock.update(x)

    def update_time(self, t: float) -> None:
        """Set t in the form and in every end's boundary data."""
        self.t.value = t
        for line in self.lines:
            for end in line.ends:
                end.update(t)

    def rhs(self, t: float, x: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Explicit right-hand side u_t = M(u)⁻¹ R(u) into ``out`` (no linear solve), by
        the system's backend (:mod:`fem_mooring.backend`)."""
        self.update_time(t)
        return self.rhs_backend.rhs(x, out)

    # ------------------------------------------------------------ implicit -----------
    @property
    def implicit_backend(self):
        """How F and its Jacobian are evaluated (:func:`fem_mooring.backend.make_implicit`
        on the system's backend), built on first use: only implicit runs compile J."""
        if self._implicit_backend is None:
            b = make_implicit(self.backend, self, required=self._backend_required)
            self._implicit_backend = b
            self.backend = b.name
        return self._implicit_backend

    def ifunction(self, t: float, x: np.ndarray, xdot: np.ndarray, out: np.ndarray) -> None:
        """F(t, u, u_t) = M(u) u_t − R(u) into ``out``."""
        self.update_time(t)
        self.implicit_backend.ifunction(x, xdot, out)
        if self.balance is not None:
            out += self.balance[0] + (self.balance[1] if self.viscous else 0.0)

    def set_balance(self, x: np.ndarray | None, t: float = 0.0) -> None:
        """Make the state ``x`` (at rest, v = 0) an exact equilibrium of the dynamics.

        The static state solves the static residual (:mod:`fem_mooring.statics`), whose
        interior and end penalties the dynamic residual R does not have, and R also damps
        the jumps of q; so R(x_s) is of the size of the discretisation error, not zero, and
        a line started from its statics would move.  This stores R_s = R(x_s) (with
        q_t = 0) and subtracts it in :meth:`rhs` and :meth:`ifunction` from then on: a
        constant force and strain-rate density that vanishes with the discretisation error
        (it keeps the order of accuracy), so that x_s stays at rest to round-off.  Its
        work is part of the energy balance (:func:`fem_mooring.energy.balance_power`).
        ``None`` removes it.
        """
        self.balance = None
        if x is None:
            return
        self.update_time(t)
        self.u.x.array[:] = x
        self.udot.x.array[:] = 0.0
        own = getattr(self.rhs_backend, "static_balance", None)
        bal = own(np.asarray(x, dtype=float)) if own is not None else None
        if bal is not None:  # the backend's own sum: R(x_s) − R_s is zero to the bit
            self.balance = bal
            return
        if self.viscous:
            bq = compat.assemble_vector(self.b, self.form_q).getArray().copy()
            brv = compat.assemble_vector(self.b2, self.form_rv).getArray().copy()
            self.balance = (bq, brv)
        else:
            self.balance = (compat.assemble_vector(self.b, self.form_all).getArray().copy(),)

    def create_jacobian(self) -> PETSc.Mat:
        """A matrix with the sparsity of ∂F/∂u + a ∂F/∂u_t, for :meth:`ijacobian`."""
        return self.implicit_backend.create_matrix()

    def ijacobian(self, t: float, x, xdot, a: float, P: PETSc.Mat) -> None:
        """Assemble ∂F/∂u + a ∂F/∂u_t into ``P`` (a matrix of :meth:`create_jacobian`)."""
        self.update_time(t)
        self.implicit_backend.ijacobian(x, xdot, a, P)

    def reshift(self, a: float, P: PETSc.Mat) -> bool:
        """The last Jacobian for the shift ``a`` from its kept parts (False: not kept)."""
        reshift = getattr(self.implicit_backend, "reshift", None)
        return bool(reshift and reshift(a, P))
