"""Analytic checks of the cable solver against closed forms (verification/analytic.py).

1. Taut string: the transverse fundamental period 2 L sqrt(γ0 (1 + ε0)/T0).
2. Axial wave: a velocity step at one end reaches the other end after L/c, c = sqrt(EA/γ0),
   with the tension jumps γ0 c v0 (incident) and 2 γ0 c v0 (reflected at a fixed end).
3. Elastic catenary resting on the seabed: fairlead tension from the static solver against
   the elastic catenary equations (and against MoorPy when it is installed).
4. Energy of a conservative free oscillation: never grows, and decays at the rate of the
   numerical flux's dissipation.

The numbers quoted in the docstrings were measured with DOLFINx 0.5.2 and PETSc 3.18; each
tolerance leaves a margin over them.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers_analytic import (
    EA,
    GAMMA0,
    LENGTH,
    discrete_energy,
    flux_dissipation,
    straight_string,
    zero_crossings,
)
from scipy.integrate import cumulative_trapezoid

from fem_mooring.laws import make_law
from fem_mooring.line import EndSpec, LineSpec
from fem_mooring.statics import StaticSolver
from fem_mooring.system import CableSystem, Environment
from fem_mooring.timestepping import Integrator
from verification.analytic import (
    axial_transit_time,
    elastic_catenary,
    submerged_weight,
    taut_string_period,
)

# --------------------------------------------------------------------------------------
# 1. taut string
# --------------------------------------------------------------------------------------


def test_taut_string_period():
    """Transverse fundamental period of a taut string within 0.1 %.

    L = 10 m, γ0 = 1 kg/m, EA = 100 N, ε0 = 0.1 (T0 = 10 N): T = 2 L sqrt(γ0 (1 + ε0)/T0)
    = 6.633 s.  Initial transverse velocity 1e-3 sin(π s/L) m/s (amplitude 1e-4 L, so the
    strain change is of order 1e-8).  The period comes from the zero crossings of the modal
    amplitude a(t) = Σ_i w_i y_i sin(π s_i/L) sampled 200 times per period over 2.2
    periods, each crossing from a local cubic, fitted as t_k = t_0 + k T/2.  Measured with
    P = 4, N = 8, SSP RK3 at CFL 0.5: relative error −8.8e-8 (P = 2, N = 4: −6.5e-5).
    """
    st = straight_string(4, 8, 0.1)
    x0 = st.x0.copy()
    mode = np.sin(np.pi * st.s / LENGTH)
    x0.reshape(-1, 9)[st.nodes, 4] = 1e-3 * mode
    period = taut_string_period(LENGTH, GAMMA0, st.tension, st.strain)
    times, amp = [], []

    def record(t, x):
        times.append(t)
        amp.append(float(np.sum(st.weights * mode * st.nodal(x)[:, 1])))

    integ = Integrator(st.system, ts_type="ssp", cfl=0.5)
    integ.run(x0, 0.0, np.linspace(0.0, 2.2 * period, 441)[1:], callback=record)
    times, amp = np.array(times), np.array(amp)
    assert np.max(np.abs(amp)) > 0.0
    crossings = zero_crossings(times[1:], amp[1:])  # the start (a = 0) is not a crossing
    assert len(crossings) == 4
    k = np.arange(1, len(crossings) + 1)
    measured = 2.0 * np.polyfit(k, crossings, 1)[0]
    assert abs(measured / period - 1.0) < 1e-3


# --------------------------------------------------------------------------------------
# 2. axial wave
# --------------------------------------------------------------------------------------


def ramp_motion(v0: float, tau: float):
    """End at the origin pulled along −x: velocity ramps 0 → v0 as ½(1 − cos(π t/τ)).

    Args:
        v0: final speed [m/s].  tau: ramp duration [s].
    """
    e = np.array([-1.0, 0.0, 0.0])

    def motion(t: float):
        if t < tau:
            rho = 0.5 * (1.0 - np.cos(np.pi * t / tau))
            dist = 0.5 * (t - tau / np.pi * np.sin(np.pi * t / tau))
        else:
            rho, dist = 1.0, t - 0.5 * tau
        return v0 * dist * e, v0 * rho * e

    return motion


def test_axial_wave_arrival():
    """An axial velocity step at s = 0 reaches s = L after L/c, within h/c.

    L = 10 m, γ0 = 1 kg/m, EA = 100 N, c = 10 m/s, ε0 = 0.2, P = 4, N = 10 (h/c = 0.1 s).
    The end at s = 0 is pulled along −x at v0 = 0.02 m/s (strain jump v0/c = 2e-3, 1 % of
    ε0) through a cosine ramp of duration τ = h/(2c), so the front leaves at τ/2.  ε0 = 0.2
    makes the check sharp: a front travelling at the physical speed c (1 + ε0) over the
    unstretched L, or at c over the stretched L (1 + ε0), would be 1.7 and 2 h/c off.
    The arrival is the first time the tension at s = L exceeds T0 + γ0 c v0, half of the
    jump 2 γ0 c v0 of the wave reflected at the fixed end.  Measured: arrival − (L/c + τ/2)
    = −0.019 h/c; incident jump at s = 0 γ0 c v0 (1 + 1.4e-6); reflected jump at s = L
    2 γ0 c v0 (1 − 3.5e-5); before the arrival the tension at s = L moves by at most
    0.022 γ0 c v0.
    """
    degree, elements, strain = 4, 10, 0.2
    c = np.sqrt(EA / GAMMA0)
    h = LENGTH / elements
    tau = 0.5 * h / c
    v0 = 0.01 * c * strain
    st = straight_string(degree, elements, strain, start_motion=ramp_motion(v0, tau))
    jump = GAMMA0 * c * v0
    transit = axial_transit_time(LENGTH, EA, GAMMA0)
    times, t_far, t_near = [], [], []

    def record(t, x):
        times.append(t)
        t_near.append(st.system.end_tension(0, 0, x))
        t_far.append(st.system.end_tension(0, 1, x))

    integ = Integrator(st.system, ts_type="ssp", cfl=0.5)
    integ.run(st.x0, 0.0, np.linspace(0.0, 1.6 * transit, 801)[1:], callback=record)
    times = np.array(times)
    rise_far = np.array(t_far) - st.tension
    rise_near = np.array(t_near) - st.tension

    i = int(np.argmax(rise_far > jump))
    assert i > 0
    arrival = times[i - 1] + (jump - rise_far[i - 1]) * (times[i] - times[i - 1]) / (
        rise_far[i] - rise_far[i - 1]
    )
    assert abs(arrival - (transit + 0.5 * tau)) < h / c

    before = times < transit - 2.0 * h / c
    assert np.max(np.abs(rise_far[before])) < 0.1 * jump
    incident = (times > 0.3 * transit) & (times < 0.9 * transit)
    np.testing.assert_allclose(rise_near[incident].mean(), jump, rtol=1e-2)
    reflected = (times > transit + 2.0 * h / c) & (times < 1.5 * transit)
    np.testing.assert_allclose(rise_far[reflected].mean(), 2.0 * jump, rtol=1e-2)


# --------------------------------------------------------------------------------------
# 3. elastic catenary on the seabed
# --------------------------------------------------------------------------------------

CHAIN = {"length": 280.0, "diameter": 0.144, "gamma0": 126.0, "ea": 1.0e8}
ANCHOR = np.array([0.0, 0.0, -70.0])  # on the seabed (depth 70 m)
FAIRLEAD = np.array([264.0, 0.0, -10.0])
RHO, G = 1025.0, 9.81


def chain_static(degree: int, elements: int) -> float:
    """Fairlead tension [N] of the chain's static equilibrium on a frictionless seabed."""
    d, g0 = CHAIN["diameter"], CHAIN["gamma0"]
    spec = LineSpec(
        name="chain",
        length=CHAIN["length"],
        elements=elements,
        law=make_law("linear", EA=CHAIN["ea"]),
        gamma0=g0,
        diameter=d,
        density=g0 / (np.pi * d**2 / 4.0),
        terms={
            "gravity": {},
            "seabed": {
                "stiffness": 3.0e6,
                "damping": 3.0e5,
                "friction": 0.0,
                "velocity_scale": 0.01,
            },
        },
        start=EndSpec("fixed", position=ANCHOR),
        end=EndSpec("fixed", position=FAIRLEAD),
    )
    system = CableSystem([spec], degree=degree, env=Environment(g=G, rho=RHO, depth=70.0))
    x = StaticSolver(system).solve()
    return system.end_tension(0, 1, x)


def catenary_tension() -> float:
    """Fairlead tension sqrt(H² + V²) [N] of the elastic catenary."""
    w = submerged_weight(CHAIN["gamma0"], CHAIN["diameter"], RHO, G)
    span = FAIRLEAD - ANCHOR
    h, v = elastic_catenary(span[0], span[2], CHAIN["length"], CHAIN["ea"], w)
    return float(np.hypot(h, v))


@pytest.fixture(scope="module")
def chain_p4n20() -> float:
    return chain_static(4, 20)


def test_elastic_catenary_fairlead_tension(chain_p4n20):
    """280 m chain, 130 m of it on the seabed: fairlead tension within 0.1 %.

    Reference H = 169.52 kN, V = 160.91 kN, T = 233.73 kN.  Measured with P = 4: relative
    error 6.2e-4 (N = 10), 1.9e-4 (N = 20, checked here), 6.5e-5 (N = 40).  The remaining
    error comes from the touchdown kink inside an element and the 2.7 mm seabed penetration
    of the penalty contact.
    """
    assert abs(chain_p4n20 / catenary_tension() - 1.0) < 1e-3


def test_elastic_catenary_refined():
    """Refinement N = 20 → 40 (P = 4): measured error 6.5e-5, checked below 1.5e-4."""
    assert abs(chain_static(4, 40) / catenary_tension() - 1.0) < 1.5e-4


def test_elastic_catenary_moorpy(chain_p4n20):
    """MoorPy's catenary solver against the closed form and the DG static solution.

    Measured (MoorPy 1.x): MoorPy against the closed form 4e-13, so the DG solution differs
    from MoorPy by the same 1.9e-4 as from the closed form.
    """
    catenary = pytest.importorskip("moorpy.Catenary").catenary
    w = submerged_weight(CHAIN["gamma0"], CHAIN["diameter"], RHO, G)
    span = FAIRLEAD - ANCHOR
    _, _, hb, vb, _ = catenary(
        span[0], span[2], CHAIN["length"], CHAIN["ea"], w, CB=0.0, Tol=1e-10, MaxIter=200
    )
    t_moorpy = float(np.hypot(hb, vb))
    assert abs(t_moorpy / catenary_tension() - 1.0) < 1e-8
    assert abs(chain_p4n20 / t_moorpy - 1.0) < 1e-3


# --------------------------------------------------------------------------------------
# 4. energy of a conservative free oscillation
# --------------------------------------------------------------------------------------

PERIODS = 5


def free_oscillation(degree: int, elements: int, ts_type: str, options: dict | None = None):
    """Energy E(t) [J] and flux dissipation D(t) [W] at every step of a free oscillation.

    L = 10 m, γ0 = 1 kg/m, EA = 100 N, ε0 = 0.1, both ends fixed, no other term.  Initial
    velocity v = (0.03 sin(2π s/L), 0.1 sin(π s/L), 0.05 sin(3π s/L)) m/s (strain stays in
    [0.097, 0.103]).  Fixed step Δt from CFL 0.5, :data:`PERIODS` transverse periods,
    sampled at every step.

    Returns:
        (t, E, D, E_perturbation): times [s], energies [J], dissipation rates [W] and the
        energy of the perturbation E(0) − ½ T0 ε0 L [J].
    """
    st = straight_string(degree, elements, 0.1)
    x0 = st.x0.copy()
    X = x0.reshape(-1, 9)
    s = st.s / LENGTH
    X[st.nodes, 3] = 0.03 * np.sin(2.0 * np.pi * s)
    X[st.nodes, 4] = 0.1 * np.sin(np.pi * s)
    X[st.nodes, 5] = 0.05 * np.sin(3.0 * np.pi * s)
    period = taut_string_period(LENGTH, GAMMA0, st.tension, st.strain)
    dt = st.system.stable_dt(0.5, x0)
    n = int(np.ceil(PERIODS * period / dt))
    t, e, d = [], [], []

    def record(time, x):
        t.append(time)
        e.append(discrete_energy(st, x))
        d.append(flux_dissipation(st, x))

    integ = Integrator(st.system, ts_type=ts_type, dt=dt, options=options)
    integ.run(x0, 0.0, dt * np.arange(1, n + 1), callback=record)
    e = np.array(e)
    return np.array(t), e, np.array(d), e[0] - 0.5 * st.tension * st.strain * LENGTH


def test_energy_decays_by_flux_dissipation():
    """Energy never grows and decays at the flux's dissipation rate (P = 2, N = 8).

    Dormand–Prince RK5 at CFL 0.5 makes the time-integration error negligible, so the
    decay over 5 transverse periods (33.2 s) is the spatial one.  Measured: E(0) = 5.0335 J
    (perturbation 0.0335 J); relative decay 1 − E/E(0) = 5.08e-5 (7.63e-3 of the
    perturbation energy); E decreases at every step; the integral of the flux dissipation
    D accounts for 100.5 % of the loss (the 0.5 % difference, −3.7e-5 of the perturbation
    energy, is the aliasing of the nonlinear tension vector).
    """
    t, e, d, e_pert = free_oscillation(2, 8, "rk", {"ts_rk_type": "5dp"})
    e0 = e[0]
    assert np.all(e <= e0 * (1.0 + 1e-9))
    assert np.all(np.diff(e) <= 1e-13 * e0)
    decay = 1.0 - e[-1] / e0
    assert 0.0 <= decay < 1.0e-4
    lost = e0 - e[-1]
    dissipated = cumulative_trapezoid(d, t)[-1]
    assert abs(dissipated - lost) < 0.05 * lost


def test_energy_default_integrator():
    """Energy with the default SSP RK3 (CFL 0.5), P = 4, N = 8, over 5 periods.

    Measured: relative decay 1 − E/E(0) = 3.63e-7 (5.45e-5 of the perturbation energy);
    E decreases at every step.  At P = 4 the flux dissipates only 2.8e-7 of the
    perturbation energy: nearly all of the decay is the damping of SSP RK3 (it falls
    eightfold when the CFL number is halved, Δt³), and none of it is growth.
    """
    _, e, _, _ = free_oscillation(4, 8, "ssp")
    e0 = e[0]
    assert np.all(e <= e0 * (1.0 + 1e-9))
    assert np.all(np.diff(e) <= 1e-13 * e0)
    decay = 1.0 - e[-1] / e0
    assert 0.0 <= decay < 1.0e-6
