"""The command talks like a tool: quiet logs, a progress line on a terminal, a summary
table (``--json``: summary.json on stdout), help with examples, ``--version``.

Two short runs of Line 2 (P = 2, 4 elements, 0.2 s) with an empty form-compiler cache,
so that the just-in-time compiler runs: one piped with ``--json``, one on a terminal
(a pseudo-terminal) with ``--verbose``.
"""

import argparse
import io
import json
import os
import pty
import select
import subprocess

import pytest

from fem_mooring.cli_parser import parser
from fem_mooring.console import Progress, summary_table
from tests.helpers import ROOT, run_cmd

SHORT = ["--set", "lines.0.elements=4", "--set", "discretisation.degree=2",
         "--set", "time.t_end=0.2"]  # fmt: skip


def _env(cache) -> dict:
    return {**os.environ, "PYTHONPATH": str(ROOT), "XDG_CACHE_HOME": str(cache)}


@pytest.fixture(scope="module")
def piped(tmp_path_factory):
    """A cold run with --json, stdout and stderr piped: (process, out dir)."""
    d = tmp_path_factory.mktemp("piped")
    out = d / "out"
    p = subprocess.run(
        run_cmd("line2_cyclic.toml", "--out", str(out), "--json", *SHORT),
        capture_output=True,
        text=True,
        env=_env(d / "cache"),
        timeout=600,
    )
    assert p.returncode == 0, p.stderr[-3000:]
    return p, out


def test_json_on_stdout_is_the_complete_summary(piped):
    p, out = piped
    assert json.loads(p.stdout) == json.loads((out / "summary.json").read_text())
    assert "statics:" in p.stderr  # the log lines moved to stderr


def _compiler_logs() -> bool:
    """FFCx 0.5's JIT logs its C build through the root logger; FFCx 0.9 and later build
    silently, so there are no compiler lines to route."""
    from fem_mooring import compat

    return compat.LEGACY


def test_compiler_log_goes_to_the_log_file_not_to_stderr(piped):
    p, out = piped
    log = (out / "run.log").read_text()
    if _compiler_logs():
        assert "running build_ext" in log  # the cache was empty: the compiler ran
    assert "build_ext" not in p.stderr and "INFO" not in p.stderr, p.stderr[-2000:]


def test_no_progress_display_when_not_a_terminal(piped):
    p, _ = piped
    assert "ETA" not in p.stderr and "\r" not in p.stderr


def _on_terminal(args, env) -> tuple[int, str]:
    master, slave = pty.openpty()
    proc = subprocess.Popen(args, stdout=slave, stderr=slave, stdin=slave, env=env)
    os.close(slave)
    chunks = []
    while True:
        ready, _, _ = select.select([master], [], [], 1.0)
        if ready:
            try:
                data = os.read(master, 65536)
            except OSError:  # the terminal closed with the process
                break
            if not data:
                break
            chunks.append(data)
        elif proc.poll() is not None:
            break
    os.close(master)
    return proc.wait(timeout=600), b"".join(chunks).decode(errors="replace")


def test_terminal_run_shows_progress_and_a_summary_table(tmp_path):
    args = run_cmd("line2_cyclic.toml", "--out", str(tmp_path / "out"), "--verbose", *SHORT)
    code, text = _on_terminal(args, _env(tmp_path / "cache"))
    assert code == 0, text[-3000:]
    assert "ETA" in text and "steps" in text and "/ 0.2 s" in text
    if _compiler_logs():
        assert "running build_ext" in text  # --verbose shows the compiler's log
    table = text.split("line2_cyclic: complete", 1)[1]
    assert "[kN]" in table and "line2" in table and "summary.json" in table
    assert not table.lstrip().startswith("{")


def test_summary_table_has_units_warnings_and_files(piped):
    _, out = piped
    s = json.loads((out / "summary.json").read_text())
    s["resolution_warning"] = {"message": "warning: unresolved front at t = 0.1 s"}
    table = summary_table(s, out)
    T0 = s["lines"]["line2"]["T0_start"]
    assert f"{T0 / 1e3:.4g}" in table and "[kN]" in table
    assert "warning: unresolved front at t = 0.1 s" in table
    assert "results.h5" in table and "run.log" in table


def test_progress_line_and_its_switch():
    quiet = io.StringIO()
    p = Progress(0.0, 10.0, enabled=False, stream=quiet)
    p.update(5.0, 100)
    p.close()
    assert quiet.getvalue() == ""
    shown = io.StringIO()
    p = Progress(0.0, 10.0, enabled=True, stream=shown, every=0.0)
    assert "50.0 %" in p.line(5.0, 100, 30.0) and "ETA 0:30" in p.line(5.0, 100, 30.0)
    p.update(2.5, 10)
    p.close()
    assert "t = 2.5 / 10 s" in shown.getvalue() and shown.getvalue().endswith("\n")


def _parsers(p: argparse.ArgumentParser, path=("fem-mooring",)):
    yield path, p
    for a in p._actions:
        if isinstance(a, argparse._SubParsersAction):
            for name, sub in a.choices.items():
                yield from _parsers(sub, path + (name,))


def test_every_verb_has_a_description_an_example_and_option_help():
    for path, p in _parsers(parser()):
        assert p.description, path
        assert "example:\n  fem-mooring" in (p.epilog or ""), path
        for a in p._actions:
            if not isinstance(a, argparse._SubParsersAction) and a.dest != "help":
                assert a.help, (path, a.dest)
                if a.nargs != 0:  # an option with a value: an example of it
                    assert "e.g. " in a.help, (path, a.dest, a.help)
