"""Prescribed end motions (fem_mooring/motions.py), initial profiles (fem_mooring/initial.py)
and the tension components of the outputs: formulas, interpolation orders, scene errors."""

from __future__ import annotations

import numpy as np
import pytest
import tomllib

from fem_mooring import motions
from fem_mooring.errors import SceneError
from fem_mooring.initial import Mode, parse_initial
from fem_mooring.output import tension_components
from fem_mooring.scene import apply_overrides, load, parse
from tests.helpers import CASES

AXIAL = tomllib.loads((CASES / "axial_ramp.toml").read_text())
PLUCKED = tomllib.loads((CASES / "plucked_string.toml").read_text())


def derivative(m, t, h=1e-5):
    """Central difference of the position of motion m at t [m/s]."""
    return (m.position(t + h) - m.position(t - h)) / (2.0 * h)


ANALYTIC = [
    motions.Circle([1.0, 2.0, -3.0], 0.5, 5.0, ramp_periods=2.0, phase=0.3, direction=(1, 1, 0)),
    motions.Sine([0.0, 0.0, -5.0], [0.2, 0.0, 0.1], 4.0, phase=0.5, ramp_periods=1.0),
    motions.Ramp([0.0, 0.0, 0.0], [-1.0, 0.5, 0.0], duration=3.0, t_start=0.5, smoothing=0.4),
    motions.Step([0.0, 0.0, 0.0], [0.0, 0.0, 2.0], t_start=1.0, smoothing=0.7),
]


@pytest.mark.parametrize("m", ANALYTIC, ids=lambda m: m.name)
def test_velocity_is_the_derivative_of_the_position(m):
    """v_b = d r_b/dt at times inside and outside the ramps (central differences, 1e-5 s)."""
    for t in np.linspace(0.01, 9.0, 37):
        np.testing.assert_allclose(m.velocity(t), derivative(m, t), rtol=0, atol=1e-8)


@pytest.mark.parametrize("m", ANALYTIC, ids=lambda m: m.name)
def test_every_motion_starts_at_its_reference_at_rest(m):
    r, v = m(0.0)
    np.testing.assert_array_equal(r, m.reference)
    np.testing.assert_array_equal(v, np.zeros(3))


def test_analytic_forms():
    """Sine after its ramp, ramp and step end points, the circle's radius."""
    s = ANALYTIC[1]
    t = 6.3
    np.testing.assert_allclose(
        s.position(t), s.reference + s.amplitude * np.sin(2 * np.pi * t / 4.0 + 0.5), atol=1e-14
    )
    r = ANALYTIC[2]
    np.testing.assert_allclose(r.position(3.9), [-1.0, 0.5, 0.0], atol=1e-14)  # t0 + τ + w
    np.testing.assert_allclose(r.velocity(2.0), [-1.0 / 3.0, 0.5 / 3.0, 0.0], atol=1e-14)
    st = ANALYTIC[3]
    np.testing.assert_allclose(st.position(1.35), [0, 0, 1.0], atol=1e-14)  # half-way
    np.testing.assert_allclose(st.position(1.7), [0, 0, 2.0], atol=1e-14)
    c = ANALYTIC[0]
    for t in (10.0, 12.1, 17.7):  # after the ramp: on the circle of radius a
        assert abs(np.linalg.norm(c.position(t) - c.reference) - 0.5) < 1e-14


def sampled(m, dt, t_end=10.0, velocity=False):
    t = np.arange(0.0, t_end + 0.5 * dt, dt)
    rv = [m(tt) for tt in t]
    p = np.array([a for a, _ in rv])
    v = np.array([b for _, b in rv]) if velocity else None
    return t, p, v


@pytest.mark.parametrize("interp,orders", [("cubic", (4, 3)), ("hermite", (4, 3))])
def test_table_interpolation_orders(interp, orders):
    """A table sampled from a smooth motion (the circle without its ramp) converges at the
    stated order in position and velocity (max over [0.5, 9.5] s, spacing halved twice)."""
    m = motions.Circle([0.0, 0.0, -5.0], 0.5, 5.0, ramp_periods=0.0, phase=0.2)
    tq = np.linspace(0.5, 9.5, 601)
    errs = []
    for dt in (0.4, 0.2, 0.1):
        t, p, v = sampled(m, dt, velocity=interp == "hermite")
        tab = motions.Table(t, p, v, interp)
        ep = max(np.max(np.abs(tab.position(x) - m.position(x))) for x in tq)
        ev = max(np.max(np.abs(tab.velocity(x) - m.velocity(x))) for x in tq)
        errs.append((ep, ev))
    e = np.array(errs)
    observed = np.log2(e[:-1] / e[1:])
    for j, order in enumerate(orders):
        assert np.all(observed[:, j] > order - 0.3), (interp, observed)


def test_table_velocity_is_derivative_of_its_interpolant():
    m = motions.Circle([0.0, 0.0, 0.0], 0.5, 5.0, ramp_periods=0.0)
    t, p, _ = sampled(m, 0.25)
    tab = motions.Table(t, p, interpolation="cubic", ramp_time=1.0)
    for x in np.linspace(0.05, 9.9, 29):
        np.testing.assert_allclose(tab.velocity(x), derivative(tab, x), atol=1e-8)
    np.testing.assert_array_equal(tab.position(0.0), p[0])


def axial(sets):
    return parse(apply_overrides(AXIAL, sets))


def bad(sets, field, base=AXIAL, match=None):
    with pytest.raises(SceneError) as err:
        parse(apply_overrides(base, sets))
    assert err.value.field == field, str(err.value)
    if match:
        assert match in str(err.value), str(err.value)


START = "lines.0.start="
TABLE = '{type="motion", motion="table", '


@pytest.mark.parametrize(
    "sets,field,match",
    [
        ([START + '{type="motion"}'], "lines[0].start.motion", "allowed: circle, sine"),
        ([START + '{type="motion", motion="spiral"}'], "lines[0].start.motion", "allowed"),
        ([START + '{type="circle", motion="sine"}'], "lines[0].start.motion", None),
        (
            [START + '{type="motion", motion="sine", center=[0,0,0], amplitude=[1,0], period=2}'],
            "lines[0].start.amplitude",
            "3 numbers",
        ),
        (
            [
                START + '{type="motion", motion="sine", center=[0,0,0], amplitude=[1,0,0], '
                "period=-2}"
            ],
            "lines[0].start.period",
            "(0, 10000]",
        ),
        (
            [
                START + '{type="motion", motion="sine", center=[0,0,0], amplitude=[0.1,0,0], '
                "period=2, ramp_periods=1, ramp_time=1}"
            ],
            "lines[0].start.ramp_time",
            "not both",
        ),
        (
            [
                START + '{type="motion", motion="ramp", start=[0,0,0], displacement=[1,0,0], '
                "duration=1, smoothing=2}"
            ],
            "lines[0].start.smoothing",
            "[0, 1]",
        ),
        (
            [
                START + '{type="motion", motion="step", start=[0,0,0], displacement=[1,0,0], '
                "smoothing=0}"
            ],
            "lines[0].start.smoothing",
            "(0,",
        ),
        (
            [
                START + '{type="motion", motion="ramp", start=[0,0,0], displacement=[1,0,0], '
                "duration=1, wobble=2}"
            ],
            "lines[0].start.wobble",
            "unknown key",
        ),
        (
            [START + TABLE + "time=[0,1,2,3], x=[0,0,0,0], y=[0,0,0,0]}"],
            "lines[0].start",
            "missing column 'z'",
        ),
        (
            [START + TABLE + "time=[0,1,1,3], x=[0,0,0,0], y=[0,0,0,0], z=[0,0,0,0]}"],
            "lines[0].start",
            "increase strictly",
        ),
        (
            [START + TABLE + "time=[0,1,2,3], x=[0,nan,0,0], y=[0,0,0,0], z=[0,0,0,0]}"],
            "lines[0].start",
            "not finite",
        ),
        (
            [START + TABLE + "time=[0,1,2,3], x=[0,0,0], y=[0,0,0,0], z=[0,0,0,0]}"],
            "lines[0].start",
            "has 3 values",
        ),
        (
            [START + TABLE + "time=[0.5,1,2,3], x=[0,0,0,0], y=[0,0,0,0], z=[0,0,0,0]}"],
            "lines[0].start",
            "cover t = 0",
        ),
        (
            [START + TABLE + "time=[0,0.5,1,1.5], x=[0,0,0,0], y=[0,0,0,0], z=[0,0,0,0]}"],
            "lines[0].start.time",
            "before time.t_end = 2",
        ),
        (
            [
                START + TABLE + 'interpolation="hermite", '
                "time=[0,1,2,3], x=[0,0,0,0], y=[0,0,0,0], z=[0,0,0,0]}"
            ],
            "lines[0].start",
            "missing column 'vx'",
        ),
        (
            [START + TABLE + 'interpolation="quintic", time=[0,1,2,3]}'],
            "lines[0].start.interpolation",
            "allowed: cubic, hermite",
        ),
        ([START + TABLE + 'file="no_such.csv"}'], "lines[0].start.file", "cannot read"),
        (
            [START + '{type="motion", motion=[], amplitude=[0.1, 0, 0], period=1.0}'],
            "lines[0].start.motion",
            "not allowed",
        ),  # a motion name that is not a string (a fuzzed scene)
    ],
)
def test_bad_motions_name_their_field(sets, field, match):
    bad(sets, field, match=match)


def test_table_from_csv_relative_to_the_scene(tmp_path):
    m = motions.Circle([0.0, 0.0, 0.0], 0.05, 2.0, ramp_periods=1.0)
    t, p, v = sampled(m, 0.1, t_end=3.0, velocity=True)
    rows = ["time,x,y,z,vx,vy,vz"] + [
        ",".join(f"{c:.17g}" for c in (tt, *pp, *vv)) for tt, pp, vv in zip(t, p, v, strict=True)
    ]
    (tmp_path / "fair.csv").write_text("\n".join(rows) + "\n")
    text = (CASES / "axial_ramp.toml").read_text()
    (tmp_path / "s.toml").write_text(text)
    sc = load(
        tmp_path / "s.toml",
        [START + TABLE + 'file="fair.csv", interpolation="hermite"}'],
    )
    tab = sc.lines[0].start.motion
    assert isinstance(tab, motions.Table) and tab.interpolation == "hermite"
    np.testing.assert_allclose(tab.position(1.23), m.position(1.23), atol=1e-5)
    (tmp_path / "bad.csv").write_text("time,x,y,z\n0,0,0,0\n1,0,zero,0\n")
    with pytest.raises(SceneError, match="row 3, column y"):
        load(tmp_path / "s.toml", [START + TABLE + 'file="bad.csv"}'])


def test_circle_scenes_and_periods():
    """``type = "circle"`` and ``motion = "circle"`` give the same motion; a sine end
    supplies the period of ``time.periods``."""
    c = " center=[0.0,0.0,0.0], amplitude=0.05, period=2.0, ramp_periods=1.0}"
    a = axial([START + '{type="circle",' + c]).lines[0].start.motion
    b = axial([START + '{type="motion", motion="circle",' + c]).lines[0].start.motion
    for t in (0.0, 0.7, 1.9, 3.3):
        np.testing.assert_array_equal(a(t)[0], b(t)[0])
        np.testing.assert_array_equal(a(t)[1], b(t)[1])
    sine = '{type="motion", motion="sine", center=[0,0,0], amplitude=[0.01,0,0], period=0.5}'
    sc = parse(
        apply_overrides(
            {k: v for k, v in AXIAL.items() if k != "time"}, [START + sine, "time.periods=3"]
        )
    )
    assert sc.time.t_end == 1.5


def test_initial_mode_and_table():
    L = 10.0
    mode = Mode(0.2, 3, (0.0, 1.0, 0.0), L)
    s = np.linspace(0.0, L, 11)
    d, ds = mode(s)
    np.testing.assert_allclose(d[:, 1], 0.2 * np.sin(3 * np.pi * s / L), atol=1e-15)
    np.testing.assert_allclose(ds[:, 1], 0.2 * 3 * np.pi / L * np.cos(3 * np.pi * s / L))
    sq = np.linspace(0.0, L, 41)
    spec = parse_initial(
        {
            "displacement": {
                "s": list(sq),
                "x": [0.0] * 41,
                "y": list(mode(sq)[0][:, 1]),
                "z": [0.0] * 41,
            }
        },
        "lines[0].initial",
        L,
    )
    (prof,) = spec.displacement
    np.testing.assert_allclose(prof(s)[0], d, atol=2e-5)
    np.testing.assert_allclose(prof(s)[1], ds, atol=2e-3)


@pytest.mark.parametrize(
    "initial,field,match",
    [
        ({"displacement": {"mode": 0, "amplitude": 1, "direction": [0, 1, 0]}}, ".mode", "[1, "),
        ({"displacement": {"mode": 1, "amplitude": 1, "direction": [0, 0, 0]}}, ".direction", ""),
        ({"displacement": {"mode": 1, "amplitude": 1, "direction": [0, 1]}}, ".direction", "3"),
        ({"velocity": {"mode": 1, "amplitude": "big", "direction": [0, 1, 0]}}, ".amplitude", ""),
        ({"spin": 1}, ".spin", "unknown key"),
        ({"displacement": {"s": [0, 5], "x": [0, 0], "y": [0, 1], "z": [0, 0]}}, "", "[0, 10]"),
        (
            {"displacement": {"s": [0, 5, 10], "x": [0, 0, 0], "y": [0, 1, 1], "z": [0, 0, 0]}},
            ".displacement",
            "vanish at the held end",
        ),
        ({"displacement": {"s": [0, 5, 10], "x": [0, 0, 0], "y": [0, 1, 0]}}, "", "'z'"),
    ],
)
def test_bad_initial_names_its_field(initial, field, match):
    data = apply_overrides(PLUCKED, [])
    data["lines"][0]["initial"] = initial
    with pytest.raises(SceneError) as err:
        parse(data)
    f = err.value.field
    assert f.startswith("lines[0].initial") and f.endswith(field), str(err.value)
    assert match in str(err.value)


def test_tension_components():
    v = np.array([[3.0, 4.0, -2.0], [0.0, 0.0, 5.0]])
    parts = tension_components(v)
    np.testing.assert_array_equal(parts["horizontal"], [5.0, 0.0])
    np.testing.assert_array_equal(parts["vertical"], [-2.0, 5.0])


@pytest.mark.parametrize("case", sorted(p.name for p in CASES.glob("*.toml")))
def test_every_case_loads(case):
    """Every scene in cases/ validates (tables found relative to the scene file)."""
    sc = load(CASES / case)
    assert sc.lines and sc.time.t_end > 0.0


def test_example_motions_in_cases():
    track = load(CASES / "line2_track.toml").lines[0].end.motion
    assert isinstance(track, motions.Table) and track.ramp_time == 10.0
    np.testing.assert_allclose(track.position(0.0), [200.0, 0.0, -5.0])
    surge = load(CASES / "line2_surge.toml")
    assert isinstance(surge.lines[0].end.motion, motions.Sine) and surge.time.t_end == 50.0


def test_every_motion_takes_a_ramp():
    """``ramp_time`` [s] on a step, a ramp and a table: ρ(t) d(t) with the cosine ramp."""
    step = {"type": "motion", "motion": "step", "start": [0, 0, 0], "displacement": [0, 0, 1],
            "t_start": 0.0, "smoothing": 0.5, "ramp_time": 2.0}  # fmt: skip
    m = motions.parse_motion(step, "lines[0].start")
    rho = motions.cosine_ramp(1.0, 2.0)[0]
    np.testing.assert_allclose(m.position(1.0), rho * np.array([0, 0, 1.0]), atol=1e-15)
    np.testing.assert_allclose(m.velocity(1.0), derivative(m, 1.0), atol=1e-8)
    ramp = {"type": "motion", "motion": "ramp", "start": [0, 0, 0], "displacement": [1, 0, 0],
            "duration": 2.0, "ramp_time": 1.0}  # fmt: skip
    assert motions.parse_motion(ramp, "e").ramp_time == 1.0
    with pytest.raises(SceneError, match="e.ramp_periods: unknown key"):
        motions.parse_motion({**ramp, "ramp_periods": 1}, "e")
