"""Numerical failure ends in a diagnosis and keeps the results already written."""

import json
import subprocess
import sys

import h5py

from tests.helpers import CASES, cli_env


def test_cfl_violation_is_diagnosed_and_partial_results_kept(tmp_path):
    out = tmp_path / "o"
    cmd = [
        sys.executable,
        "-m",
        "fem_mooring",
        "run",
        str(CASES / "line2_cyclic.toml"),
        "--set",
        "time.t_end=5",
        "--set",
        "time.cfl=4.0",
        "--set",
        "time.force_cfl=true",
        "--out",
        str(out),
    ]
    p = subprocess.run(cmd, capture_output=True, text=True, env=cli_env())
    assert p.returncode == 3, p.stderr[-2000:]
    err = p.stderr
    assert "Traceback" not in err
    assert "non-finite state" in err and "line 'line2'" in err and "CFL" in err
    with h5py.File(out / "results.h5") as f:
        assert not bool(f.attrs["complete"])
        assert "non-finite" in f.attrs["failure"]
        assert len(f["time"]) >= 1
        assert f.attrs["t_reached"] == f["time"][-1]
    s = json.loads((out / "summary.json").read_text())
    assert s["complete"] is False and s["status"] == "failed"
    assert "non-finite" in s["failure"]
