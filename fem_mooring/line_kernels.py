"""The lines' per-step diagnostics, written once (the tension law, the end force, the
maxima and limits of the step control, the powers, end work and energies of the energy
balance, the front indicator, the non-finite check).

Every function here works on floats, on NumPy arrays indexed ``a[i]`` / ``a[i, j]`` and
(the two polynomials) on UFL expressions, in the subset of Python that numba compiles.
The plain callers (:class:`fem_mooring.laws.Law`, :meth:`CableSystem.trace_force
<fem_mooring.system.CableSystem.trace_force>`) call them directly;
:mod:`fem_mooring.diagnostics` runs the loops over all nodes compiled by numba when it is
installed, and as the same plain functions otherwise. All of them live in this one file,
whose time stamp numba's on-disk cache checks.

Layouts (built by :class:`fem_mooring.diagnostics.LineDiagnostics`):

* ``X``: the nodal state, shape (nodes, 9), rows (r, v, q); ``Xd`` its time derivative.
* ``nodes``, ``start``: the nodes of line k are ``nodes[start[k]:start[k + 1]]``.
* ``coef``, ``ncoef``: the law of line k is Σ_i coef[k, i] ε^(i+1), i < ncoef[k] [N];
  ``ncoef[k]`` = 0 for a law that is not a polynomial (the loops then count no tension,
  and :class:`~fem_mooring.diagnostics.LineDiagnostics` adds its NumPy evaluation).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

#: A float, a NumPy array or a UFL expression.
Scalar = Any

KERNELS: list[Callable] = []

#: End kinds of :func:`end_powers`.
FREE, MOTION, FORCE = 0, 1, 2


def kernel(func: Callable) -> Callable:
    """Register ``func`` as a kernel (compiled callers get its compiled form)."""
    KERNELS.append(func)
    return func


@kernel
def polynomial(c, eps: Scalar) -> Scalar:
    """Σ_i c[i] ε^(i+1) (Horner) [N]: the elastic tension of paper Eq. 1."""
    acc = 0.0 * eps
    for i in range(len(c) - 1, -1, -1):
        acc = (acc + c[i]) * eps
    return acc


@kernel
def polynomial_slope(c, eps: Scalar) -> Scalar:
    """d/dε Σ_i c[i] ε^(i+1) = Σ_i (i + 1) c[i] ε^i [N]: the tangent stiffness."""
    acc = 0.0 * eps
    for i in range(len(c), 0, -1):
        acc = acc * eps + i * c[i - 1]
    return acc


@kernel
def polynomial_energy(c, eps: float) -> float:
    """∫_0^ε Σ_i c[i] e^(i+1) de = Σ_i c[i] ε^(i+2)/(i + 2) [N]: the strain energy per
    unit length of the elastic tension (Horner)."""
    acc = 0.0
    for i in range(len(c) - 1, -1, -1):
        acc = (acc + c[i] / (i + 2)) * eps
    return acc * eps


@kernel
def line_energies(X, nodes, start, weight, gamma0, added_mass, coef, ncoef, wg, out) -> None:
    """Per line k into ``out[k]``: the kinetic energy Σ w (½ γ0 |v|² + ½ m_a |v_n|²), the
    strain energy Σ w W(max(ε, 0)) and the gravity energy Σ w w_g r_z [J], with the node
    weights ``weight``, the nodal added mass per length ``added_mass``, v_n the part of v
    normal to q, and ``wg[k]`` the net weight per length of line k [N/m] (0: no gravity)
    (:func:`fem_mooring.energy.line_energy`)."""
    for k in range(len(start) - 1):
        c = coef[k, : ncoef[k]]
        kin, strain, grav = 0.0, 0.0, 0.0
        for j in range(start[k], start[k + 1]):
            m = nodes[j]
            vx, vy, vz = X[m, 3], X[m, 4], X[m, 5]
            qx, qy, qz = X[m, 6], X[m, 7], X[m, 8]
            stretch = math.sqrt(qx * qx + qy * qy + qz * qz)
            e = 0.5 * gamma0[k] * (vx * vx + vy * vy + vz * vz)
            ma = added_mass[m]
            if ma != 0.0:
                s = max(stretch, 1e-300)
                tx, ty, tz = qx / s, qy / s, qz / s
                vt = tx * vx + ty * vy + tz * vz
                nx, ny, nz = vx - vt * tx, vy - vt * ty, vz - vt * tz
                e += 0.5 * ma * (nx * nx + ny * ny + nz * nz)
            w = weight[m]
            kin += w * e
            strain += w * polynomial_energy(c, max(stretch - 1.0, 0.0))
            grav += w * wg[k] * X[m, 2]
        out[k, 0], out[k, 1], out[k, 2] = kin, strain, grav


@kernel
def flux_force(
    val, qd, xi: float, n: float, stretch: float, te: float, k_t: float, gamma0: float, vb, out
) -> None:
    """Force [N] a line exerts on the holder of a motion end, from its trace, into ``out``.

    Minus the momentum flux T q/|q| n − λ γ0 (v − v_b) of the end (``ends.Motion``): ``val``
    the trace (r, v, q), ``qd`` the trace of q_t (read when ``xi`` ≠ 0), ``xi`` the
    tension damping [N s], ``n`` the outward normal (−1 at s = 0, +1 at s = L),
    ``stretch`` |q|, ``te`` the law's elastic tension T_e(ε) there [N] (read when ε > 0),
    ``k_t`` the stiffness of the flux's wave speed λ, max(dT_e/dε, dT_e/dε(0⁺)) [N],
    ``vb`` the end velocity [m/s].
    """
    vx, vy, vz = val[3], val[4], val[5]
    qx, qy, qz = val[6], val[7], val[8]
    T = 0.0
    if stretch > 1.0:
        T = te
        if xi != 0.0:
            T += xi * (qx * qd[0] + qy * qd[1] + qz * qd[2]) / stretch
        T = max(T, 0.0)
    imp = math.sqrt(k_t * gamma0)  # λ γ0
    cc = T / stretch * n
    out[0] = -(cc * qx - imp * (vx - vb[0]))
    out[1] = -(cc * qy - imp * (vy - vb[1]))
    out[2] = -(cc * qz - imp * (vz - vb[2]))


@kernel
def trace_force(val, qd, xi: float, n: float, c, kref: float, gamma0: float, vb, out) -> None:
    """:func:`flux_force` of the polynomial law ``c`` with ``kref`` its stiffness at
    ε = 0⁺ (the floor of the flux's wave speed λ) [N]."""
    qx, qy, qz = val[6], val[7], val[8]
    stretch = math.sqrt(qx * qx + qy * qy + qz * qz)
    eps = stretch - 1.0
    te = polynomial(c, eps) if eps > 0.0 else 0.0
    k_t = max(polynomial_slope(c, max(eps, 0.0)), kref)
    flux_force(val, qd, xi, n, stretch, te, k_t, gamma0, vb, out)


@kernel
def end_trace(X, Xd, cells, weights, e: int, rate: bool, val, qd) -> None:
    """The trace Σ_i weights[e, i] X[cells[e, i]] of end e into ``val`` (9) and, when
    ``rate``, the trace of q_t from ``Xd`` into ``qd`` (3; zeros otherwise)."""
    val[:] = 0.0
    qd[:] = 0.0
    for i in range(cells.shape[1]):
        w, m = weights[e, i], cells[e, i]
        for a in range(9):
            val[a] += w * X[m, a]
        if rate:
            for a in range(3):
                qd[a] += w * Xd[m, 6 + a]


@kernel
def end_tensions(
    X, Xd, cells, weights, end_line, xi, coef, ncoef, ramp: float, work, T, tv
) -> None:
    """Per end e: the tension magnitude ``T[e]`` [N] and vector ``tv[e]`` = T q/|q| [N] of
    the end trace (:meth:`CableQueries.end_tension
    <fem_mooring.system_queries.CableQueries.end_tension>`: T = max(T_e(ε) + ξ r ε̇, 0)
    for ε > 0, else 0, with ε̇ = q·q_t/|q| from ``Xd`` where ``xi[e]`` ≠ 0 and r =
    min(ε/δ, 1) the slack ramp of width ``ramp`` = δ, 1 when δ = 0).  ``cells[e]`` and
    ``weights[e]``: the end element's nodes and trace weights; ``end_line[e]`` its line.
    ``work``: scratch of shape (2, 9).  Ends of a line with ``ncoef`` = 0 are left as they
    are."""
    val, qd = work[0], work[1]
    for e in range(len(end_line)):
        k = end_line[e]
        if ncoef[k] == 0:
            continue
        end_trace(X, Xd, cells, weights, e, xi[e] != 0.0, val, qd)
        qx, qy, qz, dx, dy, dz = val[6], val[7], val[8], qd[0], qd[1], qd[2]
        nq = math.sqrt(qx * qx + qy * qy + qz * qz)
        eps = nq - 1.0
        t = 0.0
        if eps > 0.0:
            damp = xi[e]
            rate = (qx * dx + qy * dy + qz * dz) / nq if damp != 0.0 else 0.0
            if ramp > 0.0:
                damp = damp * min(eps / ramp, 1.0)
            t = max(polynomial(coef[k, : ncoef[k]], eps) + damp * rate, 0.0)
        T[e] = t
        if nq > 0.0:
            tv[e, 0], tv[e, 1], tv[e, 2] = t * qx / nq, t * qy / nq, t * qz / nq
        else:
            tv[e, 0], tv[e, 1], tv[e, 2] = 0.0, 0.0, 0.0


@kernel
def end_forces(
    X, Xd, cells, weights, end_line, normal, xi, coef, ncoef, kref, gamma0, ramp, vb, work, F
) -> None:
    """Per end e: :func:`trace_force` of its trace into ``F[e]`` [N], the force the line
    exerts on what holds a motion end (:meth:`CableQueries.end_force
    <fem_mooring.system_queries.CableQueries.end_force>`): ``vb[e]`` the end velocity,
    q_t from ``Xd`` where ``xi[e]`` ≠ 0 (times the slack ramp min(ε/δ, 1) of width
    ``ramp`` = δ, when δ > 0 and ε > 0).  ``work``: scratch of shape (3, 9).  Ends of a
    line with ``ncoef`` = 0 are left."""
    val, qd, out = work[0], work[1], work[2]
    for e in range(len(end_line)):
        k = end_line[e]
        if ncoef[k] == 0:
            continue
        end_trace(X, Xd, cells, weights, e, xi[e] != 0.0, val, qd)
        damp = xi[e]
        if damp != 0.0 and ramp > 0.0:
            eps = math.sqrt(val[6] * val[6] + val[7] * val[7] + val[8] * val[8]) - 1.0
            if eps > 0.0:
                damp = damp * min(eps / ramp, 1.0)
        trace_force(val, qd, damp, normal[e], coef[k, : ncoef[k]], kref[k], gamma0[k], vb[e], out)
        F[e, 0], F[e, 1], F[e, 2] = out[0], out[1], out[2]


@kernel
def ramped_trace_force(
    val, qd, xi: float, ramp: float, n: float, c, kref: float, gamma0: float, vb, out
) -> None:
    """:func:`trace_force` with the damping ``xi`` times the slack ramp min(ε/δ, 1) of
    width ``ramp`` = δ (when δ > 0 and ε > 0; :meth:`CableQueries.trace_force
    <fem_mooring.system_queries.CableQueries.trace_force>`)."""
    damp = xi
    if damp != 0.0 and ramp > 0.0:
        eps = math.sqrt(val[6] * val[6] + val[7] * val[7] + val[8] * val[8]) - 1.0
        if eps > 0.0:
            damp = damp * min(eps / ramp, 1.0)
    trace_force(val, qd, damp, n, c, kref, gamma0, vb, out)


@kernel
def end_force_sensitivity(
    X, Xd, cells, weights, e: int, n: float, xi: float, c, kref: float, gamma0: float,
    ramp: float, vb, work, f0, dtr, dqt, dvb,
) -> None:  # fmt: skip
    """The force of end e on its holder into ``f0`` (3) [N] and its differences in the
    end trace (r, v, q) into ``dtr`` (3, 9; central in q, forward in v, zero in r), in the
    trace of q_t into ``dqt`` (3, 3; zeros when ``xi`` = 0) and in the end velocity into
    ``dvb`` (3, 3) (:meth:`CoupledJacobian._force_sensitivity
    <fem_mooring.coupling_jacobian.CoupledJacobian._force_sensitivity>`, the same steps:
    1e-6 max(1, |·|) in the trace, 1e-7 max(1, |·|) in q_t and v_b). ``work``: scratch
    (6, 9); ``vb`` is changed during the call and restored."""
    val, qd, vp, qp, out = work[0], work[1], work[2], work[3], work[4]
    rate = xi != 0.0
    end_trace(X, Xd, cells, weights, e, rate, val, qd)
    ramped_trace_force(val, qd, xi, ramp, n, c, kref, gamma0, vb, f0)
    fm = work[5]
    for a in range(9):
        for b in range(3):
            dtr[b, a] = 0.0
    for a in range(3, 9):
        for i in range(9):
            vp[i] = val[i]
        top = val[a] + 1e-6 * max(1.0, abs(val[a]))
        vp[a] = top
        h = top - val[a]
        ramped_trace_force(vp, qd, xi, ramp, n, c, kref, gamma0, vb, out)
        if a < 6:
            for b in range(3):
                fm[b] = f0[b]
            den = h
        else:  # central in q: the tension is stiff in |q|, quadratic in q across the line
            vm = val[a] - h
            vp[a] = vm
            ramped_trace_force(vp, qd, xi, ramp, n, c, kref, gamma0, vb, fm)
            den = top - vm
        for b in range(3):
            dtr[b, a] = (out[b] - fm[b]) / den
    for a in range(3):
        for b in range(3):
            dqt[b, a] = 0.0
        if rate:
            for i in range(3):
                qp[i] = qd[i]
            qp[a] = qd[a] + 1e-7 * max(1.0, abs(qd[a]))
            ramped_trace_force(val, qp, xi, ramp, n, c, kref, gamma0, vb, out)
            for b in range(3):
                dqt[b, a] = (out[b] - f0[b]) / (qp[a] - qd[a])
        va = vb[a]
        vb[a] = va + 1e-7 * max(1.0, abs(va))
        ramped_trace_force(val, qd, xi, ramp, n, c, kref, gamma0, vb, out)
        h = vb[a] - va
        vb[a] = va
        for b in range(3):
            dvb[b, a] = (out[b] - f0[b]) / h


@kernel
def line_maxima(X, nodes, start, coef, ncoef, depth: float, out) -> None:
    """Per line k into ``out[k]``: the largest tangent stiffness dT/dε at max(ε, 0) over
    its nodes (0 when none) [N], the largest speed |v| [m/s] and the largest seabed
    penetration −depth − z [m] (negative: clear of the bed)."""
    for k in range(len(start) - 1):
        c = coef[k, : ncoef[k]]
        kmax, speed, pen = 0.0, 0.0, -math.inf
        for j in range(start[k], start[k + 1]):
            m = nodes[j]
            qx, qy, qz = X[m, 6], X[m, 7], X[m, 8]
            eps = math.sqrt(qx * qx + qy * qy + qz * qz) - 1.0
            kmax = max(kmax, polynomial_slope(c, max(eps, 0.0)))
            vx, vy, vz = X[m, 3], X[m, 4], X[m, 5]
            speed = max(speed, math.sqrt(vx * vx + vy * vy + vz * vz))
            pen = max(pen, -depth - X[m, 2])
        out[k, 0], out[k, 1], out[k, 2] = kmax, speed, pen


@kernel
def limits(maxima, kref, gamma0, h, p2: float, cfl: float, fric, drag, flow: float):
    """(step [s], rate [1/s]) of the step control from the per-line ``maxima`` of
    :func:`line_maxima`: the wave step min_k CFL h_k/(λ_k (2P + 1)), λ_k = (max(k_t,
    k_ref)/γ0)^½ (:meth:`CableSystem.stable_dt <fem_mooring.system.CableSystem.stable_dt>`
    without its state-independent parabolic limit), and the largest negative real
    eigenvalue modulus of the local forces: ``fric[k]`` p (seabed lines, ``fric[k]`` ≥ 0)
    and ``drag[k]`` (|v| + ``flow``) (drag lines, ``drag[k]`` ≥ 0); −1 marks a line without
    the term (:meth:`~fem_mooring.system.CableSystem.source_eigenvalues`)."""
    dt = math.inf
    rate = 0.0
    for k in range(maxima.shape[0]):
        kmax = max(maxima[k, 0], kref[k])
        lam = math.sqrt(kmax / gamma0[k])
        dt = min(dt, cfl * h[k] / (lam * p2))
        if fric[k] >= 0.0:
            rate = max(rate, fric[k] * max(maxima[k, 2], 0.0))
        if drag[k] >= 0.0:
            rate = max(rate, drag[k] * (maxima[k, 1] + flow))
    return dt, rate


@kernel
def step_limits(X, nodes, start, coef, ncoef, depth: float, out, kref, gamma0, h, p2, cfl, fric,
                drag, flow):  # fmt: skip
    """:func:`line_maxima` into ``out`` and :func:`limits` of them, in one call."""
    line_maxima(X, nodes, start, coef, ncoef, depth, out)
    return limits(out, kref, gamma0, h, p2, cfl, fric, drag, flow)


#: The largest magnitude of a state entry the checks accept: squares of it stay finite
#: (a state beyond it is blowing up; a body's quaternion norm would overflow).
OVERFLOW = 1e150


@kernel
def all_finite(x) -> bool:
    """Whether every entry of the flat array ``x`` is finite and below :data:`OVERFLOW`
    in magnitude (no NaN, no inf, no square that overflows)."""
    for i in range(x.shape[0]):
        if not abs(x[i]) < OVERFLOW:
            return False
    return True


@kernel
def trapezoid(work, power, p, h: float, theta: float) -> None:
    """W ← W + Δt ((1 − θ) P_n + θ P_{n+1}) in place, then P_n ← P_{n+1} (per line):
    the end work of :class:`fem_mooring.energy.EnergyBalance`."""
    for k in range(work.shape[0]):
        work[k] = work[k] + ((1.0 - theta) * power[k] + theta * p[k]) * h
        power[k] = p[k]


@kernel
def balance_powers(X, Rs, nodes, start, coef, ncoef, out) -> None:
    """Power [W] of the static balance on every line into ``out[k]``:
    −Σ_nodes (v·R_s,v + T(ε) q/|q|·R_s,q) (:func:`fem_mooring.energy.balance_power`);
    ``Rs`` the balance's nodal rows (nodes, 9)."""
    for k in range(len(start) - 1):
        c = coef[k, : ncoef[k]]
        acc = 0.0
        for j in range(start[k], start[k + 1]):
            m = nodes[j]
            qx, qy, qz = X[m, 6], X[m, 7], X[m, 8]
            stretch = math.sqrt(qx * qx + qy * qy + qz * qz)
            eps = stretch - 1.0
            acc += X[m, 3] * Rs[m, 3] + X[m, 4] * Rs[m, 4] + X[m, 5] * Rs[m, 5]
            if eps > 0.0:
                t = polynomial(c, eps) / max(stretch, 1e-300)
                acc += t * (qx * Rs[m, 6] + qy * Rs[m, 7] + qz * Rs[m, 8])
        out[k] = -acc


@kernel
def end_powers(X, Xd, cells, weights, line, kind, normal, vec, xi, coef, ncoef, kref, gamma0, out):
    """Power [W] fed into every line by its ends, accumulated into ``out[line]``.

    End e is the trace Σ_i weights[e, i] X[cells[e, i]] of line ``line[e]``; ``kind[e]``:
    :data:`MOTION` (``vec[e]`` its velocity v_b: power −F·v_b with F :func:`trace_force`),
    :data:`FORCE` (``vec[e]`` the applied force f: power f·v) or :data:`FREE` (none); an
    end with ``vec[e]`` = 0 feeds no power.
    """
    val = X[0].copy()
    qd = X[0, 6:9].copy()
    f = X[0, 0:3].copy()
    for e in range(cells.shape[0]):
        b = vec[e]
        if kind[e] == FREE or (b[0] == 0.0 and b[1] == 0.0 and b[2] == 0.0):
            continue
        end_trace(X, Xd, cells, weights, e, True, val, qd)
        k = line[e]
        if kind[e] == MOTION:
            trace_force(val, qd, xi[e], normal[e], coef[k, : ncoef[k]], kref[k], gamma0[k], b, f)
            out[k] -= f[0] * b[0] + f[1] * b[1] + f[2] * b[2]
        else:
            out[k] += b[0] * val[3] + b[1] * val[4] + b[2] * val[5]


@kernel
def energy_check(E, seabed, work, e0, v0, last, state) -> int:
    """The energy guard's check (:meth:`fem_mooring.energy.EnergyBalance.step`) from the
    per-line energies ``E`` (kinetic, strain, gravity; :func:`line_energies`) and
    ``seabed``: ``last[k]`` ← the total E_k, and in ``state`` (kinetic max, potential
    change max, |W_in| max, growth) the largest kinetic energy Σ_k E_k,kin, the largest
    |Σ_k (E_k − V_k(0)) − Σ_k E_k,kin|, the largest |Σ_k W_k| and the largest growth
    E_k − W_k − E_k(0) so far.  Returns the line whose growth is the new largest, or −1."""
    kin, dv = 0.0, 0.0
    for k in range(E.shape[0]):
        last[k] = E[k, 0] + E[k, 1] + E[k, 2] + seabed[k]
        kin += E[k, 0]
        dv += last[k] - v0[k]
    w = 0.0
    for k in range(E.shape[0]):
        w += work[k]
    state[0] = max(state[0], kin)
    state[1] = max(state[1], abs(dv - kin))
    state[2] = max(state[2], abs(w))
    best, where = -math.inf, 0
    for k in range(E.shape[0]):
        g = last[k] - work[k] - e0[k]
        if g > best or k == 0:
            best, where = g, k
    if best > state[3]:
        state[3] = best
        return where
    return -1


@kernel
def worst_front(X, cells, vinv, level: float, out) -> int:
    """The worst unresolved slack–taut front of one line (:class:`fem_mooring.viscosity.
    FrontGuard`): over the elements e (node rows ``cells[e]``) with a slack (ε ≤ 0) and a
    taut (ε > 0) node, the largest smoothness indicator log10 S_e of q, S_e the share of
    the highest Legendre mode (``vinv`` the inverse Vandermonde matrix) in Σ modes²
    (:func:`fem_mooring.viscosity.smoothness`); ``out[0]`` ← it.  Returns its element, or
    −1 when no front element is above ``level``."""
    n = cells.shape[1]
    best, where = -math.inf, -1
    for e in range(cells.shape[0]):
        lo, hi = math.inf, -math.inf
        for j in range(n):
            m = cells[e, j]
            eps = math.sqrt(X[m, 6] * X[m, 6] + X[m, 7] * X[m, 7] + X[m, 8] * X[m, 8]) - 1.0
            lo, hi = min(lo, eps), max(hi, eps)
        if not (lo <= 0.0 and hi > 0.0):
            continue
        top, total = 0.0, 0.0
        for i in range(n):
            for c in range(3):
                a = 0.0
                for j in range(n):
                    a += vinv[i, j] * X[cells[e, j], 6 + c]
                total += a * a
                if i == n - 1:
                    top += a * a
        s = math.log10(top / total) if total > 0.0 and top > 0.0 else -math.inf
        if where < 0 or s > best:
            best, where = s, e
    out[0] = best
    return where if where >= 0 and best > level else -1


@kernel
def line_powers(X, Xd, Rs, balanced: bool, nodes, start, cells, weights, line, kind, normal, vec,
                xi, coef, ncoef, kref, gamma0, out) -> None:  # fmt: skip
    """``out`` ← 0, then :func:`balance_powers` (when ``balanced``) and :func:`end_powers`
    accumulated into it, in one call."""
    for k in range(out.shape[0]):
        out[k] = 0.0
    if balanced:
        balance_powers(X, Rs, nodes, start, coef, ncoef, out)
    end_powers(X, Xd, cells, weights, line, kind, normal, vec, xi, coef, ncoef, kref, gamma0, out)


@kernel
def post_step(X, Xd, Rs, vec, I, F, cells, weights, coef, n, out, work, power, maxima,
              h: float, theta: float, cfl: float, balanced: bool, limits_too: bool):  # fmt: skip
    """After a step, in one call: :func:`line_powers` into ``out``, :func:`trapezoid` of
    them into ``work`` and ``power`` and, when ``limits_too``, :func:`step_limits` of the
    state for the next step (returned; (inf, 0) otherwise).

    The layout arrays of :class:`~fem_mooring.diagnostics.LineDiagnostics` come packed, so
    that the call unpacks few arguments: ``n`` = (lines L, ends E, node rows N); ``I`` =
    nodes (N), start (L + 1), line (E), kind (E), ncoef (L); ``F`` = normal (E), xi (E),
    kref, gamma0, h, fric, drag (L each), depth, 2P + 1, flow speed.
    """
    L, E, N = n[0], n[1], n[2]
    nodes, start = I[0:N], I[N : N + L + 1]
    o = N + L + 1
    line, kind, ncoef = I[o : o + E], I[o + E : o + 2 * E], I[o + 2 * E : o + 2 * E + L]
    normal, xi = F[0:E], F[E : 2 * E]
    o = 2 * E
    kref, gamma0, hl = F[o : o + L], F[o + L : o + 2 * L], F[o + 2 * L : o + 3 * L]
    fric, drag = F[o + 3 * L : o + 4 * L], F[o + 4 * L : o + 5 * L]
    o += 5 * L
    line_powers(X, Xd, Rs, balanced, nodes, start, cells, weights, line, kind, normal, vec,
                xi, coef, ncoef, kref, gamma0, out)  # fmt: skip
    trapezoid(work, power, out, h, theta)
    if not limits_too:
        return math.inf, 0.0
    return step_limits(X, nodes, start, coef, ncoef, F[o], maxima, kref, gamma0, hl, F[o + 1],
                       cfl, fric, drag, F[o + 2])  # fmt: skip


__all__ = [
    "FORCE",
    "FREE",
    "KERNELS",
    "MOTION",
    "all_finite",
    "balance_powers",
    "end_powers",
    "energy_check",
    "flux_force",
    "kernel",
    "limits",
    "line_energies",
    "line_maxima",
    "line_powers",
    "polynomial",
    "polynomial_energy",
    "polynomial_slope",
    "post_step",
    "step_limits",
    "trace_force",
    "trapezoid",
    "worst_front",
]
