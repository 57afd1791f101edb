"""``fem-mooring identify`` and ``compare`` on CSV records (docs/output.md, "CSV time series").

The CSV is written from a synthetic history (verification/identify_study.py): D0 with
C_M1 x 1.2, C_D1 x 0.7, C_D2 x 3 at T_p = 5 s.
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import buoy
from fem_mooring.cli import main
from fem_mooring.timeseries import Record, write_csv
from verification.identify_study import SCALES, synthetic_history, true_coefficients

CYL = buoy.named_buoy("D0", **SCALES)
TP = 5.0


@pytest.fixture(scope="module")
def csv_path(tmp_path_factory):
    series, _ = synthetic_history(CYL, TP)
    tau = np.linalg.norm(series.forces[:, 0], axis=1)
    rec = Record("synthetic", series.time, series=series, signals={"tau_B": tau})
    path = tmp_path_factory.mktemp("id") / "run.csv"
    write_csv(path, rec)
    return path


def _rewrite(src, dst, change):
    with open(src, newline="") as fh:
        rows = list(csv.reader(fh))
    rows = change(rows)
    with open(dst, "w", newline="") as fh:
        csv.writer(fh).writerows(rows)
    return dst


def test_identify_csv_table_and_json(csv_path, tmp_path, capsys):
    out = tmp_path / "fit.json"
    args = ["identify", str(csv_path), str(csv_path), "--buoy", "D0", "--period", "5"]
    assert main([*args, "--cycles", "3", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "C_M1 x̄" in text and "D0^quad" in text and "D0^DNV" in text
    assert "--set bodies.0.scale_cm1=1.2000 " in text  # the mean / DNV of C_M1
    data = json.loads(out.read_text())
    truth = true_coefficients(CYL)
    row = data["table"][0]
    assert row["runs"] == 2 and row["std"]["C_M1"] == 0.0
    for k, v in truth.items():
        tol = 0.02 if k.startswith("C_M") else 0.05
        assert row["mean"][k] == pytest.approx(v, rel=tol)
    fit = data["runs"][0]
    assert fit["condition_number"] > 1.0 and fit["relative_residual"] < 1e-3


def test_identify_window_and_ind(csv_path, capsys):
    args = ["identify", str(csv_path), "--buoy", "D0", "--period", "5", "--model", "ind"]
    assert main([*args, "--window", "10..25"]) == 0
    assert "window 10..25 s" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--window", "22..24"], "less than one full cycle"),
        (["--window", "24..22"], "--window"),
        ([], "--period"),
        (["--periods", "6..10"], "no run has T_p in 6..10"),
    ],
)
def test_identify_bad_input_exits_2(csv_path, capsys, extra, message):
    args = ["identify", str(csv_path), "--buoy", "D0"]
    args += [] if message == "--period" else ["--period", "5"]
    assert main([*args, *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_no_heave_names_the_coefficient(csv_path, tmp_path, capsys):
    def flat(rows):
        j = rows[0].index("v_k [m/s]")
        for r in rows[1:]:
            r[j] = "0.0"
        return rows

    path = _rewrite(csv_path, tmp_path / "flat.csv", flat)
    assert main(["identify", str(path), "--buoy", "D0", "--period", "5"]) == 2
    err = capsys.readouterr().err
    assert "cannot identify C_M2, C_D2" in err and "no heave" in err


@pytest.mark.parametrize(
    ("column", "new", "message"),
    [
        ("omega_j [rad/s]", "omega_j [deg/s]", "omega_j: unit must be [rad/s] (SI), got [deg/s]"),
        ("F0_z [N]", "F0_z [kN]", "F0_z: unit must be [N]"),
        ("b2 [-]", "quat2 [-]", "'b2 [-]'"),
    ],
)
def test_csv_columns_missing_or_in_wrong_units(csv_path, tmp_path, capsys, column, new, message):
    def rename(rows):
        rows[0][rows[0].index(column)] = new
        return rows

    path = _rewrite(csv_path, tmp_path / "bad.csv", rename)
    assert main(["identify", str(path), "--buoy", "D0", "--period", "5"]) == 2
    assert message in capsys.readouterr().err


def test_compare_csv_against_itself_and_shifted(csv_path, tmp_path, capsys):
    def delay(rows):  # the tension of 10 samples later: B leads by 10 dt = 0.2 s
        j = rows[0].index("tau_B [N]")
        vals = [r[j] for r in rows[1:]]
        for r, v in zip(rows[1:], vals[10:] + vals[-10:]):
            r[j] = v
        return rows

    out = tmp_path / "cmp.json"
    args = ["compare", str(csv_path), str(csv_path), "--quantities", "eta_x,theta,tau_B"]
    assert main([*args, "--period", "5", "--cycles", "3", "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    for q in ("eta_x", "theta", "tau_B"):
        assert res[q]["epsilon"] == 0.0 and res[q]["psi_deg"] == 0.0
    shifted = _rewrite(csv_path, tmp_path / "shifted.csv", delay)
    args = ["compare", str(csv_path), str(shifted), "--quantities", "tau_B", "--period", "5"]
    assert main([*args, "--cycles", "3", "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    assert abs(res["tau_B"]["lag_s"] - 0.2) <= 0.02
    assert res["tau_B"]["psi_deg"] == pytest.approx(360 * 0.2 / TP, abs=360 * 0.02 / TP)
    assert "Ē" in capsys.readouterr().out
