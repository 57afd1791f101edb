"""Derivatives of a body's right-hand side and attachment kinematics (for an implicit solver).

Forward differences of the very functions :class:`buoy.body.RigidBody` evaluates
(:func:`buoy.kernels.body_rhs`, :func:`buoy.kernels.attachment_kinematics`), nothing
restated: on a compiled body all differences in one compiled call of
:func:`buoy.kernels.body_rhs_jacobian` / :func:`buoy.kernels.attachment_jacobian` (the
same steps and the same arithmetic as the loops here), on a plain body these loops over
:meth:`RigidBody.rhs` and :meth:`RigidBody.attachment_state` themselves (which also
evaluate a non-uniform fluid).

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
        r0 = np.empty(13)
        n2 = body._kernels.body_rhs_jacobian(
            r0, dU, dT, np.empty(13), u, f, body._flow, *body._ids, *body._constants,
            STATE_STEP, FORCE_STEP,
        )  # fmt: skip
        if not 0.0 < n2 < np.inf:
            body._check_quaternion((), n2)  # raises, naming the quaternion
        return r0, dU, dT
    r0 = body.rhs(t, u, f)
    _state_columns(u, lambda v: body.rhs(t, v, f), r0, dU)
    for i in range(n):
        for c in range(3):
            fc = f[i, c]
            f[i, c] = fc + FORCE_STEP * max(1.0, abs(fc))
            h = f[i, c] - fc
            dT[:, i, c] = (body.rhs(t, u, f) - r0) / h
            f[i, c] = fc
    return r0, dU, dT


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
    if body.compiled:
        n = body._constants[3].shape[0]
        pos0, vel0, D = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 6, 13))
        n2 = body._kernels.attachment_jacobian(
            pos0, vel0, D, np.empty((n, 3)), np.empty((n, 3)), u, body._constants[3],
            body.translation_only, STATE_STEP,
        )  # fmt: skip
        if not 0.0 < n2 < np.inf:
            body._check_quaternion((), n2)
        return pos0, vel0, D
    pos0, vel0 = body.attachment_state(u)
    n = pos0.shape[0]
    cols = np.empty((n * 6, 13))
    _state_columns(
        u,
        lambda v: np.concatenate(body.attachment_state(v), axis=1),
        np.concatenate([pos0, vel0], axis=1),
        cols,
    )
    return pos0, vel0, cols.reshape(n, 6, 13)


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
