"""Scene validation: every bad input gets one clear error naming the field."""

import subprocess
import sys

import pytest
import tomllib

from fem_mooring.errors import SceneError
from fem_mooring.scene import apply_overrides, load, parse
from tests.helpers import CASES, cli_env

BASE = tomllib.loads((CASES / "line2_cyclic.toml").read_text())


def bad(sets, field):
    with pytest.raises(SceneError) as err:
        parse(apply_overrides(BASE, sets))
    assert err.value.field == field, str(err.value)
    return str(err.value)


def test_default_case_loads_with_units_and_terms():
    sc = load(CASES / "line2_cyclic.toml")
    (ln,) = sc.lines
    assert ln.length == 181.77 and ln.elements == 10 and sc.degree == 4
    assert set(ln.terms) == {"gravity", "added_mass", "drag"}  # only the listed physics
    assert ln.law.coefficients[1] < 0 and ln.law.damping == 2380.0


def test_overrides_by_index_and_name():
    sc = parse(apply_overrides(BASE, ["lines.line2.elements=7", "time.t_end=3"]))
    assert sc.lines[0].elements == 7 and sc.time.t_end == 3.0


@pytest.mark.parametrize(
    "sets,field",
    [
        (["lines.0.length=0"], "lines[0].length"),
        (["lines.0.length=-5"], "lines[0].length"),
        (["lines.0.elements=0"], "lines[0].elements"),
        (["lines.0.elements=2.5"], "lines[0].elements"),
        (["discretisation.degree=0"], "discretisation.degree"),
        (["discretisation.degree=11"], "discretisation.degree"),
        (
            ['materials.polyester.law="linear"', "materials.polyester.damping=0"],
            "materials.polyester.coefficients",
        ),
        (["materials.polyester.gamma0=0"], "materials.polyester.gamma0"),
        (["materials.polyester.diameter=-0.1"], "materials.polyester.diameter"),
        (["materials.polyester.coefficients=[0.0, 1.0]"], "materials.polyester.coefficients[0]"),
        (['materials.polyester.law="hooke"'], "materials.polyester.law"),
        (['lines.0.terms=["tension", "magnetism"]'], "lines[0].terms"),
        (['lines.0.terms=["gravity"]'], "lines[0].terms"),
        (["lines.0.start.position=[200.0, 0.0, -5.0]"], "lines[0].end"),
        (["lines.0.length=100"], "lines[0].length"),
        (["lines.0.colour=1"], "lines[0].colour"),
        (["time.t_end=nan"], "time.t_end"),
        (["time.t_end=inf"], "time.t_end"),
        (['time.t_end="long"'], "time.t_end"),
        (["environment.depth=-1"], "environment.depth"),
        (["lines.0.start.position=[1.0, 2.0]"], "lines[0].start.position"),
        (["lines.0.start.position=[0.0, 0.0, -95.0]"], "lines[0].start"),
    ],
)
def test_bad_values_name_their_field(sets, field):
    bad(sets, field)


def test_linear_law_needs_ea_and_error_states_range():
    msg = bad(
        [
            'materials.polyester.law="linear"',
            "materials.polyester.damping=0",
            "materials.polyester.coefficients=0",
        ],
        "materials.polyester.coefficients",
    )
    assert "EA" in msg


def test_missing_time_table():
    data = {k: v for k, v in BASE.items() if k != "time"}
    with pytest.raises(SceneError, match="time: missing"):
        parse(data)


def test_malformed_toml(tmp_path):
    p = tmp_path / "broken.toml"
    p.write_text("[lines\nname = 1\n")
    with pytest.raises(SceneError, match="malformed TOML"):
        load(p)


def test_cli_bad_input_exits_2_without_traceback(tmp_path):
    cmd = [
        sys.executable,
        "-m",
        "fem_mooring",
        "run",
        str(CASES / "line2_cyclic.toml"),
        "--set",
        "lines.0.elements=-3",
        "--out",
        str(tmp_path / "o"),
    ]
    p = subprocess.run(
        cmd,
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=cli_env(),
    )
    assert p.returncode == 2
    assert "lines[0].elements" in p.stderr and "Traceback" not in p.stderr
    assert len([ln for ln in p.stderr.splitlines() if ln.startswith("fem-mooring")]) == 1


def test_resolution_guard_modes(tmp_path):
    """``[discretisation] resolution_guard`` is warn (default), stop or off; anything else
    is refused with the field named."""
    import pytest

    from fem_mooring.guards import front_mode

    base = (CASES / "line2_cyclic.toml").read_text()

    def load_scene_text(text):
        return parse(tomllib.loads(text))

    assert load_scene_text(base).resolution_guard == "warn"
    for mode in ("warn", "stop", "off"):
        text = base.replace("[discretisation]", f'[discretisation]\nresolution_guard = "{mode}"')
        assert load_scene_text(text).resolution_guard == mode
    bad = base.replace("[discretisation]", "[discretisation]\nresolution_guard = true")
    with pytest.raises(SceneError, match="discretisation.resolution_guard"):
        load_scene_text(bad)
    assert front_mode(True) == "stop" and front_mode(False) == "off"
    with pytest.raises(ValueError):
        front_mode("maybe")


@pytest.mark.parametrize("form", ["kirchhoff", "paper", "moordyn"])
def test_inertia_form_reaches_the_body(form):
    from fem_mooring.runner import build_bodies

    sc = load(CASES / "leg_D0_cyclic.toml", [f"bodies.0.inertia_form={form!r}"])
    (body,) = build_bodies(sc)
    assert body.inertia_form == form
    assert load(CASES / "leg_D0_cyclic.toml").bodies[0].inertia_form == "kirchhoff"


def test_bad_inertia_form_names_its_field():
    with pytest.raises(SceneError) as err:
        load(CASES / "leg_D0_cyclic.toml", ["bodies.0.inertia_form='euler'"])
    assert err.value.field == "bodies[0].inertia_form" and "kirchhoff" in str(err.value)
