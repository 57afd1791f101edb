"""Derivatives of a body's right-hand side and attachment kinematics (for an implicit solver).

Forward differences of the very functions :class:`buoy.body.RigidBody` evaluates
(:func:`buoy.kernels.body_rhs`, :func:`buoy.kernels.attachment_kinematics`), nothing
restated: on a compiled body the compiled kernels are called directly on preallocated
arrays (a few microseconds per evaluation), on a plain body :meth:`RigidBody.rhs` and
:meth:`RigidBody.attachment_state` themselves (which also evaluate a non-uniform fluid).

The right-hand side is linear in the attachment forces (Eq. 9 and the mass inverse), so
its force columns are exact up to round-off; the state columns carry the truncation error
of a forward difference with the step ``1e-7 max(1, |U_j|)``.
"""

from __future__ import annotations

import numpy as np

#: Relative forward-difference step of a state component.
STATE_STEP = 1e-7
#: Relative step of a force component [N] (the right-hand side is linear in it).
FORCE_STEP = 1e-3


def _state_steps(u: np.ndarray) -> np.ndarray:
    return STATE_STEP * np.maximum(1.0, np.abs(u))


def rhs_jacobian(
    body, t: float, state: np.ndarray, forces: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """dU/dt and its derivatives in the state and in the attachment forces.

    Args:
        body: a :class:`buoy.body.RigidBody`.
        t: time [s].
        state: U (13,).
        forces: T_i, inertial (n_att, 3) [N].

    Returns:
        ``(rhs (13,), d rhs / dU (13, 13), d rhs / dT (13, n_att, 3))``.
    """
    u = np.array(state, dtype=float)
    f = np.array(forces, dtype=float).reshape(-1, 3)
    n = f.shape[0]
    dU, dT = np.empty((13, 13)), np.empty((13, n, 3))
    if body.compiled:
        rhs = _compiled_rhs(body)
        r0 = np.empty(13)
        rhs(r0, u, f)
        r = np.empty(13)
    else:
        r0 = body.rhs(t, u, f)

    def state_rhs(v: np.ndarray) -> np.ndarray:
        if body.compiled:
            rhs(r, v, f)
            return r
        return body.rhs(t, v, f)

    _state_columns(u, state_rhs, r0, dU)
    for i in range(n):
        for c in range(3):
            fc = f[i, c]
            f[i, c] = fc + FORCE_STEP * max(1.0, abs(fc))
            h = f[i, c] - fc
            if body.compiled:
                rhs(r, u, f)
            else:
                r = body.rhs(t, u, f)
            dT[:, i, c] = (r - r0) / h
            f[i, c] = fc
    return r0, dU, dT


def _compiled_rhs(body):
    """``rhs(out, u, forces)`` through the compiled kernel with the body's constants."""
    kern, ids, consts, flow = body._kernels.body_rhs, body._ids, body._constants, body._flow

    def rhs(out: np.ndarray, u: np.ndarray, f: np.ndarray) -> None:
        n2 = kern(out, u, f, flow, *ids, *consts)
        if not 0.0 < n2 < np.inf:
            body._check_quaternion((), n2)  # raises, naming the quaternion

    return rhs


def attachment_jacobian(body, state: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Attachment positions and velocities and their derivatives in the state (Eqs. 16-17).

    Args:
        body: a :class:`buoy.body.RigidBody`.
        state: U (13,).

    Returns:
        ``(positions (n_att, 3) [m], velocities (n_att, 3) [m/s], D (n_att, 6, 13))``
        with ``D[i, :3]`` = d position_i / dU and ``D[i, 3:]`` = d velocity_i / dU.
    """
    u = np.array(state, dtype=float)
    pos0, vel0 = body.attachment_state(u)
    n = pos0.shape[0]
    D = np.empty((n, 6, 13))
    if body.compiled:
        kern, om, tr = (
            body._kernels.attachment_kinematics,
            body._constants[3],
            body.translation_only,
        )
        pos, vel = np.empty_like(pos0), np.empty_like(vel0)

    def kinematics(v: np.ndarray) -> np.ndarray:
        if body.compiled:
            kern(pos, vel, v, om, tr)
            return np.concatenate([pos, vel], axis=1)
        return np.concatenate(body.attachment_state(v), axis=1)

    cols = np.empty((n * 6, 13))
    _state_columns(u, kinematics, np.concatenate([pos0, vel0], axis=1), cols)
    D[:] = cols.reshape(n, 6, 13)
    return pos0, vel0, D


def _state_columns(u: np.ndarray, evaluate, base: np.ndarray, out: np.ndarray) -> None:
    """Forward differences in each of the 13 state entries: ``out[:, j]`` = (evaluate(u +
    h_j e_j) − base) / h_j, flattened, with the steps of :func:`_state_steps` (``u`` is
    changed during the call and restored)."""
    hs = _state_steps(u)
    base = np.ravel(base)
    for j in range(13):
        uj = u[j]
        u[j] = uj + hs[j]
        h = u[j] - uj
        out[:, j] = (np.ravel(evaluate(u)) - base) / h
        u[j] = uj
