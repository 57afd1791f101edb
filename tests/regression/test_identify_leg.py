"""``fem-mooring identify`` and ``compare`` on a coupled fem_mooring run (results.h5).

The seed leg with the DNV coefficients of D0 (0.61, 0.50, 0.57, 0.90), T_p = 4 s, coarse
(degree 1, 3 + 5 elements) and short (a quarter-period ramp and one more period): about 7 s
of CPU. The inverse model must give back the coefficients the run used: this checks that
``/bodies/<name>/attachment_forces`` holds the forces the body received and that the
inverse model is the forward model's (Kirchhoff's equations, the quad quadrature).
"""

import json

import h5py
import pytest

from fem_mooring.cli import main
from fem_mooring.runner import run_scene
from fem_mooring.scene import load
from tests.helpers import CASES

SETS = [
    "time.periods=1.25",
    "lines.line2.end.period=4",
    "lines.line2.end.ramp_periods=0.25",
    "discretisation.degree=1",
    "lines.line1.elements=3",
    "lines.line2.elements=5",
]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("leg")
    text = (CASES / "leg_D0_cyclic.toml").read_text() + "\n# overrides: " + " ".join(SETS)
    run_scene(load(CASES / "leg_D0_cyclic.toml", SETS), out, text, log=lambda *a: None)
    return out


def test_results_h5_holds_attachment_forces(run_dir):
    with h5py.File(run_dir / "results.h5") as f:
        g = f["bodies/buoy"]
        n_t = len(f["time"])
        assert g["attachment_forces"].shape == (n_t, 1, 3)
        assert g["attachment_forces"].attrs["units"] == "N"
        assert g.attrs["model"] == "quad" and g.attrs["c_m1"] == pytest.approx(0.61)
        assert list(g.attrs["attachment_points"][0]) == pytest.approx([0.0, 0.0, -1.837])


def test_identify_gives_back_the_run_coefficients(run_dir, tmp_path, capsys):
    out = tmp_path / "fit.json"
    assert main(["identify", str(run_dir), "--cycles", "1", "--json", str(out)]) == 0
    print(capsys.readouterr().out)
    run = json.loads(out.read_text())["runs"][0]
    assert run["period"] == 4.0 and run["label"] == "D0^quad"
    for k, v in run["truth"].items():
        tol = 0.02 if k.startswith("C_M") else 0.05
        assert run["coefficients"][k] == pytest.approx(v, rel=tol), k


def test_compare_a_run_with_itself(run_dir, tmp_path):
    out = tmp_path / "cmp.json"
    assert main(["compare", str(run_dir), str(run_dir), "--cycles", "1", "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    for q in ("eta_x", "theta", "tau_B", "tau_C"):
        assert res[q]["epsilon"] == 0.0 and res[q]["psi_deg"] == 0.0
