"""The JIT cache's lock (``fem_mooring.jit_cache``): an interruption or a kill during a
form's compilation does not leave later compilations of that form waiting and failing.

Each case runs in its own process with its own cache (``XDG_CACHE_HOME``)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.helpers import cli_env

#: Compiles one DG form; prints "compiling" before and "done" after.  Ctrl-C raises
#: KeyboardInterrupt in it even when started with SIGINT ignored (a background job's).
CHILD = """
import signal
signal.signal(signal.SIGINT, signal.default_int_handler)
import numpy as np
import ufl
from dolfinx import fem
from fem_mooring import compat
msh = compat.interval_mesh(np.linspace(0, 1, 5), np.array([[0, 1], [1, 2], [2, 3], [3, 4]]))
V = compat.dg_vector_space(msh, 4, 3)
u, v = fem.Function(V), ufl.TestFunction(V)
F = sum(ufl.sin(u[k % 3]) ** k * ufl.exp(-k * u[0]) * v[k % 3] * ufl.dx for k in range(1, {terms}))
print("compiling", flush=True)
compat.compile_form(F)
print("done", flush=True)
"""


def _env(cache: Path, **extra) -> dict:
    return cli_env(XDG_CACHE_HOME=str(cache), **extra)


def _child(terms: int = 4) -> list[str]:
    return [sys.executable, "-c", CHILD.format(terms=terms)]


def _unfinished(cache: Path) -> list[Path]:
    return [c for c in (cache / "fenics").glob("*.c") if not c.with_suffix(".c.cached").exists()]


def test_a_lock_left_by_a_killed_compilation_is_cleared_and_compiled_again(tmp_path):
    """A process killed while compiling leaves FFCx's empty lock and no module; the next
    compilation waits FEM_MOORING_JIT_TIMEOUT, sets the lock aside and compiles."""
    r = subprocess.run(_child(), capture_output=True, text=True, env=_env(tmp_path), timeout=300)
    assert r.returncode == 0 and r.stdout.split() == ["compiling", "done"], r.stderr[-2000:]
    (src,) = (tmp_path / "fenics").glob("libffcx_forms_*.c")
    for f in (tmp_path / "fenics").glob(src.stem + ".*"):  # the kill: only the lock is left
        f.unlink()
    src.write_text("")
    env = _env(tmp_path, FEM_MOORING_JIT_TIMEOUT="2")
    r = subprocess.run(_child(), capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0 and r.stdout.split() == ["compiling", "done"], r.stderr[-2000:]
    assert src.with_suffix(".c.stale").exists() and src.with_suffix(".c.cached").exists()
    assert not _unfinished(tmp_path)


def test_an_interrupted_compilation_leaves_no_lock(tmp_path):
    """SIGINT while the form compiles: the process ends in KeyboardInterrupt before
    "done", and no lock without a finished module stays in the cache (FFCx alone leaves
    one, and the next compilation of the form would wait for it and fail)."""
    proc = subprocess.Popen(
        _child(terms=40), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env=_env(tmp_path),
    )  # fmt: skip
    assert proc.stdout.readline().strip() == "compiling"
    deadline = time.monotonic() + 120
    while not list((tmp_path / "fenics").glob("libffcx_forms_*.c")):
        assert time.monotonic() < deadline and proc.poll() is None
        time.sleep(0.005)  # the form's lock: made before its code is generated and compiled
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=300)
    assert "done" not in out, "the compilation finished before the interruption"
    assert "KeyboardInterrupt" in err
    assert not _unfinished(tmp_path), sorted(os.listdir(tmp_path / "fenics"))
    r = subprocess.run(
        _child(terms=40), capture_output=True, text=True, env=_env(tmp_path), timeout=600
    )
    assert r.returncode == 0 and r.stdout.split() == ["compiling", "done"], r.stderr[-2000:]


@pytest.mark.parametrize("value", ["0", "x", "1.5", "100000"])
def test_a_bad_jit_timeout_names_the_variable(value, monkeypatch):
    from fem_mooring import jit_cache
    from fem_mooring.errors import SceneError

    monkeypatch.setenv("FEM_MOORING_JIT_TIMEOUT", value)
    with pytest.raises(SceneError, match="FEM_MOORING_JIT_TIMEOUT: must be whole seconds"):
        jit_cache.timeout()
    monkeypatch.setenv("FEM_MOORING_JIT_TIMEOUT", "30")
    assert jit_cache.timeout() == 30
