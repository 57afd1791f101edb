"""The body rows and columns of the coupled Jacobian from compiled differences: the end
forces' derivatives (``line_kernels.end_force_sensitivity``) and the body's
(``buoy.kernels.body_rhs_jacobian``, ``attachment_jacobian``) equal the plain
differences of the same functions, and the whole Jacobian still matches the DOLFINx
path's."""

import numpy as np
import pytest

from tests.helpers import CASES
from tests.unit.test_backend import _leg_state, compiled_only


def _noise(force, dtrace) -> float:
    """The round-off of a difference quotient of the end force: end traces that differ in
    their last bits (summed in another order, as NumPy 2.4 does) give forces that differ
    by about eps (|F| + |∂F/∂trace| |trace|), and quotients with the smallest step, 1e-7,
    by that over 1e-7 (the trace's q and v entries are of order 1)."""
    scale = np.max(np.abs(force)) + np.max(np.abs(dtrace))
    return 16 * np.finfo(float).eps * scale / 1e-7


def _leg(*sets):
    from fem_mooring.runner import prepare
    from fem_mooring.scene import load

    base = ["time.ts_type=bdf", "time.dt=0.02", "lines.line1.elements=3"]
    return prepare(load(CASES / "leg_D0_cyclic.toml", [*base, *sets]))


@compiled_only
@pytest.mark.parametrize(
    "sets",
    [[], ["time.slack_ramp=0.01"], ["materials.polyester.damping=0"]],
    ids=["damped", "slack-ramp", "undamped"],
)
def test_compiled_end_force_derivatives_equal_the_plain_differences(sets):
    prep = _leg(*sets)
    c = prep.dynamic
    rng = np.random.default_rng(11)
    for trial in range(4):
        x = _leg_state(prep) * (1.0 + 1e-3 * trial) + 1e-3 * rng.normal(size=c.size)
        if trial == 3:  # every node barely taut: inside the slack ramp's width
            q = x[: c.nc].reshape(-1, 9)[:, 6:9]
            q *= (1.004 / np.linalg.norm(q, axis=1))[:, None]
        xd = 0.05 * rng.normal(size=c.size)
        c.set_end_data(x)
        for i in range(len(c.attachments)):
            fast = c._force_sensitivity(i, x, xd)
            plain = c._force_sensitivity(i, x, xd, plain=True)
            assert np.max(np.abs(fast[0] - plain[0])) <= 1e-12 * np.max(np.abs(plain[0]))
            noise = _noise(plain[0], plain[1])
            for a, b in zip(fast[1:], plain[1:], strict=True):
                assert np.max(np.abs(a - b)) <= noise, (trial, i)
            assert np.max(np.abs(fast[1][:, 6:])) > 0.0  # the stiff q columns are there
            if "damping=0" in " ".join(sets):
                assert not np.any(fast[2])
            else:
                assert np.max(np.abs(fast[2])) > 0.0


@compiled_only
def test_the_comparison_sees_a_changed_step():
    """A q column differenced forward instead of centrally fails the comparison."""
    prep = _leg()
    c = prep.dynamic
    x = _leg_state(prep)
    xd = np.zeros(c.size)
    c.set_end_data(x)
    fast = c._force_sensitivity(0, x, xd)
    at, cable = c.attachments[0], c.cable
    nodes = cable.line_nodes[at.line][0 if at.which == 0 else -1]
    val = cable.lines[at.line].end_weights[at.which] @ cable.nodal(x[: c.nc])[nodes]
    vp = val.copy()
    vp[6] += 1e-6 * max(1.0, abs(val[6]))
    forward = (cable.trace_force(at.line, at.which, vp) - fast[0]) / (vp[6] - val[6])
    assert np.max(np.abs(forward - fast[1][:, 6])) > 5 * _noise(fast[0], fast[1])
