"""The guards' compiled per-step paths (docs/stability.md §1, "What the guards cost") give
the numbers of their reference formulas, and detect what the references detect when
they detect it: the step control's limits bit for bit, the front check, the energy
check's bookkeeping, a NaN the step it appears, an energy growth at the check after it."""

import numpy as np
import pytest

from fem_mooring import guards
from fem_mooring.energy import EnergyBalance, line_energies
from fem_mooring.errors import NumericalFailure
from fem_mooring.guards import StepGuard
from fem_mooring.stability import Scheme, stable_step
from fem_mooring.timestepping import Integrator
from fem_mooring.viscosity import FrontGuard
from tests.regression.test_failure_stability import line2
from tests.unit.test_diagnostics import LAWS, _state, _system

SSP = Scheme("ssp", (("ts_ssp_type", "rks3"), ("ts_ssp_nstages", "4")))


def _reference_step(g: StepGuard, s, x) -> float:
    """The CFL step as :meth:`StepGuard.cfl_step` computed it before its compiled path:
    ``stable_dt`` and :func:`stable_step` of ``source_eigenvalues``."""
    frac = g.cfl / g.bound
    return min(s.stable_dt(g.cfl, x), frac * stable_step(g.scheme, s.source_eigenvalues(x)))


@pytest.mark.parametrize("laws", LAWS)
@pytest.mark.parametrize("cfl", [0.5, 1.1])
def test_cfl_step_is_the_reference_bit_for_bit(laws, cfl):
    """Seabed (spring, damper, friction), drag, a visco-elastic law, user laws: the
    compiled step equals the reference exactly on random states, in and out of the bed,
    slow and fast, and the state-dependent local-force limit (friction, drag) is live."""
    law1, law2 = LAWS[laws]
    s = _system(law2, law1)
    g = StepGuard(s, SSP, True, cfl, False)
    assert g._fast is not None
    limits = set()
    for seed in range(12):
        x = _state(s, seed)
        if seed % 3 == 1:  # clear of the bed: only drag and the seabed pair remain
            x.reshape(-1, 9)[:, 2] += 10.0
        if seed % 3 == 2:  # fast: drag is the limit
            x.reshape(-1, 9)[:, 3:6] *= 1e3
        assert g.cfl_step(x) == _reference_step(g, s, x)
        limits.add(g.source_limit(x))
    assert len(limits) > 1


def test_cfl_step_of_a_taut_line_is_the_reference_bit_for_bit():
    """Line 2 (drag, no seabed) near its statics, where the wave limit is the step."""
    s, x0 = line2()
    g = StepGuard(s, SSP, True, 0.5, False)
    rng = np.random.default_rng(7)
    for _ in range(10):
        x = x0 * (1.0 + 1e-3 * rng.standard_normal(x0.size))
        assert g.cfl_step(x) == _reference_step(g, s, x)
        assert g.cfl_step(x) == s.stable_dt(0.5, x)  # the wave limit is the active one


def test_cfl_step_falls_back_for_a_patched_system():
    """A system whose limits are not the reference methods keeps the reference path."""
    s = _system()
    s.stable_dt = lambda cfl, x=None: 1.0e-3 * cfl
    g = StepGuard(s, SSP, True, 0.5, False)
    assert g._fast is None
    x = _state(s, 1)
    assert g.cfl_step(x) == _reference_step(g, s, x)


@pytest.mark.parametrize("level", [-12.0, -5.0, -2.0])
def test_front_check_compiled_equals_numpy(level):
    """The worst front element and its indicator, or none, as the NumPy formulas."""
    s = _system()
    fg = FrontGuard(s, level=level)
    found = 0
    for seed in range(20):
        x = _state(s, seed)
        a, b = fg.check(x), fg.check_numpy(x)
        assert (a is None) == (b is None)
        if a is not None:
            found += 1
            assert a[1:] == b[1:] and a[0] == pytest.approx(b[0], rel=1e-12, abs=1e-12)
    assert found > 0 if level < -5.0 else True


def test_nan_is_caught_the_step_it_appears():
    """A right-hand side that turns non-finite in step k stops the run after step k, with
    the non-finite diagnosis at the time of that step."""
    s, x0 = line2()
    integ = Integrator(s, cfl=0.5)
    rhs, k = s.rhs, 37

    def poisoned(t, x, out):
        rhs(t, x, out)
        if integ.step_count == k - 1:  # the k-th step is under way
            out[5] = np.nan
        return out

    s.rhs = poisoned
    times = []
    integ.ts.setPostStep(lambda ts: (times.append(ts.getTime()), integ._poststep(ts)))
    with pytest.raises(NumericalFailure, match="non-finite state") as err:
        integ.run(x0, 0.0, [1.0])
    assert integ.step_count == k
    assert err.value.time == pytest.approx(times[-1], rel=1e-14)


def test_an_overflowing_state_is_caught_the_step_it_appears():
    """A finite state so large that its squares overflow (beyond ``OVERFLOW``: a body's
    quaternion norm would raise in the output) stops the run after that step with the
    overflow named, not a non-finite one and not an error of the output."""
    s, x0 = line2()
    integ = Integrator(s, cfl=0.5)
    k = 37

    def poke(ts):
        if integ.step_count == k - 1:  # the k-th step has just been taken
            with ts.getSolution().localForm() as loc:
                loc.array[5] = 1e200
        integ._poststep(ts)

    integ.ts.setPostStep(poke)
    with pytest.raises(NumericalFailure, match=r"^overflowing \(\|x\| ≥ 1e\+150\) state"):
        integ.run(x0, 0.0, [1.0])
    assert integ.step_count == k
    assert not guards.all_finite(np.array([0.0, -2e150])) and guards.all_finite(np.ones(3))


def _stopped_at(monkeypatch, every: int) -> tuple[int, float]:
    """(step, relative growth) at which the energy guard stops Line 2 forced above its
    bound, the energy checked every ``every`` steps."""
    monkeypatch.setattr(guards, "CHECK_EVERY", every)
    s, x0 = line2()
    integ = Integrator(s, cfl=1.5, force_cfl=True)
    with pytest.raises(NumericalFailure, match="energy grew"):
        integ.run(x0, 0.0, [2.0])
    return integ.step_count, integ.balance.relative_growth


def test_energy_growth_is_caught_at_the_first_check_after_it(monkeypatch):
    """The end work is integrated every step, so the balance at a check is the balance
    of a check at every step: an instability is stopped at the first check after the
    step where a check at every step stops it, never later."""
    n1, g1 = _stopped_at(monkeypatch, 1)
    n8, g8 = _stopped_at(monkeypatch, 8)
    assert n8 == -(-n1 // 8) * 8
    assert g1 > guards.ENERGY_GROWTH_TOL and g8 >= g1


def test_energy_check_bookkeeping_is_the_formulas():
    """growth, worst line, scale and drift of the compiled check against the formulas
    with the NumPy energies (:func:`line_energies`)."""
    s = _system()
    x0 = _state(s, 0)
    bal = EnergyBalance(s, 0.0, x0)
    e0 = np.array([p["total"] for p in line_energies(s, x0)])
    v0 = np.array([p["total"] - p["kinetic"] for p in line_energies(s, x0)])
    kin_max, dv_max, work_max, growth = sum(p["kinetic"] for p in line_energies(s, x0)), 0, 0, 0
    for i, seed in enumerate([3, 4, 5]):
        x = _state(s, seed)
        bal.step(0.01 * (i + 1), x, check=True)
        parts = line_energies(s, x)
        tot = np.array([p["total"] for p in parts])
        kin = sum(p["kinetic"] for p in parts)
        kin_max = max(kin_max, kin)
        dv_max = max(dv_max, abs(float(np.sum(tot - v0)) - kin))
        work_max = max(work_max, abs(float(np.sum(bal.work))))
        g = tot - bal.work - e0
        growth = max(growth, float(g.max()))
        assert bal.growth == pytest.approx(growth, rel=1e-13)
        assert bal.kin_max == pytest.approx(kin_max, rel=1e-13)
        assert bal.dv_max == pytest.approx(dv_max, rel=1e-13)
        assert bal.work_max == pytest.approx(work_max, rel=1e-13)
        assert np.allclose(bal.last, tot, rtol=1e-13)
    assert bal.growth > 0.0 and bal.worst in bal.names


def test_limits_from_the_post_step_call_are_those_of_the_next_state(monkeypatch):
    """The step control of step n + 1 takes the limits the energy balance's call after
    step n computed: at every step but the first, they equal the limits computed afresh
    from the state the control is given, so the steps are those of the reference."""
    s, x0 = line2()
    integ = Integrator(s, cfl=0.5)
    orig, seen = StepGuard.cfl_step, []

    def checked(self, x, known=None):
        fresh = s.diagnostics.step_limits(x, self.cfl)
        seen.append(known is not None and known == fresh)
        assert orig(self, x, known) == orig(self, x) == _reference_step(self, s, x)
        return orig(self, x, known)

    monkeypatch.setattr(StepGuard, "cfl_step", checked)
    integ.run(x0, 0.0, [0.1, 0.2])
    assert len(seen) == integ.step_count > 50
    assert not seen[0] and all(seen[1:])


@pytest.mark.parametrize("balanced", [False, True])
def test_post_step_call_compiled_plain_and_separate_calls_agree(balanced):
    """The fused call after a step (powers, end work, the next step's limits) gives the
    separate calls' numbers, compiled and as plain Python."""
    from fem_mooring.diagnostics import LineDiagnostics

    s = _system()
    x = _state(s, 3)
    s.update_time(0.7)
    if balanced:
        s.set_balance(_state(s, 4))
        s.update_time(0.7)
    s.udot.x.array[:] = np.random.default_rng(5).standard_normal(s.size) * 1e-3
    p_ref = s.diagnostics.powers(x).copy()
    w0, pw0, h, theta = np.array([1.0, 2.0]), np.array([0.5, -0.5]), 0.01, 0.5
    for d in (s.diagnostics, LineDiagnostics(s, plain=True)):
        d.powers(x)
        w, pw = w0.copy(), pw0.copy()
        lim = d.advance_work(x, w, pw, h, theta, 0.7)
        assert lim == d.step_limits(x, 0.7)
        assert np.array_equal(pw, p_ref)
        assert np.array_equal(w, w0 + ((1.0 - theta) * pw0 + theta * p_ref) * h)


@pytest.mark.parametrize(
    "ts_type, expected",
    [("rosw", "a stage's linear solve failed (DIVERGED_LINEAR_SOLVE)"), ("bdf", "Newton lost")],
)
def test_the_failed_solve_is_named_for_the_scheme(ts_type, expected):
    """A linearly implicit type (Rosenbrock-W) has no Newton iteration to name."""
    from petsc4py import PETSc

    class _Snes:
        getConvergedReason = staticmethod(lambda: PETSc.SNES.ConvergedReason.DIVERGED_LINEAR_SOLVE)
        getIterationNumber = staticmethod(lambda: 1)
        getFunctionNorm = staticmethod(lambda: 2.0)

    class _TS:
        getSNES = staticmethod(lambda: _Snes())
        getType = staticmethod(lambda: ts_type)

    note = guards.newton_note(_TS(), 0.02)
    assert expected in note and "0.02 s" in note
    assert ("Newton" in note) == (ts_type == "bdf")
