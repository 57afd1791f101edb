"""Keeping an implicit Jacobian (and its LU factors) across steps (``time.jacobian_lag``).

:class:`KeptJacobian` is a base of :class:`fem_mooring.timestepping.Integrator`: the TS's
IJacobian callback, which builds the coupled Jacobian or keeps the last one, and the
reasons it builds one (docs/performance.md, "Rosenbrock-W with a kept Jacobian").
It uses the integrator's ``system``, ``jacobian_lag``, ``recombine``, ``step_count``,
``slack_refresh`` and its counters.
"""

from __future__ import annotations

import numpy as np
from petsc4py import PETSc


class KeptJacobian:
    """The IJacobian callback of an :class:`~fem_mooring.timestepping.Integrator` that keeps
    a Jacobian while it is fresh (a base class)."""

    def _init_jacobian(self, lag: int, recombine: bool, slack_refresh: bool) -> None:
        """The kept Jacobian's settings and counters (none built yet)."""
        #: Steps a Jacobian is kept for (implicit types); 1 builds a fresh one per step.
        self.jacobian_lag = int(lag)
        self.jacobian_builds = 0
        self.jacobian_reuses = 0
        #: kept Jacobians recombined for a new shift (:meth:`_ijacobian`)
        self.jacobian_reshifts = 0
        self.recombine = bool(recombine)
        #: Jacobians built, by the reason of :meth:`_rebuild_reason`
        self.jacobian_reasons: dict[str, int] = {}
        self._jac_step: int | None = None
        self._jac_shift = 0.0
        self._jac_slack = None
        #: a kept Jacobian is rebuilt when a cable node crossed between slack and taut
        self.slack_refresh = bool(slack_refresh)

    def _ijacobian(self, ts, t, X, Xdot, a, J, P):
        """Assemble the Jacobian, or keep the last one (and its LU factors) when it is fresh.

        The last Jacobian is kept while it is younger than ``jacobian_lag`` steps, no
        cable node has crossed between slack and taut since (:meth:`_slack_pattern`: the
        law's kink, where the tangent stiffness jumps) and Newton is in its first two
        iterations of the step; a slow Newton solve (iteration ≥ 2) gets a fresh one.
        A kept Jacobian asked for another shift ``a`` (a changed step) is recombined,
        J = ∂F/∂u + a ∂F/∂u_t from its two parts at the state it was built for
        (``system.reshift``; the LU is refactored, nothing assembled), where the system
        keeps the parts; otherwise it is rebuilt (reason ``"shift"``). For BDF the
        residual alone decides the solution (a kept Jacobian only changes how fast Newton
        converges); a
        Rosenbrock-W type (``rosw``, a W-method: its order holds with an approximate
        Jacobian) takes the matrix into its stages, so the answer changes within the
        scheme's error (docs/performance.md measures it).
        """
        it = ts.getSNES().getIterationNumber()
        x = X.getArray(readonly=True)
        slack = self._slack_pattern(x) if self.jacobian_lag > 1 else None
        reason = self._rebuild_reason(a, it, slack)
        if reason is None:
            self.jacobian_reuses += 1
            return
        if reason == "shift" and self.recombine and self.system.reshift(a, P):
            if J != P:
                J.assemble()
            self._jac_shift = a
            self.jacobian_reshifts += 1
            return
        self.jacobian_reasons[reason] = self.jacobian_reasons.get(reason, 0) + 1
        self.system.ijacobian(t, x, Xdot.getArray(readonly=True), a, P)
        if J != P:
            J.assemble()
        self._jac_step, self._jac_shift, self._jac_slack = self.step_count, a, slack
        self.jacobian_builds += 1

    def _rebuild_reason(self, a: float, it: int, slack) -> str | None:
        """Why the Jacobian is built now (the first that holds), or None to keep it:
        ``"every"`` (no lag), ``"first"``, ``"age"`` (the lag), ``"newton"`` (a slow
        Newton iteration), ``"slack"`` (a node crossed between slack and taut),
        ``"shift"`` (only the step changed: recombined where the parts are kept)."""
        if self.jacobian_lag <= 1:
            return "every"
        if self._jac_step is None:
            return "first"
        if self.step_count - self._jac_step >= self.jacobian_lag:
            return "age"
        if it >= 2:
            return "newton"
        if self._jac_slack is not None and not np.array_equal(slack, self._jac_slack):
            return "slack"
        if abs(a - self._jac_shift) > 1e-12 * abs(a):
            return "shift"
        return None

    def _slack_pattern(self, x: np.ndarray) -> np.ndarray | None:
        """Which cable nodes are slack (|q| ≤ 1) in the state ``x``: a kept Jacobian is
        rebuilt when a node crossed between slack and taut since it was built (the law's
        kink; None: not a cable state)."""
        if not self.slack_refresh:
            return None
        nc = getattr(self.system, "cable_size", self.system.size)
        q = np.asarray(x[:nc]).reshape(-1, 9)[:, 6:9]
        return np.einsum("ij,ij->i", q, q) <= 1.0

    def newton_stats(self) -> dict | None:
        """Implicit types: the Newton iterations, the failed Newton solves and rejected
        steps (each one a step PETSc retried or the end of the run) and the Jacobians
        built (with the reasons, :meth:`_rebuild_reason`), recombined for a new shift and
        kept, over the integrator's life, and the entries of the Jacobian's matrix and of
        its LU factors; None for explicit types."""
        if self.explicit:
            return None
        ts = self.ts
        return {
            "iterations": int(ts.getSNESIterations()),
            "failures": int(ts.getSNESFailures()),
            "rejections": int(ts.getStepRejections()),
            "jacobians": self.jacobian_builds,
            "jacobian_reuses": self.jacobian_reuses,
            "jacobian_reshifts": self.jacobian_reshifts,
            "jacobian_reasons": dict(self.jacobian_reasons),
            **self._matrix_entries(),
        }

    def _matrix_entries(self) -> dict:
        """The entries the implicit Jacobian's matrix stores and its LU factors hold
        (where PETSc's own LU factored it; docs/scenes.md ``time.jacobian_sparsity``)."""
        out = {}
        J = getattr(self, "J", None)
        if J is not None:
            out["jacobian_entries"] = int(J.getInfo()["nz_used"])
        try:
            F = self.ts.getSNES().getKSP().getPC().getFactorMatrix()
            out["lu_factor_entries"] = int(F.getInfo()["nz_used"])
        except PETSc.Error:  # not factored (yet), or not an LU
            pass
        return out
