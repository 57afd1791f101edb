"""``fem-mooring import moordyn``: MoorDyn v2 input files read into scenes through the one
mapping the writer (verification/peer_moordyn.py) uses (no MoorDyn needed)."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fem_mooring import moordyn_import as mi
from fem_mooring import moordyn_map as mdmap
from fem_mooring import scene as scene_mod
from tests.helpers import CASES, ROOT, cli_env
from verification import peer_moordyn as pm

DATA = ROOT / "tests" / "data" / "moordyn"
GOOD = ("leg.dat", "taut.dat", "catenary.dat")


def _convert(src: Path, out: Path, *args: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "fem_mooring", "import", "moordyn", str(src), "--out", str(out)]
    return subprocess.run([*cmd, *args], capture_output=True, text=True, env=cli_env())


def _scene_of(tmp_path: Path, src: Path, degree: int = 4) -> scene_mod.Scene:
    text, _ = mi.convert(src, degree)
    out = tmp_path / (src.stem + ".toml")
    mi.write_atomic(out, text)
    return scene_mod.load(out)


def _written(sc, tmp_path: Path) -> Path:
    d = tmp_path / "md"
    d.mkdir(exist_ok=True)
    path, _ = pm.input_file(sc, pm.scene_segments(sc), 2e-3, d, "RK2")
    return path


@pytest.mark.parametrize("case", ["leg_D0_cyclic", "line2_cyclic"])
@pytest.mark.parametrize("sets", [[], ["discretisation.degree=2"]])
def test_round_trip_of_the_cases(tmp_path, case, sets):
    """scene → MoorDyn file → scene: every mapped field comes back."""
    sc = scene_mod.load(CASES / f"{case}.toml", sets)
    back = _scene_of(tmp_path, _written(sc, tmp_path), sc.degree)
    assert back.degree == sc.degree
    e0, e1 = sc.environment, back.environment
    assert (e1.depth, e1.rho, e1.g) == (e0.depth, e0.rho, e0.g)
    assert len(back.lines) == len(sc.lines)
    for a, b in zip(sc.lines, back.lines, strict=True):
        assert (b.length, b.elements, b.gamma0, b.density) == (
            a.length,
            a.elements,
            a.gamma0,
            a.density,
        )
        assert b.law.coefficients == a.law.coefficients
        assert b.law.damping == a.law.damping
        assert set(b.terms) == set(a.terms)
        # one MoorDyn diameter: the forces per length come back (to the 8 written digits)
        for key, power in (("cdn", 1), ("cdt", 1)):
            fa = a.terms["drag"][key] * a.diameter**power
            assert b.terms["drag"][key] * b.diameter**power == pytest.approx(fa, rel=1e-7)
        ca = a.terms["added_mass"]["cmn"] * a.diameter**2
        assert b.terms["added_mass"]["cmn"] * b.diameter**2 == pytest.approx(ca, rel=1e-7)
        for ea, eb in ((a.start, b.start), (a.end, b.end)):
            assert (eb.body is None) == (getattr(ea, "body", None) is None)
            np.testing.assert_array_equal(eb.position, ea.position)  # a motion: its r(0)
    for ba, bb in zip(sc.bodies, back.bodies, strict=True):
        assert (bb.buoy, bb.model, bb.scales) == (ba.buoy, ba.model, ba.scales)
        assert bb.attachment_position == ba.attachment_position


def test_round_trip_file_scene_file_is_the_same_text(tmp_path):
    """MoorDyn file → scene → MoorDyn file: the same rows and tables (the coupled point,
    read as a fixed end, given its circle again)."""
    sets = ["bodies.0.scale_cd1=1.25", "bodies.0.scale_cm2=0.75"]
    sc = scene_mod.load(CASES / "leg_D0_cyclic.toml", sets)
    first = _written(sc, tmp_path)
    text, _ = mi.convert(first)
    out = tmp_path / "back.toml"
    out.write_text(text)
    circle = sc.raw["lines"][1]["end"]
    inline = "{" + ", ".join(f"{k} = {mi._val(v)}" for k, v in circle.items()) + "}"
    back = scene_mod.load(out, [f"lines.1.end={inline}"])
    assert back.bodies[0].scales == sc.bodies[0].scales
    (tmp_path / "again").mkdir()
    again = _written(back, tmp_path / "again")
    lines0, lines1 = first.read_text().splitlines(), again.read_text().splitlines()
    assert lines1[2:] == lines0[2:]  # line 2 is the title, with the scene's name
    for table in ("type1_law.txt", "type2_law.txt"):
        assert (again.parent / table).read_text() == (first.parent / table).read_text()


@pytest.mark.parametrize("name", GOOD)
def test_every_converted_file_loads(tmp_path, name):
    r = _convert(DATA / name, tmp_path / "scene.toml")
    assert r.returncode == 0, r.stderr
    sc = scene_mod.load(tmp_path / "scene.toml")
    assert sc.lines
    text = (tmp_path / "scene.toml").read_text()
    assert all("#" in ln for ln in text.splitlines() if " = " in ln)  # a comment per field


def test_catenary_options_damping_ratio_free_end(tmp_path):
    sc = _scene_of(tmp_path, DATA / "catenary.dat")
    env = sc.environment
    assert env.g == mdmap.DEFAULTS["g"] and env.rho == 1025.0 and env.depth == 90.0
    chain, short, rope = sc.lines
    assert all("seabed" in ln.terms for ln in sc.lines)
    assert chain.terms["seabed"]["stiffness"] == 3e6
    # BA = -0.8: xi = zeta (L/N) sqrt(EA w), MoorDyn's Line::setup, per line
    for ln, (L, N) in ((chain, (700.0, 28)), (short, (30.0, 6))):
        xi = 0.8 * L / N * math.sqrt(1e8 * 126.0)
        assert ln.law.damping == pytest.approx(xi, rel=1e-12)
    assert (chain.elements, short.elements, rope.elements) == (7, 2, 3)  # ceil(N / 4)
    assert short.end.kind == "free"
    assert "added_mass" not in rope.terms  # Ca = 0
    text = (tmp_path / "catenary.toml").read_text()
    for option in ("dtM", "tScheme", "TmaxIC", "CdScaleIC", "threshIC", "dtIC", "FairTen1"):
        assert f"# not used: {option}" in text or f"channel {option}" in text


def test_taut_wire_builds(tmp_path):
    from fem_mooring.runner import check_scene

    sc = _scene_of(tmp_path, DATA / "taut.dat", degree=2)
    (ln,) = sc.lines
    assert ln.elements == 4 and ln.law.coefficients == (2e8,) and ln.end.kind == "fixed"
    prep = check_scene(sc)
    assert prep.system.degree == 2


def test_polynomial_tables_read_back_exactly_and_kinks_are_refused():
    law = scene_mod.load(CASES / "line2_cyclic.toml").lines[0].law
    rows = mdmap.law_table(law).splitlines()[3:]
    eps, T = np.array([[float(x) for x in r.split()] for r in rows]).T
    coeffs, _, _ = mdmap.polynomial_of_table(eps, T)
    assert tuple(coeffs) == law.coefficients
    T[10] *= 1.0 + 1e-6  # one point off the polynomial
    assert mdmap.polynomial_of_table(eps, T)[0] is None


def test_segments_and_elements_are_one_rule():
    for elements, degree in ((5, 4), (10, 1), (3, 7)):
        n = mdmap.segments_of(elements, degree)
        assert mdmap.elements_of(n, degree) == (elements, None)
    assert mdmap.elements_of(6, 4)[0] == 2


@pytest.mark.parametrize(
    "name, expected",
    [
        (
            "bad_malformed.dat",
            [
                ":6: malformed LINE TYPES row 'wire 0.05 12.5 2.0e8 0 0 1.2'",
                ":11: malformed POINTS row '2 Vessel 30 zero -10 0 0 0 0': Y 'zero'",
            ],
        ),
        (
            "bad_unsupported.dat",
            [
                ":6: unsupported: line type stiff: EI",
                ":15: unsupported: body 1 is 'Coupled'",
                ":19: unsupported: Rod 1 attached 'Fixed'",
                ":24: unsupported: free point 2 joins 2 lines",
                ":33: unsupported: option WaveKin = 1",
            ],
        ),
        ("bad_table.dat", [":6: unsupported: EA table kinked_law.txt is not a polynomial"]),
    ],
)
def test_bad_files_one_line_each_exit_2_nothing_written(tmp_path, name, expected):
    out = tmp_path / "scene.toml"
    out.write_text("# an earlier scene\n")
    r = _convert(DATA / name, out)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == len(expected), r.stderr
    for line, want in zip(lines, expected, strict=True):
        assert line.startswith(f"fem-mooring: error: {DATA / name}") and want in line
    assert out.read_text() == "# an earlier scene\n"
    assert [p.name for p in tmp_path.iterdir()] == ["scene.toml"]


def test_unmatched_body_is_refused(tmp_path):
    text = (DATA / "leg.dat").read_text().replace(" 2900 0 ", " 2950 0 ", 1)
    (tmp_path / "leg.dat").write_text(text)
    for t in ("type1_law.txt", "type2_law.txt"):
        (tmp_path / t).write_text((DATA / t).read_text())
    with pytest.raises(mi.MoorDynRefused, match="none of the buoys D0, D1, D2"):
        mi.convert(tmp_path / "leg.dat")
