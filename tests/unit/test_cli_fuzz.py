"""Property-based test of the command line: a mutated scene file, given to
``fem-mooring check``, is accepted (exit 0) or refused with exit code 2 and one line naming
the field, never a traceback.

Mutations: values replaced by other types, ranges and NaN/infinities, keys deleted and
added, numbers scaled by unit slips (×1000 for a length in mm, a density 1000× off, ...),
the TOML text truncated or corrupted, and ``--set`` overrides.  Five hundred examples run
``cli.main`` in-process (the whole ``check``: load, validate, build the system, bodies and
integrator); a handful run the real command in a subprocess.

PETSc options are fuzzed too (:func:`petsc_options`): TS, SSP, RK and adaptor type names
(those that crash PETSc among them), stage counts, tolerances, steps, zero, negative and
non-finite values, and unknown names, on the command line or in ``time.petsc``; each
example runs ``check --no-build`` (the validation ``run`` does first) and must exit 0, or
2 with one line naming the option.  ``FEM_MOORING_PETSC_FUZZ_EXAMPLES`` sets the count.
"""

import contextlib
import copy
import io
import math
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import tomllib
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from fem_mooring import cli
from tests.helpers import CASES, ROOT, scene_paths

NAMES = ("line2_cyclic.toml", "leg_D0_cyclic.toml", "leg_D0_decay.toml")
BASES = {n: tomllib.loads((CASES / n).read_text()) for n in NAMES}
TOP = (
    "name description environment materials lines discretisation time statics bodies "
    "analysis output scene file PETSc options"
).split()
EXAMPLES = int(os.environ.get("FEM_MOORING_FUZZ_EXAMPLES", "500"))  # more for a bug hunt
UNIT_SLIPS = [1e-3, 1e3, 1e-6, 1e6, 1e-2, 100.0, -1.0, 0.0, math.inf, -math.inf, math.nan]

scalars = st.one_of(
    st.booleans(),
    st.integers(-(10**6), 10**6),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
    st.sampled_from(["181.77 m", "1e3 mm", "D9", "ssp", "bdf", "foo", "", "circle", "body"]),
)
values = st.one_of(
    st.none(),  # TOML has no null: the key is dropped
    scalars,
    st.lists(scalars, max_size=4),
    st.dictionaries(st.text(max_size=5), scalars, max_size=2),
)


# --------------------------------------------------------------------- TOML writer ----
def _key(k) -> str:
    k = str(k)
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else _string(k)


def _string(s: str) -> str:
    out = []
    for ch in s:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else repr(v)  # repr: 1e+300, inf, -inf are TOML
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v if x is not None) + "]"
    if isinstance(v, dict):
        items = [f"{_key(k)} = {_value(x)}" for k, x in v.items() if x is not None]
        return "{" + ", ".join(items) + "}"
    raise TypeError(type(v))


def dumps(d: dict) -> str:
    """TOML text of a scene dictionary (tables written inline; None values dropped)."""
    return "".join(f"{_key(k)} = {_value(v)}\n" for k, v in d.items() if v is not None)


# ---------------------------------------------------------------------- mutations -----


@st.composite
def mutated(draw):
    """(scene text as bytes, --set items) of a mutated valid scene."""
    data = copy.deepcopy(BASES[draw(st.sampled_from(NAMES))])
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(scene_paths(data)))
        node = data
        for k in path[:-1]:
            node = node[k]
        key = path[-1]
        op = draw(st.sampled_from(["replace", "delete", "add", "slip", "retype"]))
        v = node[key]
        if op == "replace":
            node[key] = draw(values)
        elif op == "delete":
            del node[key]
        elif op == "add" and isinstance(node, dict):
            node[draw(st.text(min_size=1, max_size=6))] = draw(values)
        elif op == "slip" and isinstance(v, int | float) and not isinstance(v, bool):
            node[key] = v * draw(st.sampled_from(UNIT_SLIPS))
        elif op == "retype":
            node[key] = draw(st.sampled_from([str(v), [v], {"value": 1}, True]))
    for k, v in list(data.items()):  # a mutated top level must stay a table of keys
        if v is None:
            del data[k]
    text = dumps(data).encode()
    edit = draw(st.sampled_from(["none"] * 6 + ["truncate", "drop_line", "bytes"]))
    if edit == "truncate":
        text = text[: draw(st.integers(0, len(text)))]
    elif edit == "drop_line":
        lines = text.splitlines(keepends=True)
        del lines[draw(st.integers(0, len(lines) - 1))]
        text = b"".join(lines)
    elif edit == "bytes":
        at = draw(st.integers(0, len(text)))
        text = (
            text[:at] + draw(st.sampled_from([b"\xff\xfe", b"\x00", b"[[", b"= 1\n"])) + text[at:]
        )
    sets = []
    for _ in range(draw(st.sampled_from([0, 0, 0, 1, 2]))):
        path = draw(st.sampled_from(scene_paths(BASES[NAMES[0]]) + [("time", "nope"), ("x",)]))
        value = draw(
            st.sampled_from(["1e3", "-1", "nan", "inf", '"abc"', "[1, 2]", "{a = 1}", "true", ""])
        )
        sets.append(".".join(str(p) for p in path) + "=" + value)
    return text, sets


def run_main(argv: list[str]) -> tuple[int, str]:
    """``cli.main`` in this process: (exit code, stderr)."""
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            code = cli.main(argv)
        except SystemExit as exc:  # argparse
            code = exc.code
    return code, err.getvalue()


def assert_clear_refusal(stderr: str, allowed: list[str]) -> None:
    """One line ``fem-mooring: error: FIELD: message`` with FIELD rooted in ``allowed``."""
    assert "Traceback" not in stderr
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, stderr
    m = re.fullmatch(r"fem-mooring: error: (.+?): (.+)", lines[0])
    assert m, lines[0]
    field = m.group(1)
    assert any(field == r or field.startswith((r + ".", r + "[", r + " ")) for r in allowed), (
        f"field {field!r} names nothing in the scene: {lines[0]}"
    )


@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_mutated_scene_file_is_accepted_or_refused_cleanly(example):
    text, sets = example
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "scene.toml"
        path.write_bytes(text)
        argv = ["check", str(path)] + [a for s in sets for a in ("--set", s)]
        code, stderr = run_main(argv)
    assert code in (0, 2), (code, stderr)
    event(f"exit code {code}")
    if code == 2:
        try:
            data = tomllib.loads(text.decode())
        except (UnicodeDecodeError, tomllib.TOMLDecodeError):
            data = {}
        keys = [str(k) for k in data] + [repr(str(k)) for k in data]
        roots = [s.split("=", 1)[0] for s in sets] + sets
        assert_clear_refusal(stderr, TOP + keys + roots + [str(path)])


BAD = [
    (["--set", "lines.0.length=-5"], "lines[0].length"),
    (["--set", "environment.rho=nan"], "environment.rho"),
    (["--set", 'time.ts_type="rk4x"'], "time.ts_type"),
    (["--set", "materials.polyester.density=1362e3"], "materials.polyester.density"),
]


def test_command_exit_codes_end_to_end(tmp_path):
    """The real command: exit 0 for a valid scene, 2 and one line for bad ones."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}

    def run(*args):
        cmd = [sys.executable, "-m", "fem_mooring", "check", str(CASES / NAMES[0]), *args]
        return subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=120)

    ok = run()
    assert ok.returncode == 0 and "ok" in ok.stdout, ok.stderr[-2000:]
    assert "Traceback" not in ok.stderr
    for args, field in BAD:
        p = run(*args)
        assert p.returncode == 2, (args, p.stderr[-2000:])
        assert_clear_refusal(p.stderr, [field])
    garbage = tmp_path / "garbage.toml"
    garbage.write_bytes(b"name = \xff\xfe\n")
    p = subprocess.run(
        [sys.executable, "-m", "fem_mooring", "check", str(garbage)],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert p.returncode == 2
    assert_clear_refusal(p.stderr, [str(garbage)])


# ------------------------------------------------------------ PETSc options fuzz ------
PETSC_EXAMPLES = int(os.environ.get("FEM_MOORING_PETSC_FUZZ_EXAMPLES", "60"))  # 500: the hunt
TS_TYPES = (
    "ssp rk euler bdf theta beuler cn alpha rosw glle eimex arkimex alpha2 basicsymplectic "
    "discgrad glee mimex mprk pseudo python radau5 sundials foo"
).split()
PETSC_NAMES = {
    "ts_type": TS_TYPES,
    "ts_ssp_type": ["rks2", "rks3", "rk104", "foo"],
    "ts_rk_type": ["1fe", "2a", "3", "3bs", "4", "5dp", "5bs", "8vr", "foo"],
    "ts_adapt_type": ["none", "basic", "dsp", "cfl", "glee", "history", "foo"],
    "ts_ssp_nstages": None,
    "ts_bdf_order": None,
    "ts_theta_theta": None,
    "ts_dt": None,
    "ts_rtol": None,
    "ts_atol": None,
    "ts_adapt_dt_min": None,
    "ts_adapt_dt_max": None,
    "ts_max_snes_failures": None,
    "ts_max_reject": None,
    "snes_rtol": None,
    "snes_max_it": None,
    "ksp_type": ["preonly", "gmres", "cg", "foo"],
    "pc_type": ["lu", "ilu", "jacobi", "none", "foo"],
    "static_snes_rtol": None,
    "static_snes_linesearch_type": ["bt", "basic", "l2", "foo"],
    "ts_monitor": [""],
    "ts_tyoe": ["bdf"],  # typos and names PETSc does not know
    "ts_ssp_nstage": ["4"],
    "snes_rtoll": ["1e-8"],
}
NUMBERS = ["0", "-1", "1", "2", "3", "4", "5", "9", "16", "64", "1e-3", "0.5", "-1e-3",
           "1e300", "1e-300", "nan", "inf", "-inf", "abc", "2.5", "100000"]  # fmt: skip


@st.composite
def petsc_options(draw):
    """(argv tail, --set items): PETSc options on the command line or in time.petsc."""
    argv, sets = [], []
    for _ in range(draw(st.integers(1, 4))):
        name = draw(st.one_of(st.sampled_from(sorted(PETSC_NAMES)), st.from_regex(
            r"(ts|snes|ksp|pc)_[a-z]{1,8}", fullmatch=True)))  # fmt: skip
        pool = PETSC_NAMES.get(name) or NUMBERS
        value = draw(st.one_of(st.sampled_from(pool), st.sampled_from(NUMBERS)))
        if draw(st.booleans()):
            argv += [f"-{name}"] + ([value] if value else [])
        else:
            sets.append(f"time.petsc.{name}=" + (value if _number(value) else f'"{value}"'))
    return argv, sets


def _number(text: str) -> bool:
    try:
        float(text)  # nan and inf too: TOML has them
    except ValueError:
        return False
    return True


def assert_option_refusal(stderr: str) -> None:
    """One line ``fem-mooring: error: FIELD: message``, FIELD an option or a time field."""
    assert "Traceback" not in stderr, stderr
    lines = [ln for ln in stderr.splitlines() if ln.strip() and "warning:" not in ln]
    assert len(lines) == 1, stderr
    m = re.fullmatch(r"fem-mooring: error: (.+?): (.+)", lines[0])
    assert m, lines[0]
    assert m.group(1).startswith(("-", "time.", "PETSc options")), lines[0]


@settings(max_examples=PETSC_EXAMPLES, deadline=None, suppress_health_check=list(HealthCheck))
@given(petsc_options(), st.sampled_from(NAMES[:2]), st.booleans())
def test_fuzzed_petsc_options_are_accepted_or_refused_cleanly(example, name, allow):
    """``check --no-build`` (the same validation as ``run``): exit 0 or 2, one line."""
    argv, sets = example
    extra = ["--allow-unused-options"] if allow else []
    args = ["check", str(CASES / name), "--no-build", *extra]
    code, stderr = run_main(args + [a for s in sets for a in ("--set", s)] + argv)
    assert code in (0, 2), (code, stderr)
    event(f"exit code {code}")
    if code == 2:
        assert_option_refusal(stderr)
    else:
        assert "Traceback" not in stderr
