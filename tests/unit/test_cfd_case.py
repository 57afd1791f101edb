"""The CFD case generator, the trajectory table and the output readers (no OpenFOAM)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from buoy.quaternion import from_axis_angle, rotation_matrix
from fem_mooring.cfd import case, coefficients, driver, mesh, results, stl, trajectory
from fem_mooring.cfd.options import MESH_LEVELS, CaseOptions
from fem_mooring.errors import SceneError
from tests.helpers import cli_env


@pytest.mark.parametrize(
    "field, value",
    [
        ("buoy", "D9"),
        ("mesh", "M4"),
        ("max_co", 0.0),
        ("max_co", math.nan),
        ("rho", "water"),
        ("n_outer", 2.5),
        ("layer_expansion", 3.0),
        ("end_time", -1.0),
        ("lateral", 1.0),
        ("layer_expansion", 1.0),
        ("speed", 0.0),
        ("yplus", 0.5),
    ],
)
def test_an_option_out_of_range_names_the_field_and_its_range(field, value):
    with pytest.raises(SceneError) as exc:
        CaseOptions(**{field: value})
    assert str(exc.value).startswith(f"cfd.{field}: must ")


def test_an_unknown_option_is_refused_with_the_known_ones():
    with pytest.raises(SceneError, match=r"cfd.max_cfl: unknown option; known: .*max_co"):
        CaseOptions.from_mapping({"max_cfl": 1})


def _random_states(n: int, seed: int = 3) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.01, 0.03, n))
    states = np.zeros((n, 13))
    states[:, :3] = rng.normal(size=3) * 20 + np.cumsum(rng.normal(size=(n, 3)) * 0.05, axis=0)
    for k in range(n):
        axis = rng.normal(size=3)
        states[k, 3:7] = from_axis_angle(axis / np.linalg.norm(axis), rng.uniform(-1.2, 1.2))
    return t, states


def test_euler_angles_rebuild_the_rotation():
    _, s = _random_states(50)
    for b in s[:, 3:7]:
        q = rotation_matrix(b).T
        assert np.allclose(trajectory.from_euler_xyz(trajectory.euler_xyz(q)), q, atol=1e-13)


def test_the_table_round_trip_is_exact_to_its_precision():
    """results.h5 body states -> table -> the mesh motion of every body point."""
    t, s = _random_states(200)
    traj = trajectory.from_body_states(t, s)
    back = trajectory.read_table_text(trajectory.format_table(traj))
    tol = 10.0 ** (1 - trajectory.TABLE_DIGITS)
    assert np.allclose(back.time, t - t[0], rtol=tol, atol=tol)
    body_points = np.random.default_rng(1).normal(size=(20, 3))  # body frame [m]
    start = body_points @ rotation_matrix(s[0, 3:7])  # R^T q: inertial, relative to O(t0)
    for k in range(len(t)):
        expected = s[k, :3] + body_points @ rotation_matrix(s[k, 3:7])  # O + R^T q
        moved = s[0, :3] + trajectory.transform_points(back, k, start)
        assert np.allclose(moved, expected, rtol=0, atol=50 * tol * (1 + np.abs(s[k, :3]).max()))


def test_a_window_of_a_run_starts_at_zero_and_at_rest_relative():
    t, s = _random_states(100)
    traj = trajectory.from_body_states(t, s, window=(t[40], t[80]))
    assert traj.time[0] == 0 and len(traj.time) == 41
    assert np.allclose(traj.rotation[0], np.eye(3)) and np.allclose(traj.displacement[0], 0)
    assert np.allclose(traj.attitude0, rotation_matrix(s[40, 3:7]).T)


def test_the_sinusoid_starts_from_rest_and_reaches_its_amplitude():
    tr = trajectory.sinusoid(0.3, 4.0, 3.0)
    v, _ = coefficients.kinematics(tr, 0, np.array([0.0]))
    assert abs(v[0]) < 1e-3 and tr.amplitude == pytest.approx(0.3, rel=1e-3)


def test_the_stl_is_closed_and_outward():
    n, d, h = 64, 2.1, 2.4
    tris = stl.cylinder_triangles(d, h, n)
    polygon = 0.5 * n * (d / 2) ** 2 * math.sin(2 * math.pi / n)
    assert stl.volume(tris) == pytest.approx(polygon * h, rel=1e-12)
    assert stl.to_stl(tris).count("facet normal") == len(tris) == 4 * n


@pytest.mark.parametrize("level", sorted(MESH_LEVELS))
def test_the_domain_is_sized_from_the_motion_and_the_body(level):
    opts = CaseOptions(mesh=level, amplitude=1.5)
    dom = mesh.domain(opts)
    d = opts.cylinder.diameter
    assert dom.upper[0] >= 1.5 + 6 * d and dom.upper[1] >= 4.5 * d and dom.upper[2] >= 4.5 * d
    assert np.allclose(dom.size / np.array(dom.cells), MESH_LEVELS[level].cell)
    assert dom.blockage(d * opts.cylinder.height) < 0.02


def test_a_slender_buoys_box_is_as_tall_as_its_height_asks():
    """D2 (h = 3.9 D): the box reaches 4.5 h/2 vertically, not 4.5 D (blockage 4.8 % →
    2.5 % on M1); D0 (h/2 < D) keeps 4.5 D."""
    d2 = CaseOptions(buoy="D2", mesh="M1", amplitude=1.5)
    dom = mesh.domain(d2)
    cyl = d2.cylinder
    assert dom.upper[2] >= 4.5 * 0.5 * cyl.height > 4.5 * cyl.diameter
    assert dom.upper[1] < 4.5 * cyl.diameter + MESH_LEVELS["M1"].cell
    assert dom.blockage(cyl.diameter * cyl.height) < 0.03
    d0 = CaseOptions(buoy="D0", mesh="M1", amplitude=1.5)
    assert mesh.domain(d0).upper[2] < 4.5 * d0.cylinder.diameter + MESH_LEVELS["M1"].cell


def test_the_skin_friction_is_the_turbulent_flat_plates():
    """Schlichting's fit against the 1/7-power law c_f = 0.027 Re^(-1/7) (F. M. White,
    *Fluid Mechanics*, the turbulent flat plate), two independent estimates of the same
    plate that agree to a few per cent where both hold."""
    for re_x in (1e6, 3e6, 1e7):
        assert mesh.skin_friction(re_x) == pytest.approx(0.027 * re_x ** (-1 / 7), rel=0.06)
    assert mesh.skin_friction(1e5) > mesh.skin_friction(1e6) > mesh.skin_friction(1e7)


def _estimated_yplus(opts, first):
    """y+ at the first cell centre: u_tau (first / 2) / nu, u_tau = U sqrt(c_f / 2)."""
    u = opts.speed
    cf = mesh.skin_friction(u * opts.cylinder.diameter / opts.nu)
    return u * math.sqrt(cf / 2) * 0.5 * first / opts.nu


@pytest.mark.parametrize("level", ["M1", "M2", "M3"])
@pytest.mark.parametrize("speed", [0.3, 2.0, 3.0])
def test_the_layers_put_the_first_cell_at_the_target_yplus(level, speed):
    opts = CaseOptions(mesh=level, speed=speed, yplus=100.0)
    spec = mesh.layer_spec(opts)
    r, t_f = opts.layer_expansion, mesh.FINAL_LAYER_FRACTION * MESH_LEVELS[level].body_cell
    yp = _estimated_yplus(opts, spec.first)
    assert 100.0 / r < yp <= 100.0 * (1 + 1e-9) and spec.yplus == pytest.approx(yp)
    assert spec.first * r ** (spec.layers - 1) == pytest.approx(t_f)  # reaches the cells
    assert spec.total == pytest.approx(sum(spec.first * r**k for k in range(spec.layers)))
    assert spec.layers >= MESH_LEVELS[level].layers


def test_faster_motions_get_thinner_first_layers_and_more_of_them():
    specs = [mesh.layer_spec(CaseOptions(speed=u)) for u in (0.2, 0.5, 1.0, 2.0, 4.0)]
    firsts, counts = [s.first for s in specs], [s.layers for s in specs]
    assert all(a > b for a, b in zip(firsts, firsts[1:]))
    assert all(a <= b for a, b in zip(counts, counts[1:])) and counts[-1] > counts[0]


def test_a_slow_motion_keeps_the_levels_least_layer_count_below_the_target():
    opts = CaseOptions(mesh="M1", speed=0.05, yplus=100.0)  # the towing study's speed
    spec = mesh.layer_spec(opts)
    assert spec.layers == MESH_LEVELS["M1"].layers
    assert _estimated_yplus(opts, spec.first) < 100.0
    assert mesh.layer_spec(CaseOptions(mesh="tiny", speed=2.0)) is None


def test_a_target_that_needs_too_many_layers_is_one_error_with_the_range():
    with pytest.raises(SceneError) as exc:
        mesh.layer_spec(CaseOptions(mesh="M1", speed=3.0, yplus=1.0))
    text = str(exc.value)
    assert text.startswith("cfd.yplus: must be in [") and "M1" in text and "\n" not in text
    lowest = float(text.split("[")[1].split(",")[0])
    assert mesh.layer_spec(CaseOptions(mesh="M1", speed=3.0, yplus=lowest * 1.01)).layers <= 30


def test_the_snappy_dict_asks_for_the_sized_layers(tmp_path):
    opts = CaseOptions(mesh="M1", speed=2.0, end_time=10.0, amplitude=0.25)
    spec = mesh.layer_spec(opts)
    ctl = mesh.snappy_dict(opts, mesh.domain(opts))["addLayersControls"]
    assert ctl["relativeSizes"] is False and ctl["expansionRatio"] == opts.layer_expansion
    assert ctl["layers"]["buoy"]["nSurfaceLayers"] == spec.layers
    assert ctl["firstLayerThickness"] == pytest.approx(spec.first)
    case.write_case(tmp_path / "c", opts, trajectory.sinusoid(0.25, 5.0, 2.0))
    text = (tmp_path / "c/system/snappyHexMeshDict").read_text()
    assert f"nSurfaceLayers   {spec.layers};" in text and "relativeSizes    off;" in text


def test_the_largest_speed_adds_the_rims_rotation_to_the_centres_speed():
    a, period = 0.25, 5.0
    surge = trajectory.sinusoid(a, period, 4.0, dt=period / 400)
    assert surge.largest_speed(1.6) == pytest.approx(2 * math.pi * a / period, rel=2e-3)
    t = np.linspace(0.0, 4.0, 801)
    rate = 0.3  # [rad/s] about y, the centre at rest
    rot = np.array([trajectory.axis_rotation(1, rate * x) for x in t])
    spin = trajectory.Trajectory(t, np.zeros((len(t), 3)), rot, np.eye(3))
    assert spin.largest_speed(1.6) == pytest.approx(rate * 1.6, rel=1e-9)
    both = trajectory.Trajectory(t, np.column_stack([0.5 * t, 0 * t, 0 * t]), rot, np.eye(3))
    assert both.largest_speed(1.6) == pytest.approx(0.5 + rate * 1.6, rel=1e-9)
    opts = mesh.with_motion_speed(CaseOptions(), both)
    assert opts.speed == pytest.approx(0.5 + rate * mesh.reach(opts.cylinder), rel=1e-9)
    assert mesh.with_motion_speed(CaseOptions(speed=7.0), both, given=True).speed == 7.0


#: snappyHexMesh v1912's two layer tables (asked for, kept), from the log of a mesh M1 whose
#: layers were checked against the unrelaxed limits (docs/cfd.md).
_SNAPPY_LOG = """
Handling feature edges (angle < 130) ...

patch faces    layers avg thickness[m]
                     near-wall overall
----- -----    ------ --------- -------
buoy 1708     15     0.00143   0.239

Layer addition iteration 0
Extruding 1320 out of 1708 faces (77.28337236534%). Removed extrusion at 251 faces.

patch faces    layers   overall thickness
                       [m]       [%]
----- -----    ------   ---       ---
buoy 1708     1.32     0.0757    31.7

Layer mesh : cells:31840  faces:100953  points:37564
"""


def test_the_layers_kept_are_read_from_snappyhexmeshs_log(tmp_path):
    log = tmp_path / "log.snappyHexMesh"
    padded = "\n".join(x + "   " if x.startswith("buoy") else x for x in _SNAPPY_LOG.split("\n"))
    log.write_text(padded)  # snappyHexMesh pads its rows with blanks
    got = results.read_layers(log)
    assert got["requested"] == 15 and got["faces"] == 1708 and got["layers"] == 1.32
    assert got["fraction"] == pytest.approx(1.32 / 15) and got["thickness_pct"] == 31.7
    assert got["first_m"] == 0.00143 and got["total_m"] == 0.239 and got["thickness_m"] == 0.0757
    assert results.read_layers(log, patch="other") is None
    log.write_text(_SNAPPY_LOG.split("Layer addition")[0])  # no layers kept yet
    assert results.read_layers(log) is None
    assert results.read_layers(tmp_path / "missing") is None


def test_a_mesh_that_lost_its_layers_is_not_solved(tmp_path):
    opts = CaseOptions(mesh="M1", speed=2.0)
    n = mesh.layer_spec(opts).layers
    full = {"requested": n, "layers": float(n), "fraction": 1.0}
    mesh.check_layers(opts, full)
    mesh.check_layers(CaseOptions(mesh="tiny"), None)  # no layers asked for
    for kept in ({**full, "layers": 0.0, "fraction": 0.0}, {**full, "fraction": 0.85}, None):
        with pytest.raises(mesh.LayerFailure, match="snappyHexMesh .* see log.snappyHexMesh"):
            mesh.check_layers(opts, kept)


def test_the_case_holds_every_file_and_refuses_a_short_trajectory(tmp_path):
    traj = trajectory.sinusoid(0.25, 5.0, 2.0)
    opts = CaseOptions(mesh="tiny", amplitude=0.25, end_time=10.0)
    meta = case.write_case(tmp_path / "c", opts, traj)
    for f in (
        "system/blockMeshDict",
        "system/snappyHexMeshDict",
        "system/controlDict",
        "system/fvSchemes",
        "system/fvSolution",
        "system/decomposeParDict",
        "constant/dynamicMeshDict",
        "constant/transportProperties",
        "constant/turbulenceProperties",
        "constant/triSurface/buoy.stl",
        "constant/6DoF.dat",
        "0.orig/U",
        "0.orig/p",
        "0.orig/k",
        "0.orig/omega",
        "0.orig/nut",
    ):
        assert (tmp_path / "c" / f).is_file(), f
    control = (tmp_path / "c/system/controlDict").read_text()
    assert "startFrom        latestTime;" in control and "endTime          10;" in control
    assert "kOmegaSST" in (tmp_path / "c/constant/turbulenceProperties").read_text()
    assert "method           simple;" in (tmp_path / "c/system/decomposeParDict").read_text()
    table = trajectory.read_table(tmp_path / "c/constant/6DoF.dat")
    assert np.allclose(table.displacement, traj.displacement, atol=1e-11)
    assert meta["blockage"] == pytest.approx(2.1 * opts.cylinder.height / (20 * 20))
    with pytest.raises(SceneError, match="cfd.end_time"):
        case.write_case(tmp_path / "d", CaseOptions(mesh="tiny", end_time=10.5), traj)


def test_a_run_folder_with_another_case_is_refused(tmp_path):
    traj = trajectory.sinusoid(0.25, 5.0, 2.0)
    driver.prepare(tmp_path / "c", CaseOptions(mesh="tiny", end_time=10.0), traj)
    driver.prepare(tmp_path / "c", CaseOptions(mesh="tiny", end_time=10.0), traj)  # resume
    with pytest.raises(SceneError, match="--out: .* holds a different case"):
        driver.prepare(tmp_path / "c", CaseOptions(mesh="tiny", end_time=9.0), traj)


def _dat(rows: np.ndarray) -> str:
    head = "# Force\n# CofR : (0 0 0)\n#\n# Time (total_x total_y total_z) (pressure) (viscous)\n"
    v = lambda r: "(" + " ".join(f"{x:.14e}" for x in r) + ")"  # noqa: E731
    return head + "".join(f"{r[0]:<22.10g}\t{v(r[1:4])}\t{v(r[4:7])}\t{v(r[7:10])}\n" for r in rows)


def test_restart_pieces_are_concatenated_each_time_once(tmp_path):
    t = np.round(np.arange(0, 2.0, 0.05) + 0.05, 10)
    rows = np.column_stack([t, np.random.default_rng(0).normal(size=(len(t), 9))])
    first, second = rows[t <= 1.5 + 1e-9], rows[t > 1.0 + 1e-9].copy()
    second[:, 1:] += 1e-3  # the redone steps after a restart from t = 1.0 differ slightly
    for t0, part, cut in (("0", first, True), ("1", second, False)):
        d = tmp_path / "postProcessing/forces" / t0
        d.mkdir(parents=True)
        text = _dat(part) + ("0.999 (1 2" if cut else "")  # a line cut by a kill
        (d / "force.dat").write_text(text)
        (d / "moment.dat").write_text(text)
    loads = results.read_loads(tmp_path)
    assert np.array_equal(loads.time, t)
    assert np.allclose(loads.force[t > 1.0 + 1e-9], second[:, 1:4], rtol=0, atol=1e-13)
    assert np.allclose(loads.viscous_force[t <= 1.0], first[first[:, 0] <= 1.0, 7:10], atol=1e-13)


def test_the_oscillation_fit_recovers_known_coefficients():
    traj = trajectory.sinusoid(0.4, 5.0, 4.0, dt=0.025)
    rho, vol, d, h, cm, cd = 1025.0, 8.4, 2.1, 2.4, 0.61, 0.9
    t = np.sort(np.random.default_rng(2).uniform(0, 20, 3000))
    v, a = coefficients.kinematics(traj, 0, t)
    f = -cm * rho * vol * a - 0.5 * rho * cd * d * h * np.abs(v) * v
    z = np.zeros((len(t), 3))
    loads = results.Loads(t, np.column_stack([f, z[:, :2]]), z, z, z)
    fit = coefficients.fit_oscillation(
        loads, traj, rho=rho, volume=vol, diameter=d, height=h, window=(10.0, 19.9)
    )
    assert fit.c_m == pytest.approx(cm, rel=1e-3) and fit.c_d == pytest.approx(cd, rel=2e-2)
    assert fit.r2 > 0.9999


def _cli(*args, **env):
    return subprocess.run(
        [sys.executable, "-m", "fem_mooring", "cfd", *args],
        capture_output=True,
        text=True,
        env=cli_env(**env),
        timeout=120,
    )


def test_cfd_case_writes_a_case_and_bad_input_is_one_line(tmp_path):
    r = _cli("case", "--surge", "0.25,5", "--mesh", "tiny", "--out", str(tmp_path / "c"))
    assert r.returncode == 0, r.stderr
    meta = json.loads((tmp_path / "c" / case.META).read_text())
    assert meta["options"]["end_time"] == 20.0 and meta["options"]["mesh"] == "tiny"
    for args, field in (
        (("--set", "max_co=-1"), "cfd.max_co"),
        (("--mesh", "M9"), "cfd.mesh"),
        (("--set", "maxco=1"), "cfd.maxco"),
        (("--cycles", "0"), "--cycles"),
    ):
        r = _cli("case", "--surge", "0.25,5", *args, "--out", str(tmp_path / "e"))
        assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
        assert r.stderr.startswith(f"fem-mooring: error: {field}: ")
    r = _cli("case", "--surge", "0.25", "--out", str(tmp_path / "e"))
    assert r.returncode == 2 and "--surge: must be A,T" in r.stderr
    assert not (tmp_path / "e").exists()


def test_cfd_run_without_openfoam_says_how_to_install_it(tmp_path):
    r = _cli(
        "run",
        "--surge",
        "0.25,5",
        "--mesh",
        "tiny",
        "--out",
        str(tmp_path / "c"),
        FEM_MOORING_FOAM_DIR=str(tmp_path / "none"),
    )
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    assert "apt-get install -y openfoam" in r.stderr


def test_the_body_frame_fit_recovers_the_four_coefficients_on_a_pitching_motion():
    """Loads made from the model on a surging, heaving and pitching motion."""
    t = np.linspace(0.0, 20.0, 801)
    w = 2 * np.pi / 5.0
    d = np.column_stack([1.2 * np.sin(w * t), 0.0 * t, 0.5 * np.sin(w * t + 0.7)])
    rot = np.array([trajectory.axis_rotation(1, 0.35 * np.sin(w * t_ + 0.3)) for t_ in t])
    att0 = trajectory.axis_rotation(1, 0.2)
    traj = trajectory.Trajectory(t, d, rot, att0)
    rho, vol, dia, h = 1025.0, 8.4, 2.1, 2.425
    c = {"c_m1": 0.66, "c_d1": 0.73, "c_m2": 0.57, "c_d2": 6.5}
    times = np.linspace(0.5, 19.5, 4000)
    att, v, a = coefficients.body_kinematics(traj, times)
    vp = np.linalg.norm(v[:, :2], axis=1)
    fb = np.zeros_like(v)
    for i in (0, 1):
        fb[:, i] = -c["c_m1"] * rho * vol * a[:, i] - 0.5 * rho * c["c_d1"] * dia * h * vp * v[:, i]
    area = np.pi * dia**2 / 4
    fb[:, 2] = (
        -c["c_m2"] * rho * vol * a[:, 2] - 0.5 * rho * c["c_d2"] * area * np.abs(v[:, 2]) * v[:, 2]
    )
    force = np.einsum("nij,nj->ni", att, fb)  # inertial components
    z = np.zeros_like(force)
    fit = coefficients.fit_body(
        results.Loads(times, force, z, z, z),
        traj,
        rho=rho,
        volume=vol,
        diameter=dia,
        height=h,
        window=(5.0, 19.0),
    )
    for k, v_ in c.items():
        assert getattr(fit, k) == pytest.approx(v_, rel=1e-3), k
    # the attitude of the body is the table's rotation applied to the first attitude
    assert np.allclose(
        att[0],
        trajectory.from_euler_xyz(
            np.radians(np.interp(times[0], t, traj.euler_deg[:, 1])) * np.array([0, 1, 0])
        )
        @ att0,
        atol=1e-6,
    )


def test_the_inverse_model_on_cfd_loads_recovers_the_coefficients(tmp_path):
    """Loads of the quad model with known C on a pitching, surging run, given as the
    forces object writes them (inertial, moment about the start position, time from the
    table's start): the fit in body components about the centre recovers C."""
    from fem_mooring.cfd.inverse import identify_cfd
    from tests.helpers import cfd_like_loads

    c = np.array([0.66, 0.57, 0.73, 6.5])  # Table 3, D0 quad (CFD fit)
    start = 10.0
    loads = cfd_like_loads(tmp_path, "quad", c, start)
    fit = identify_cfd(tmp_path, loads, start=start, window=(5.0, 20.0))
    got = np.array([fit["coefficients"][k] for k in ("C_M1", "C_M2", "C_D1", "C_D2")])
    assert np.allclose(got, c, rtol=1e-6)
    assert fit["window"] == pytest.approx((5.0, 20.0))
    # a table with a 1 s pre-roll: its times start 1 s earlier in the run, the moment is
    # still about the body's position where the motion begins (the mesh origin)
    pre = results.Loads(loads.time + 1.0, loads.force, loads.moment, loads.force, 0 * loads.force)
    fit = identify_cfd(tmp_path, pre, start=start - 1.0, window=(6.0, 21.0), origin_time=start)
    got = np.array([fit["coefficients"][k] for k in ("C_M1", "C_M2", "C_D1", "C_D2")])
    assert np.allclose(got, c, rtol=1e-6)
    wrong = identify_cfd(tmp_path, pre, start=start - 1.0, window=(6.0, 21.0))  # about t = 9 s
    off = np.array([wrong["coefficients"][k] for k in ("C_M1", "C_M2", "C_D1", "C_D2")])
    assert not np.allclose(off, c, rtol=1e-3)


def test_the_iteration_stops_at_the_fixed_point_of_a_contracting_reference(tmp_path):
    """A stand-in CFD whose identified coefficients move halfway towards C* each time: the
    change halves per iteration, so the count follows from tol; the leg receives the
    scale factors of the current coefficients."""
    from fem_mooring.cfd import iterate

    target = {"C_M1": 0.66, "C_M2": 0.57, "C_D1": 0.73, "C_D2": 6.5}
    seen = []

    def leg(scene, out, sets):
        seen.append(dict(s.split("=") for s in sets))
        return out / "results.h5"

    def cfd(h5, out):
        scales = seen[-1]
        now = {
            k: float(scales[f"bodies.0.{v}"]) * iterate.dnv("D0")[k]
            for k, v in iterate.SCALE_KEYS.items()
        }
        return {"inverse_quad": {"coefficients": {k: 0.5 * (now[k] + target[k]) for k in now}}}

    res = iterate.iterate(
        tmp_path / "leg.toml", tmp_path / "it", buoy="D0", cfd=cfd, leg=leg, tol=0.01, max_iter=20
    )
    first = max(abs(target[k] - v) / v for k, v in iterate.dnv("D0").items())  # C_D2: 0.9 -> 6.5
    assert res["converged"] and res["rows"][0]["change"] == pytest.approx(first / 2)
    for k, v in res["coefficients"].items():
        assert abs(v - target[k]) / target[k] < 0.02
    assert float(seen[0]["bodies.0.scale_cm1"]) == 1.0  # DNV first
    assert json.loads((tmp_path / "it" / "iterations.json").read_text())["iterations"] == len(seen)


def _reflecting(iterate, target, seen):
    """A stand-in CFD that returns the mirror image of its input about C*: the plain
    iteration oscillates between two points for ever, ω = 1/2 lands on C* in one step."""

    def leg(scene, out, sets):
        seen.append(dict(s.split("=") for s in sets))
        return out / "results.h5"

    def cfd(h5, out):
        now = {
            k: float(seen[-1][f"bodies.0.{v}"]) * iterate.dnv("D0")[k]
            for k, v in iterate.SCALE_KEYS.items()
        }
        return {"inverse_quad": {"coefficients": {k: 2 * target[k] - now[k] for k in now}}}

    return leg, cfd


def test_under_relaxation_settles_an_oscillating_iteration_and_resumes_from_its_record(
    tmp_path,
):
    from fem_mooring.cfd import iterate
    from fem_mooring.errors import SceneError

    target = {"C_M1": 0.66, "C_M2": 0.57, "C_D1": 0.73, "C_D2": 1.2}
    seen = []
    leg, cfd = _reflecting(iterate, target, seen)
    out = tmp_path / "it"
    plain = iterate.iterate(tmp_path / "l.toml", out, buoy="D0", cfd=cfd, leg=leg, max_iter=3)
    assert not plain["converged"] and len(seen) == 3
    assert plain["rows"][2]["coefficients_in"] == pytest.approx(iterate.dnv("D0"))
    # the rerun keeps the three recorded iterations and relaxes the step out of the third
    res = iterate.iterate(
        tmp_path / "l.toml", out, buoy="D0", cfd=cfd, leg=leg, max_iter=6, relax=0.5
    )
    assert len(seen) == 4 and res["converged"] and res["iterations"] == 4
    rows = json.loads((out / "iterations.json").read_text())["rows"]
    assert [r["relax"] for r in rows] == [1.0, 1.0, 0.5, 0.5]
    assert rows[3]["change"] < 1e-8
    assert rows[3]["coefficients_in"] == pytest.approx(target)
    assert json.loads((out / "it4" / "coefficients_in.json").read_text()) == pytest.approx(target)
    # a folder started with other coefficients is refused, naming it
    (out / "iterations.json").write_text(json.dumps({"rows": rows[:3]}))
    with pytest.raises(SceneError, match="it4 was started with other coefficients"):
        iterate.iterate(
            tmp_path / "l.toml", out, buoy="D0", cfd=cfd, leg=leg, max_iter=6, relax=0.25
        )
    with pytest.raises(SceneError, match="--relax"):
        iterate.iterate(tmp_path / "l.toml", out, buoy="D0", cfd=cfd, leg=leg, relax=1.5)


def test_yplus_rows_of_restarts_and_the_moment_about_the_moving_centre(tmp_path):
    for t0, rows in (
        ("0", [(0.5, 10, 300, 100), (1.0, 11, 310, 101)]),
        ("0.5", [(1.0, 12, 320, 102)]),
    ):
        d = tmp_path / "postProcessing/yPlus" / t0
        d.mkdir(parents=True)
        text = "# y+ ()\n# Time patch min max average\n"
        text += "".join(
            f"{r[0]}\tbuoy\t{r[1]}\t{r[2]}\t{r[3]}\n{r[0]}\tother\t1\t2\t3\n" for r in rows
        )
        (d / "yPlus.dat").write_text(text)
    yp = results.read_yplus(tmp_path)
    assert yp.tolist() == [[0.5, 10, 300, 100], [1.0, 12, 320, 102]]
    f = np.array([[0.0, 0.0, 10.0]])
    loads = results.Loads(np.array([0.0]), f, np.array([[1.0, 2.0, 3.0]]), f, 0 * f)
    # a force along z at (1, 0, 0): its moment about the origin is (0, -10, 0)
    assert np.allclose(loads.moment_about(np.array([[1.0, 0.0, 0.0]])), [[1.0, 12.0, 3.0]])


def test_a_rerun_from_the_same_start_time_supersedes_the_old_file(tmp_path):
    """A kill before the first write, then the same command: v1912 writes force_0.dat
    beside the stale force.dat of the killed run; only the new rows count."""
    import os

    d = tmp_path / "postProcessing/forces/0"
    d.mkdir(parents=True)
    t_old, t_new = np.array([0.001, 0.002, 0.003]), np.round(np.arange(1, 11) * 1e-3, 6)
    old = np.column_stack([t_old, np.full((3, 9), 7.0)])
    new = np.column_stack([t_new, np.arange(90.0).reshape(10, 9)])
    for name, rows in (("force", old), ("moment", old)):
        (d / f"{name}.dat").write_text(_dat(rows))
        os.utime(d / f"{name}.dat", (1e9, 1e9))
    for name, rows in (("force_0", new), ("moment_0", new)):
        (d / f"{name}.dat").write_text(_dat(rows))
    loads = results.read_loads(tmp_path)
    assert np.array_equal(loads.time, t_new) and np.array_equal(loads.force, new[:, 1:4])
    y = tmp_path / "postProcessing/yPlus/0"
    y.mkdir(parents=True)
    (y / "yPlus.dat").write_text("# y+ ()\n")
    (y / "yPlus_0.dat").write_text("# y+ ()\n1.5\tbuoy\t1\t2\t3\n")
    assert results.read_yplus(tmp_path).tolist() == [[1.5, 1, 2, 3]]


def test_leg_sets_reach_every_leg_run_before_the_scale_factors(tmp_path):
    from fem_mooring.cfd import iterate

    target = {"C_M1": 0.66, "C_M2": 0.57, "C_D1": 0.73, "C_D2": 1.2}
    seen = []
    leg, cfd = _reflecting(iterate, target, seen)
    raw = []

    def leg_raw(scene, out, sets):
        raw.append(list(sets))
        return leg(scene, out, [s for s in sets if s.startswith("bodies.0.scale")])

    iterate.iterate(
        tmp_path / "l.toml", tmp_path / "it", buoy="D0", cfd=cfd, leg=leg_raw, max_iter=2,
        leg_sets=["lines.line2.end.period=4"],
    )  # fmt: skip
    assert len(raw) == 2 and all(r[0] == "lines.line2.end.period=4" for r in raw)


def test_iterate_refuses_a_period_the_scene_does_not_have(tmp_path):
    import subprocess
    import sys

    from tests.helpers import CASES, cli_env

    cmd = [sys.executable, "-m", "fem_mooring", "cfd", "iterate", str(CASES / "leg_D0_cyclic.toml")]
    cmd += ["--period", "4", "--out", str(tmp_path / "it")]
    r = subprocess.run(cmd, capture_output=True, text=True, env=cli_env())
    assert r.returncode == 2, r.stderr[-2000:]
    assert "--period" in r.stderr and "lines.line2.end.period=4" in r.stderr
    assert "Traceback" not in r.stderr and not (tmp_path / "it").exists()


def test_iterate_refuses_a_buoy_the_scene_does_not_run(tmp_path):
    """--buoy D2 on the D0 leg would mesh D2 around D0's motion: refused, naming the
    override that runs D2; with that override the check passes (and OpenFOAM's absence, or
    the run, is what follows)."""
    import subprocess
    import sys

    from fem_mooring.cfd import cli_iterate
    from fem_mooring.errors import SceneError
    from tests.helpers import CASES, cli_env

    scene = str(CASES / "leg_D0_cyclic.toml")
    cmd = [sys.executable, "-m", "fem_mooring", "cfd", "iterate", scene, "--buoy", "D2"]
    cmd += ["--period", "5", "--out", str(tmp_path / "it")]
    r = subprocess.run(cmd, capture_output=True, text=True, env=cli_env())
    assert r.returncode == 2, r.stderr[-2000:]
    assert "--buoy" in r.stderr and "bodies.0.buoy='D2'" in r.stderr
    assert "Traceback" not in r.stderr and not (tmp_path / "it").exists()

    class Args:
        buoy, leg_set = None, []

    Args.scene = scene
    cli_iterate._check_buoy(Args)
    assert Args.buoy == "D0"  # the default: the scene's
    Args.buoy, Args.leg_set = "D2", ["bodies.0.buoy='D2'"]
    cli_iterate._check_buoy(Args)
    Args.leg_set = []
    with pytest.raises(SceneError, match="--buoy"):
        cli_iterate._check_buoy(Args)


def test_the_upright_trajectory_carries_the_start_attitude_after_a_preroll():
    """A body mesh generated upright follows the same poses: after the pre-roll the
    rotation of the upright body is the original rotation times the start attitude, the
    displacement the original's, and the run time is start + t; the pre-roll turns from
    the identity to A0 from rest, monotonically, with no displacement."""
    from fem_mooring.cfd import trajectory as tr
    from fem_mooring.errors import SceneError

    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 2.0, 41)
    rot = np.array([tr.from_euler_xyz(0.3 * np.sin(k) * rng.uniform(0.5, 1, 3)) for k in t])
    rot = np.einsum("nij,kj->nik", rot, rot[0])  # relative to the first sample
    disp = np.stack([0.4 * np.sin(t), 0.1 * t, -0.2 * np.cos(t) + 0.2], axis=1)
    a0 = tr.from_euler_xyz((-0.17, 0.12, 0.05))
    orig = tr.Trajectory(t, disp, rot, a0, start=35.0)
    up = tr.upright(orig, 1.0)
    n_pre = len(up.time) - len(t)
    assert n_pre >= 20 and np.allclose(up.attitude0, np.eye(3))
    assert up.start == pytest.approx(34.0) and up.preroll == pytest.approx(1.0)
    np.testing.assert_allclose(up.time[n_pre:], t + 1.0)
    np.testing.assert_allclose(up.rotation[n_pre:], rot @ a0, atol=1e-14)
    np.testing.assert_allclose(up.displacement[n_pre:], disp)
    assert np.allclose(up.rotation[0], np.eye(3)) and not np.any(up.displacement[:n_pre])
    angles = [tr._axis_angle(q)[1] for q in up.rotation[:n_pre]]
    assert np.all(np.diff(angles) > 0) and angles[1] < 1e-2 * tr._axis_angle(a0)[1]
    # the last pre-roll sample leads smoothly into A0
    assert tr._axis_angle(up.rotation[n_pre - 1] @ a0.T)[1] < 1e-2
    # the table's round trip keeps the poses
    back = tr.read_table_text(tr.format_table(up))
    np.testing.assert_allclose(back.rotation, up.rotation, atol=1e-10)
    with pytest.raises(SceneError, match="--preroll"):
        tr.upright(orig, 0.0)


def test_iterate_refuses_a_negative_preroll(tmp_path):
    import subprocess
    import sys

    from tests.helpers import CASES, cli_env

    cmd = [sys.executable, "-m", "fem_mooring", "cfd", "iterate", str(CASES / "leg_D0_cyclic.toml")]
    cmd += ["--period", "5", "--preroll", "-1", "--out", str(tmp_path / "it")]
    r = subprocess.run(cmd, capture_output=True, text=True, env=cli_env())
    assert r.returncode == 2 and "--preroll" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "it").exists()


def test_the_scene_takes_the_scale_factors_a_cfd_iteration_needs():
    """C_D2 = 9.6 identified at T_p = 7 s is 10.7 times D0's DNV 0.9: a factor above 10 is
    a valid scene value; above 100 it is refused naming the field."""
    from fem_mooring.errors import SceneError
    from fem_mooring.scene import load
    from tests.helpers import CASES

    sc = load(CASES / "leg_D0_cyclic.toml", ["bodies.0.scale_cd2=10.66"])
    assert sc.bodies[0].scales["scale_cd2"] == pytest.approx(10.66)
    with pytest.raises(SceneError, match="scale_cd2"):
        load(CASES / "leg_D0_cyclic.toml", ["bodies.0.scale_cd2=101"])


def test_a_results_body_of_another_buoy_is_refused(tmp_path):
    """cfd run RESULTS --buoy must name the cylinder the results' body is: D2 around a D0
    leg's motion is refused, naming the buoy that matches."""
    import h5py

    from buoy.geometry import D0
    from fem_mooring.cfd import trajectory
    from fem_mooring.errors import SceneError

    path = tmp_path / "results.h5"
    with h5py.File(path, "w") as f:
        g = f.create_group("bodies/buoy")
        g.attrs["diameter"], g.attrs["height"] = D0.diameter, D0.height
    trajectory.check_buoy(path, "D0")
    trajectory.check_buoy(tmp_path, "D0")  # the run directory
    with pytest.raises(SceneError, match="--buoy.*give --buoy D0"):
        trajectory.check_buoy(path, "D2")


def test_a_given_amplitude_and_speed_keep_one_mesh_for_two_motions(tmp_path):
    """Two motions of different sizes, both meshed upright (pre-roll), with the amplitude
    and the layers' design speed given: the same box, snappyHexMesh dictionary and body
    surface, so an iteration's coefficients change without its mesh.  An amplitude below
    a motion's own is refused (the body would leave its refined zone)."""
    from types import SimpleNamespace

    from fem_mooring.cfd import cli

    rng = np.random.default_rng(7)
    files = ("system/blockMeshDict", "system/snappyHexMeshDict", "constant/triSurface/buoy.stl")
    got, auto = [], []
    for k, amp in enumerate((0.6, 1.1)):
        t = np.linspace(0.0, 10.0, 201)
        disp = np.stack([amp * np.sin(t), 0 * t, 0.1 * amp * (1 - np.cos(t))], axis=1)
        rot = np.array([trajectory.from_euler_xyz((0.0, 0.2 * amp * np.sin(x), 0.0)) for x in t])
        a0 = trajectory.from_euler_xyz(tuple(rng.uniform(-0.2, 0.2, 3)))
        traj = trajectory.upright(trajectory.Trajectory(t, disp, rot, a0, start=30.0), 1.0)
        args = SimpleNamespace(buoy="D2", mesh="M1", set=["amplitude=1.5", "speed=2.5"])
        opts = cli.options(args, traj, float(traj.time[-1]), 0.035)
        assert opts.amplitude == 1.5 and opts.speed == 2.5
        case.write_case(tmp_path / f"c{k}", opts, traj)
        got.append([(tmp_path / f"c{k}" / f).read_text() for f in files])
        auto.append(cli.options(SimpleNamespace(buoy="D2", mesh="M1", set=[]), traj, 10.0, 0.035))
    assert got[0] == got[1]
    assert auto[0].amplitude < auto[1].amplitude and auto[0].speed < auto[1].speed
    small = SimpleNamespace(buoy="D2", mesh="M1", set=["amplitude=1.0"])
    with pytest.raises(SceneError, match="cfd.amplitude: at least the motion's"):
        cli.options(small, traj, 10.0, 0.035)


def test_an_iteration_starts_from_given_coefficients_and_keeps_to_them(tmp_path):
    """--start replaces DNV's coefficients of the first iteration (the rest stay DNV's); a
    recorded study resumes with the same start and refuses another; bad pairs are refused
    by the command line before anything runs."""
    from fem_mooring.cfd import cli_iterate, iterate

    target = {"C_M1": 0.66, "C_M2": 0.57, "C_D1": 0.73, "C_D2": 1.2}
    seen = []
    leg, cfd = _reflecting(iterate, target, seen)
    out = tmp_path / "it"
    start = {"C_D2": 1.5, "C_M1": 0.7}
    res = iterate.iterate(
        tmp_path / "l.toml", out, buoy="D0", cfd=cfd, leg=leg, max_iter=1, start=start
    )
    first = res["rows"][0]["coefficients_in"]
    assert first == pytest.approx({**iterate.dnv("D0"), **start})
    assert float(seen[0]["bodies.0.scale_cd2"]) == pytest.approx(1.5 / iterate.dnv("D0")["C_D2"])
    again = iterate.iterate(
        tmp_path / "l.toml", out, buoy="D0", cfd=cfd, leg=leg, max_iter=2, start=start
    )
    assert again["iterations"] == 2 and len(seen) == 2
    with pytest.raises(SceneError, match="--start: .* started from"):
        iterate.iterate(
            tmp_path / "l.toml", out, buoy="D0", cfd=cfd, leg=leg, max_iter=3, start={"C_D2": 2.0}
        )
    for bad in (["C_D3=1"], ["C_D2=-1"], ["C_D2"], ["C_D2=x"]):
        with pytest.raises(SceneError, match="--start"):
            cli_iterate._start(bad)
    assert cli_iterate._start([]) is None
    assert cli_iterate._start(["C_D2=13.1", "C_M1=0.735"]) == {"C_D2": 13.1, "C_M1": 0.735}


def test_the_papers_turbulence_model_writes_its_fields_and_keeps_old_digests(tmp_path):
    """turbulence = "realizableKE" (paper Section 2.5): epsilon in place of omega, with its
    wall function, Spalding's continuous nut wall function, the model named, its field
    solved; the default (k-omega SST) keeps the digest of cases written before the option
    (their runs resume); an unknown model is refused naming the field."""
    import hashlib

    traj = trajectory.sinusoid(0.25, 5.0, 2.0)
    ke = CaseOptions(mesh="tiny", amplitude=0.25, end_time=10.0, turbulence="realizableKE")
    case.write_case(tmp_path / "ke", ke, traj)
    orig = tmp_path / "ke" / "0.orig"
    assert sorted(f.name for f in orig.iterdir()) == ["U", "epsilon", "k", "nut", "p"]
    assert "epsilonWallFunction" in (orig / "epsilon").read_text()
    assert "nutUSpaldingWallFunction" in (orig / "nut").read_text()
    k = float((orig / "k").read_text().split("internalField")[1].split()[1].rstrip(";"))
    e = float((orig / "epsilon").read_text().split("internalField")[1].split()[1].rstrip(";"))
    length = case.LENGTH_FRACTION * ke.cylinder.diameter
    assert e == pytest.approx(0.09**0.75 * k**1.5 / length, rel=1e-5)
    assert "realizableKE" in (tmp_path / "ke/constant/turbulenceProperties").read_text()
    assert "div(phi,epsilon)" in (tmp_path / "ke/system/fvSchemes").read_text()
    assert "(U|k|omega|epsilon)" in (tmp_path / "ke/system/fvSolution").read_text()
    from fem_mooring.cfd import run

    assert run.fields(tmp_path / "ke") == ("U", "epsilon", "k", "nut", "p")
    sst = CaseOptions(mesh="tiny", amplitude=0.25, end_time=10.0)
    case.write_case(tmp_path / "sst", sst, traj)
    assert "omega" in run.fields(tmp_path / "sst") and "epsilon" not in run.fields(tmp_path / "sst")
    assert "nutkWallFunction" in (tmp_path / "sst/0.orig/nut").read_text()
    old = {k: v for k, v in sst.to_dict().items() if k != "turbulence"}
    text = json.dumps(old, sort_keys=True) + trajectory.format_table(traj)
    assert driver._digest(sst, traj) == hashlib.sha256(text.encode()).hexdigest()[:16]
    assert driver._digest(ke, traj) != driver._digest(sst, traj)
    with pytest.raises(SceneError, match="cfd.turbulence: must be one of kOmegaSST"):
        CaseOptions(turbulence="kEpsilon")


def test_a_kept_leg_run_must_be_of_the_same_scene_and_overrides(tmp_path):
    """run_leg keeps a complete run only if its scene hash is that of the scene with the
    overrides asked for; another run in the folder is refused, naming it."""
    from fem_mooring.cfd import iterate
    from fem_mooring.checkpoint import scene_hash
    from fem_mooring.scene import load
    from tests.helpers import CASES

    scene = CASES / "leg_D0_cyclic.toml"
    sets = ["lines.line2.end.period=7", *iterate.scale_sets("D0", iterate.dnv("D0"))]
    out = tmp_path / "leg"
    out.mkdir()
    good = {"complete": True, "scene_hash": scene_hash(load(scene, sets).raw)}
    (out / "summary.json").write_text(json.dumps(good))
    assert iterate.run_leg(scene, out, sets) == out / "results.h5"
    other = [*sets[:1], *iterate.scale_sets("D0", {**iterate.dnv("D0"), "C_D2": 5.0})]
    with pytest.raises(SceneError, match="--out: .* holds a complete leg run of another"):
        iterate.run_leg(scene, out, other)
