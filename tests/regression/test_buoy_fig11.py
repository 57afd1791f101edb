"""Regression of the paper's Fig. 11 for buoy D0 (verification/fig11_drag.py).

The expected quad/ind moment ratio is computed here from the exact strip integrand with
scipy quadrature, independently of the library's Gauss-Lobatto-Legendre rule.
"""

import importlib.util
from pathlib import Path

import numpy as np
import pytest
from scipy import integrate

from buoy import D0

SCRIPT = Path(__file__).resolve().parents[2] / "verification" / "fig11_drag.py"
RHO = 1025.0
#: The integrand is a cubic polynomial wherever the section velocity keeps its sign, which
#: 7 GLL points integrate exactly: only round-off remains.
RATIO_RTOL = 1e-9
#: Where the section velocity changes sign inside the cylinder the 7-point rule has an
#: error of the order of 1e-3 (see tests/unit/test_buoy_hydro.py).
RATIO_RTOL_KINK = 5e-3
#: The paper reports "up to an order of magnitude" between the two moments.
LARGE_RATIO = 5.0


def load_script():
    spec = importlib.util.spec_from_file_location("fig11_drag", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def fig11():
    module = load_script()
    return module, module.fig11_data()


def exact_ratio(v, w):
    """M_quad / M_ind for surge velocity v and pitch rate w (still water).

    Section velocity (relative, along i) s(z) = -v - w z; M_quad = K int z |s| s dz and
    M_ind = -K |w| w h^4 / 32 with K = rho D C_D1 / 2 cancelling in the ratio.
    """
    h = D0.height

    def s(z):
        return -v - w * z

    pts = [-v / w] if abs(v / w) < h / 2 else None
    opts = {"points": pts, "epsabs": 0.0, "epsrel": 1e-13}
    m_quad, _ = integrate.quad(lambda z: z * abs(s(z)) * s(z), -h / 2, h / 2, **opts)
    return m_quad / (-abs(w) * w * h**4 / 32)


def test_moment_ratio_at_highest_surge_velocity(fig11):
    _, data = fig11
    v_max = data["surge_velocities"][-1]
    for i, w in enumerate(data["pitch_levels"]):
        got = data["moment_ratio"][i, -1]
        want = exact_ratio(v_max, w)
        tol = RATIO_RTOL if v_max > w * D0.height / 2 else RATIO_RTOL_KINK
        assert got == pytest.approx(want, rel=tol), w
    # Smallest pitch rate: the linear regime, ratio 16 v / (3 w h) in closed form.
    w0 = data["pitch_levels"][0]
    ratio = data["moment_ratio"][0, -1]
    assert ratio == pytest.approx(16 * v_max / (3 * w0 * D0.height), rel=RATIO_RTOL)
    assert ratio > LARGE_RATIO


def test_force_panel(fig11):
    _, data = fig11
    h, k = D0.height, 0.5 * RHO * D0.diameter * D0.c_d1
    for i, v in enumerate(data["surge_levels"]):
        # The independent force ignores rotation; at zero pitch rate both are -K h v^2.
        np.testing.assert_allclose(data["force_ind"][i], -k * h * v * v, rtol=1e-13)
        assert data["force_quad"][i, 0] == pytest.approx(-k * h * v * v, rel=1e-13)
        # With rotation the quad force magnitude grows: -K (v^2 h + w^2 h^3 / 12) if no kink.
        w = data["pitch_rates"]
        no_kink = v > w * h / 2
        expected = -k * (v * v * h + w[no_kink] ** 2 * h**3 / 12)
        np.testing.assert_allclose(data["force_quad"][i, no_kink], expected, rtol=1e-12)
    ind_moment = -k * np.abs(data["pitch_levels"]) * data["pitch_levels"] * h**4 / 32
    n_surge = data["surge_velocities"].size
    expected = np.repeat(ind_moment[:, None], n_surge, axis=1)
    np.testing.assert_allclose(data["moment_ind"], expected, rtol=1e-13)


def test_script_writes_png(tmp_path, capsys):
    module = load_script()
    out = tmp_path / "sub" / "fig11.png"
    module.main(["--out", str(out)])
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "M_quad / M_ind" in capsys.readouterr().out
