"""What a cable system reports about a state: end forces and tensions, nodal values,
strains, the stable step and the local forces' eigenvalues.

:class:`CableQueries` is the base of :class:`fem_mooring.system.CableSystem`, which holds
the forms and the layout these methods read (``lines``, ``line_nodes``, ``u``, ``udot``,
``V``, the backends); nothing here assembles a form.
"""

from __future__ import annotations

import math

import numpy as np
from petsc4py import PETSc

from .terms import rate_ramp

_ZERO3 = [0.0, 0.0, 0.0]


class CableQueries:
    """Read-outs of a :class:`fem_mooring.system.CableSystem` (its base class)."""

    def end_force(self, k: int, which: int, x: np.ndarray | None = None) -> np.ndarray:
        """Force [N] the line k exerts *on what holds* its end (minus the numerical flux).

        The momentum flux at a motion end is T q/|q| n − λ γ0 (v − v_b) (``ends.Motion``);
        it is the force on the line, so the holder (a body) receives its negative and
        momentum is conserved across the joint.  The strain rate uses the q_t of the last
        right-hand side evaluation.  Called once per stage per attachment: scalar code.
        """
        line = self.lines[k]
        nodes = self.line_nodes[k][0 if which == 0 else -1]
        w = line.end_weights[which]
        val = w @ self.nodal(x)[nodes]
        xi = self.end_damping(k, which)
        qd = w @ self.udot.x.array.reshape(-1, 9)[nodes, 6:9] if xi else None
        return self.trace_force(k, which, val, qd, xi)

    def trace_force(self, k: int, which: int, val, qd=None, xi=None, vb=None) -> np.ndarray:
        """:meth:`end_force` from the end trace ``val`` = (r, v, q) and q_t there [N];
        ``xi``: the end's tension damping (:meth:`end_damping`, computed when None); ``vb``:
        the end velocity [m/s] (default the end's own)
        (:meth:`fem_mooring.laws.ConstitutiveLaw.trace_force`)."""
        line = self.lines[k]
        law = line.spec.law
        if xi is None:
            xi = self.end_damping(k, which)
        if self.slack_ramp and qd is not None:
            xi = xi * self._ramp(val[6:9])
        out = np.empty(3)
        law.trace_force(  # scalar code: Python floats are its fastest input
            np.asarray(val, float).tolist(),
            _ZERO3 if qd is None else np.asarray(qd, float).tolist(),
            float(xi) if qd is not None else 0.0,
            -1.0 if which == 0 else 1.0,
            line.spec.gamma0,
            (line.ends[which].velocity.value if vb is None else np.asarray(vb, float)).tolist(),
            out,
        )
        return out

    def end_damping(self, k: int, which: int) -> float:
        """Damping [N s] of the tension in the end element of line k: ξ, plus ν γ0 of the
        shock capturing."""
        line = self.lines[k]
        xi = line.spec.law.damping
        if self.shock is not None:
            xi += self.shock.end_viscosity(k, which) * line.spec.gamma0
        return xi

    # ----------------------------------------------------------- diagnostics ---------
    def nodal(self, x: np.ndarray | None = None) -> np.ndarray:
        """State as (n_nodes, 9) array (a view of ``x`` or of the current field)."""
        return (self.u.x.array if x is None else x).reshape(-1, 9)

    def line_values(self, k: int, x: np.ndarray | None = None) -> np.ndarray:
        """Nodal values of line k, shape (N, P + 1, 9), ordered by s."""
        return self.nodal(x)[self.line_nodes[k]]

    def end_values(self, k: int, which: int, x: np.ndarray | None = None) -> np.ndarray:
        """Trace of (r, v, q) at s = 0 (which=0) or s = L (which=1) of line k."""
        cell = self.nodal(x)[self.line_nodes[k][0 if which == 0 else -1]]  # the end element
        return self.lines[k].end_weights[which] @ cell

    def strain(self, k: int, x: np.ndarray | None = None) -> np.ndarray:
        """Nodal strain of line k, shape (N, P + 1)."""
        q = self.line_values(k, x)[..., 6:9]
        return np.sqrt(np.add.reduce(q * q, axis=-1)) - 1.0  # np.linalg.norm's own formula

    def end_tension(
        self, k: int, which: int, x: np.ndarray | None = None, val: np.ndarray | None = None
    ) -> float:
        """Tension magnitude T [N] at an end of line k (rate term from the last RHS).

        With shock capturing it includes the artificial damping ν γ0 ε̇ of the end element:
        the tension of the flux, which the end holder feels.  ``val``: the end trace
        (:meth:`end_values`), when the caller has it.
        """
        if val is None:
            val = self.end_values(k, which, x)
        q = val[6:9]
        nq = math.sqrt(q @ q)  # = np.linalg.norm(q), bit for bit
        eps = nq - 1.0
        law = self.lines[k].spec.law
        epsdot = 0.0
        xi = self.end_damping(k, which)
        if xi:
            cell = self.line_nodes[k][0 if which == 0 else -1]  # the end element's nodes
            qd = self.lines[k].end_weights[which] @ self.udot.x.array.reshape(-1, 9)[cell, 6:9]
            epsdot = float(q @ qd / nq)
        if eps <= 0.0:
            return 0.0
        if self.slack_ramp:
            xi = xi * self._ramp(q)
        return float(max(law.elastic(eps) + xi * epsdot, 0.0))

    def _ramp(self, q) -> float:
        """:func:`fem_mooring.terms.rate_ramp` at the strain of ``q`` (1 where slack: the
        rule gives T = 0 there anyway)."""
        eps = math.sqrt(float(q[0]) ** 2 + float(q[1]) ** 2 + float(q[2]) ** 2) - 1.0
        return rate_ramp(eps, self.slack_ramp) if eps > 0.0 else 1.0

    def tension_at(self, k: int, s: float, x: np.ndarray | None = None) -> float:
        """Elastic tension [N] at unstretched coordinate s of line k."""
        line, lm = self.lines[k], self.line_meshes[k]
        e = min(int(s / line.h), lm.elements - 1)
        xi = s / line.h - e
        q = _lagrange(line.ref_nodes, xi) @ self.line_values(k, x)[e][:, 6:9]
        return float(line.spec.law.tension_np(np.linalg.norm(q) - 1.0))

    def stable_dt(self, cfl: float, x: np.ndarray | None = None) -> float:
        """Largest step with CFL number ``cfl`` over all lines.

        Hyperbolic limit λ Δt (2P + 1)/h ≤ CFL on the current tangent wave speed λ, and, for
        a visco-elastic law, the parabolic limit (ξ/γ0) Δt (2P + 1)²/h² ≤ CFL; with shock
        capturing, the same parabolic limit on the line's largest artificial viscosity ν.
        """
        dt = np.inf
        p2 = 2 * self.degree + 1
        kt = self.diagnostics.maxima(x)[:, 0]
        for k, line in enumerate(self.lines):
            law = line.spec.law
            kmax = max(float(kt[k]), law.reference_stiffness)
            lam = math.sqrt(kmax / line.spec.gamma0)
            dt = min(dt, cfl * line.h / (lam * p2))
            if law.viscous:
                dt = min(dt, cfl * line.h**2 * line.spec.gamma0 / (law.damping * p2**2))
            if self.shock is not None and self.shock.line_max[k] > 0.0:
                dt = min(dt, cfl * line.h**2 / (self.shock.line_max[k] * p2**2))
        return float(dt)

    @property
    def diagnostics(self):
        """The compiled per-step reductions over the nodes
        (:class:`fem_mooring.diagnostics.LineDiagnostics`), built on first use."""
        d = self.__dict__.get("_diagnostics")
        if d is None:
            from .diagnostics import LineDiagnostics

            d = self._diagnostics = LineDiagnostics(self)
        return d

    def source_eigenvalues(self, x: np.ndarray | None = None) -> np.ndarray:
        """Stiffest eigenvalues [1/s] of the distributed forces, linearised at ``x``.

        Per line with the seabed term, the damped spring of a node in contact,
        λ = −σ/2 ± (σ²/4 − ω²)^½ with σ = c_b d/γ0 and ω² = k_b d/γ0; with friction, the
        rate −μ k_b d p/(v_μ γ0) at the current largest penetration p; with drag, the rate
        −ρ d max(C_Dn, π C_Dt)(|v| + |u_f|)/γ0 with |u_f| the fluid's speed bound
        (:attr:`fem_mooring.fluid.Fluid.speed_bound`, waves included).  The mass is γ0
        alone (added mass only slows these modes).  An explicit step needs Δt λ inside the
        scheme's stability region (:func:`fem_mooring.stability.stable_step`).
        """
        eig: list[complex] = []
        if self.__dict__.get("_flow_bound") is None:  # the fluid is fixed: once
            self._flow_bound = self.fluid.speed_bound  # current, oscillating flow and waves
        flow = self._flow_bound
        maxima = self.diagnostics.maxima(x)
        for k, (pair, fric, drag) in enumerate(self._source_constants()):
            if pair is not None:
                eig += pair
                eig.append(-fric * max(float(maxima[k, 2]), 0.0))
            if drag is not None:
                eig.append(-drag * (float(maxima[k, 1]) + flow))
        eig = np.asarray(eig, dtype=complex)
        return eig[np.abs(eig) > 0.0]

    def _source_constants(self) -> list[tuple]:
        """Per line, the state-independent factors of :meth:`source_eigenvalues`: the
        seabed pair (or None), the friction rate per metre of penetration [1/(m s)] and
        the drag rate per m/s of speed [1/m] (or None); computed once."""
        hit = self.__dict__.get("_source_consts")
        if hit is not None:
            return hit
        out = []
        for line in self.lines:
            spec, g0, d = line.spec, line.spec.gamma0, line.spec.diameter
            pair, fric, drag = None, 0.0, None
            bed = spec.terms.get("seabed")
            if bed is not None:
                sig, om2 = bed["damping"] * d / g0, bed["stiffness"] * d / g0
                root = np.sqrt(complex(sig * sig / 4.0 - om2))
                pair = [-sig / 2.0 + root, -sig / 2.0 - root]
                fric = bed["friction"] * bed["stiffness"] * d / (bed["velocity_scale"] * g0)
            p = spec.terms.get("drag")
            if p is not None:
                drag = self.env_data.rho * d * max(p["cdn"], math.pi * p["cdt"]) / g0
            out.append((pair, fric, drag))
        self._source_consts = out
        return out

    def locate_node(self, node: int) -> tuple[int, int]:
        """(line, element) of a node index."""
        for k, nodes in enumerate(self.line_nodes):
            hit = np.argwhere(nodes == node)
            if hit.size:
                return k, int(hit[0, 0])
        return -1, -1

    @property
    def cable_size(self) -> int:
        """Number of cable unknowns (all of them for a cable-only system)."""
        return self.size

    def new_vector(self) -> PETSc.Vec:
        """A PETSc vector of the system's size."""
        return PETSc.Vec().createSeq(self.size, comm=PETSc.COMM_SELF)


def _lagrange(nodes: np.ndarray, x: float) -> np.ndarray:
    """Values at ``x`` of the Lagrange basis on ``nodes``."""
    out = np.ones(len(nodes))
    for j, xj in enumerate(nodes):
        for m, xm in enumerate(nodes):
            if m != j:
                out[j] *= (x - xm) / (xj - xm)
    return out
