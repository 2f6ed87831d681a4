"""Pulses as presses make them (docs/model.md, "The pulse"): the damped sin^2 train, pressure and
current traces, through the lumped model: the bundle's algebra, p_c >= 0, next_start is the first
crossing (property tests), the limits decrement -> 1 and -> 0, a sampled sin^2 against sin^2, a
current trace against its pressure table, a coarse trace against an integration onto its points."""
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.constants import mu_0
from scipy.integrate import quad, solve_ivp

from helpers import make_scene, scene_dict
from lumped import kernel, path, pulse
from lumped.scene import scene_from_dict
from lumped.sections import DECREMENT_MIN
from lumped.solver import Prepared

T = 29e-6


def sampled(n, periods=1.0, decrement=1.0, T=T, p_m=0.5e9):
    """``(t, p)`` of a sin^2 train sampled at ``n`` points over ``periods`` periods."""
    t = np.linspace(0.0, periods * T, n)
    return t, p_m * decrement ** (t / T) * np.sin(np.pi * t / T) ** 2


def table_scene(t, p, **kw):
    d = scene_dict(**kw)
    d["pulse"] = {"shape": "table", "time": list(map(float, t)), "pressure": list(map(float, p))}
    return scene_from_dict(d)


def current_scene(t, current, k, **kw):
    d = scene_dict(**kw)
    d["pulse"] = {"shape": "current", "time": list(map(float, t)), "current": list(map(float, current)),
                  "field_per_ampere": k}
    return scene_from_dict(d)


def a_trace(seed, n=40, current=False):
    """A random trace of ``n`` points (the bundle), some segments flat, some zero."""
    rng = np.random.default_rng(seed)
    tau = np.cumsum(rng.uniform(0.05, 1.0, n))
    tau = (tau - tau[0]) / (tau[-1] - tau[0]) * 3.0
    f = rng.uniform(-1.0 if current else 0.0, 1.0, n) * (rng.uniform(size=n) > 0.2)
    f[rng.integers(n)] = 1.0
    return pulse.trace(pulse.CURRENT if current else pulse.TABLE, tau, f / np.max(np.abs(f)), 1e9, 10e-6)


BUNDLES = [pulse.sin2(1e9, 10e-6), pulse.sin2(1e9, 10e-6, 0.6), pulse.sin2(1e9, 10e-6, 0.2, cycles=3),
           pulse.step(1e9), a_trace(1), a_trace(2, current=True)]


def test_the_bundles_scale_with_amplitude_and_stretch_with_the_time_scale():
    for b in BUNDLES:
        for t in np.linspace(-1e-6, 40e-6, 57):
            pc = pulse.p_c(t, b)
            assert pulse.p_c(t, b._replace(p_m=3e9)) == pytest.approx(3.0 * pc, rel=1e-15, abs=0.0)
            if b.shape != pulse.STEP:
                assert pulse.p_c(2.0 * t, b._replace(T=2.0 * b.T)) == pytest.approx(pc, rel=1e-12, abs=1e-6)


def test_the_damped_train_is_the_undamped_train_under_its_envelope():
    b = pulse.sin2(1e9, 10e-6, 0.5)
    for t in np.linspace(0.0, 50e-6, 101):
        assert pulse.p_c(t, b) == pytest.approx(pulse.p_c(t, pulse.sin2(1e9, 10e-6)) * 0.5 ** (t / 10e-6))
    u, g = pulse.hump_peak(math.log(0.5))  # the first hump's peak: below p_m and before T/2
    ts = np.linspace(0.0, 10e-6, 200001)
    pc = np.array([pulse.p_c(t, b) for t in ts])
    assert ts[np.argmax(pc)] == pytest.approx(u * 10e-6, abs=1e-10) and u < 0.5
    assert pc.max() == pytest.approx(g * 1e9, rel=1e-9) and g < 1.0


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(range(len(BUNDLES))), st.floats(-1e-5, 6e-5))
def test_the_pressure_is_never_negative(i, t):
    assert pulse.p_c(t, BUNDLES[i]) >= 0.0


def crossing_holds(b, t, P, s):
    """``s = next_start(t, P, b)`` is the first time ``>= t`` with ``p_c > P``: nowhere above ``P``
    on a fine grid before it, above it just after (a finite ``s``); never above it on the grid to
    the end of the pulse (``inf``)."""
    end = min(pulse.duration(b), 12 * b.T)
    if s > t:
        grid = np.linspace(t, s if math.isfinite(s) else max(end, t), 4001)
        before = np.array([pulse.p_c(x, b) for x in grid[:-1]])
        assert np.all(before <= P * (1 + 1e-9) + 1e-3), (t, P, s)
    if math.isfinite(s):
        assert s >= t
        assert max(pulse.p_c(s + d * b.T, b) for d in (0.0, 1e-9, 1e-7, 1e-5)) > P


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(range(len(BUNDLES))), st.floats(0.0, 35e-6), st.floats(0.0, 1.2))
def test_next_start_is_the_first_crossing(i, t, fraction):
    b = BUNDLES[i]
    P = fraction * b.p_m
    crossing_holds(b, t, P, pulse.next_start(t, P, b))


def test_next_start_says_never_once_no_later_hump_or_point_exceeds_the_resistance():
    b = pulse.sin2(1e9, 10e-6, 0.5)
    _, g = pulse.hump_peak(math.log(0.5))
    P = 0.9 * g * 1e9 * 0.5 ** 2  # below the third hump's peak, above the fourth's
    assert pulse.next_start(0.0, P, b) < 10e-6  # the first hump exceeds it
    assert 20e-6 < pulse.next_start(20e-6, P, b) < 30e-6 and pulse.next_start(30e-6, P, b) == math.inf
    assert pulse.next_start(0.0, 1e9, pulse.sin2(1e9, 10e-6, 0.999)) == math.inf  # at the envelope: never
    tr = a_trace(3)
    last = int(np.nonzero(tr.f > 0.5)[0][-1])
    assert pulse.next_start(tr.tau[last] * tr.T * (1 + 1e-9), 0.5 * 1e9, tr) == math.inf or \
        np.any(tr.f[last + 1:] > 0.5)


def test_first_hump_of_a_trace():
    for d in (1.0, 0.5, 0.05, 1e-12):  # a sampled train: its first hump ends at T
        t, p = sampled(2001, periods=4, decrement=d)
        assert pulse.first_hump_end(t, p) == pytest.approx(T, rel=1e-12)
    t, p = sampled(1001)  # one hump: its end
    assert pulse.first_hump_end(t, p) == t[-1]
    t, p = sampled(4001, periods=4)
    noisy = p + 0.003 * 0.5e9 * np.random.default_rng(0).uniform(size=p.size)  # 0.3 % noise
    assert pulse.first_hump_end(t, noisy) == pytest.approx(T, rel=0.02)
    # a scope's noise, 0.5 % of the peak rms on 4 10^4 points (sample to sample above HUMP_RISE):
    # averaged over HUMP_WINDOW of the hump, no rise on the falling flank (the plain rule ended the
    # hump there, at 0.75 T)
    t, p = sampled(40_001, periods=4)
    noisy = np.abs(p + 0.005 * 0.5e9 * np.random.default_rng(3).standard_normal(p.size))
    assert np.max(np.abs(np.diff(noisy - p))) > 2 * pulse.HUMP_RISE * 0.5e9
    assert pulse.first_hump_end(t, noisy) == pytest.approx(T, rel=0.01)
    t, p = sampled(4001, periods=4, T=10e-6)  # after 3 us of pre-trigger noise
    late = np.concatenate((0.01 * 0.5e9 * np.random.default_rng(1).uniform(size=300), p))
    assert pulse.first_hump_end(np.arange(late.size) * 1e-8, late) == pytest.approx(13e-6, rel=0.02)
    t = np.linspace(0.0, 100e-6, 1001)  # a crowbarred discharge: a rise and an exponential tail
    p = np.where(t < 5e-6, np.sin(np.pi * t / 10e-6) ** 2, np.exp(-(t - 5e-6) / 10e-6))
    assert pulse.first_hump_end(t, p) == t[-1]


def test_a_pulse_cut_at_its_first_hump_keeps_its_pressure_there_and_is_0_after():
    """The one pulse of the split by cause (Pulse.first_hump): a current trace whose second hump
    is the higher (the cut's own peak is then below the trace's, its amplitude rescaled), the
    pressure unchanged before the cut, 0 after; round trip through the scene keys."""
    from lumped.sections import parse_pulse

    t = np.linspace(0.0, 3 * T, 3001)
    current = np.sin(np.pi * t / T) * np.where(t < T, 0.8, 1.0)  # the second hump the higher
    sc = current_scene(t, current * 1e5, 2000.0, T=T)
    hump = sc.pulse.first_hump()
    assert hump.trace.time.size == 1001 and hump.period == pytest.approx(T, rel=1e-12)
    assert hump.amplitude == pytest.approx(0.64 * sc.pulse.amplitude, rel=1e-9)
    probe = np.linspace(0.0, 2 * T, 4001)
    before = probe < T
    np.testing.assert_allclose(pulse.pressures(probe[before], hump.load()),
                               pulse.pressures(probe[before], sc.pulse.load()), rtol=1e-12, atol=1e-3)
    assert not pulse.pressures(probe[~before], hump.load()).any()
    assert parse_pulse(hump.to_dict()) == hump
    for own in (make_scene(cycles=1).pulse, make_scene(shape="step", p_m=1e9).pulse,
                table_scene(*sampled(1001)).pulse):  # their own first hump
        assert own.first_hump() is own
    damped = make_scene(decrement=0.5).pulse.first_hump()
    assert (damped.cycles, damped.decrement) == (1, 0.5)


def test_the_impulse_integrates_the_pressure():
    """The impulse of a trace (exact: a linear pressure's area, a linear current's square's)
    against quadrature of p_c segment by segment."""
    rng = np.random.default_rng(4)
    for b in BUNDLES[4:]:
        nodes = b.tau * b.T
        for t in rng.uniform(-1e-6, 35e-6, 20):
            edges = np.concatenate(([0.0], nodes[(nodes > 0.0) & (nodes < t)], [max(t, 0.0)]))
            exact = sum(quad(pulse.p_c, a, c, args=(b,), epsrel=1e-13)[0]
                        for a, c in zip(edges[:-1], edges[1:], strict=True))
            assert pulse.impulse(t, b) == pytest.approx(exact, rel=1e-12, abs=1e-9)


# -- the lumped model under each shape ------------------------------------------------------------------

def test_decrement_one_is_the_endless_train_to_the_last_digit():
    s = make_scene()
    given = make_scene(decrement=1.0)
    assert given == s and given.hash() == s.hash()
    assert Prepared(given).result().summary() == Prepared(s).result().summary()


def test_the_damped_train_tends_to_the_undamped_one():
    """The damped branches (restart hump by hump, the envelope in every stage) at a decrement a
    hair below 1 give the undamped train's end state."""
    for kw in ({}, {"cycles": 3}, {"T": 10e-6, "p_m": 1.2e9}):
        a = Prepared(make_scene(**kw)).result()
        b = Prepared(make_scene(decrement=1.0 - 1e-12, **kw)).result()
        assert b.ended_by == a.ended_by and b.stops == a.stops
        assert b.rho_end == pytest.approx(a.rho_end, rel=1e-9)


def test_the_damped_train_compacts_less_as_it_decays_faster_and_comes_to_rest():
    rho = [Prepared(make_scene(decrement=d)).result() for d in (0.1, 0.3, 0.5, 0.7, 0.9, 1.0)]
    assert all(a.rho_end < b.rho_end for a, b in zip(rho, rho[1:], strict=False))
    assert all(r.ended_by == "rest" for r in rho)
    # a short damped train, which under the endless train creeps: at rest, never by creep
    short = [Prepared(make_scene(p_m=0.039e9, T=1.14e-6, r_m=6.05e-3, decrement=d)).result()
             for d in (0.999, 1.0)]
    assert short[0].ended_by == "rest" and short[1].ended_by == "creep"
    assert short[0].rho_end < short[1].rho_end


def test_decrement_to_zero_leaves_the_first_hump_alone():
    """decrement -> 0 (its least value, 1e-6): the later humps vanish; the train is its first hump
    (cycles = 1) to the last digit. (It is not the paper's hump, cycles = 1 at decrement 1: p_m is
    the envelope at t = 0 and the hump itself shrinks, docs/scenes.md.)"""
    for p_m in (50e9, 500e9):  # amplitudes whose vanishing hump still compacts
        endless = Prepared(make_scene(p_m=p_m, decrement=DECREMENT_MIN)).result()
        one = Prepared(make_scene(p_m=p_m, decrement=DECREMENT_MIN, cycles=1)).result()
        assert endless.rho_end > make_scene().powder.rho0 * 1.01
        assert endless.summary() == one.summary()


def test_a_sampled_sin2_trace_reproduces_sin2():
    """10^4 points per period: the end state of sin^2 within 1e-6 (the trace's own interpolation
    error is ~1e-8), with as few steps (the steps see the trace's shape, not its points)."""
    for n, periods, sin2_kw in ((10_001, 1, {"cycles": 1}), (30_001, 3, {})):
        ref = Prepared(make_scene(**sin2_kw))
        r_ref = ref.result()
        tab = Prepared(table_scene(*sampled(n, periods)))
        r = tab.result()
        assert tab.scene.pulse.period == pytest.approx(T, rel=1e-12)  # its first hump
        assert r.ended_by == r_ref.ended_by == "rest"
        assert r.rho_end == pytest.approx(r_ref.rho_end, rel=1e-6)
        assert r.t_end == pytest.approx(r_ref.t_end, rel=1e-6)
        assert tab.steps <= 1.2 * ref.steps
    for d in (0.9, 0.5):  # a damped train too
        r_ref = Prepared(make_scene(decrement=d)).result()
        r = Prepared(table_scene(*sampled(40_001, 4, decrement=d))).result()
        assert r.rho_end == pytest.approx(r_ref.rho_end, rel=1e-6)


def test_a_coarse_trace_against_an_integration_onto_each_of_its_points():
    """60 points over a hump and a half of a rough trace: the kernel (the trace through its impulse
    in each step) against solve_ivp restarted at every point of the trace (DOP853, rtol 1e-12:
    the piecewise-linear pressure integrated exactly, segment by segment), converging with rtol."""
    rng = np.random.default_rng(5)
    t = np.linspace(0.0, 1.5 * T, 60)
    p = 0.6e9 * np.sin(np.pi * t / T) ** 2 * (1.0 + 0.2 * rng.uniform(-1, 1, t.size))
    s = table_scene(t, p)
    par, b = Prepared(s).par, s.pulse.load()
    t0 = pulse.next_start(0.0, path.resistance(par.R0, par), b)
    R, v = par.R0, 0.0
    stop = lambda _t, y: y[1] if _t > t0 else -1.0  # noqa: E731
    stop.terminal, stop.direction = True, 1
    for a, c in zip([t0, *t[t > t0]], [*t[t > t0], 10 * T], strict=True):
        sol = solve_ivp(lambda x, y: [y[1], path.accel(x, y[0], y[1], b, par)], (a, c), [R, v],
                        method="DOP853", rtol=1e-12, atol=[1e-16, 1e-12], events=stop)
        R, v = sol.y[0, -1], sol.y[1, -1]
        if sol.status == 1:
            break
    assert sol.status == 1
    for rtol, tol in ((1e-10, 2e-9), (1e-12, 3e-10)):
        r = Prepared(s, rtol=rtol).result()
        assert r.stops == 1 and r.ended_by == "rest"
        assert sol.t_events[0][0] == pytest.approx(r.t_end, rel=tol) and R == pytest.approx(r.R[-1], rel=tol)


def test_a_current_trace_reproduces_its_pressure_table():
    """I = sqrt(2 p / mu0) / k at the table's points: the same pressure at the points; between them
    the current is linear, so the pressure is its square (the table's pressure within the
    interpolation's O(dt^2)); the end states agree to 1e-6."""
    k = 2000.0
    for n, periods in ((10_001, 1), (40_001, 4)):
        t, p = sampled(n, periods)
        tab, cur = table_scene(t, p), current_scene(t, np.sqrt(2.0 * p / mu_0) / k, k)
        assert cur.pulse.amplitude == pytest.approx(tab.pulse.amplitude, rel=1e-12)
        assert cur.pulse.period == pytest.approx(tab.pulse.period, rel=1e-12)
        bt, bc = tab.pulse.load(), cur.pulse.load()
        for ti in t[::97]:
            assert pulse.p_c(ti, bc) == pytest.approx(pulse.p_c(ti, bt), rel=1e-12, abs=1e-3)
        a, b = Prepared(tab).result(), Prepared(cur).result()
        assert b.ended_by == a.ended_by and b.rho_end == pytest.approx(a.rho_end, rel=1e-6)
    # a current crossing zero: the pressure falls to zero between two points (a table would not)
    t = np.array([0.0, 1.0, 2.0]) * 1e-6
    b = current_scene(t, [0.0, 1e5, -1e5], k).pulse.load()
    assert pulse.p_c(1.5e-6, b) == pytest.approx(0.0, abs=1e-6 * b.p_m)
    assert b.p_m == pytest.approx(0.5 * mu_0 * (k * 1e5) ** 2, rel=1e-12)


def test_a_trace_starting_and_ending_above_zero():
    """A trace that jumps on at t = 0 (as a step does) and drops off after its last point: the
    powder starts at once; the same load as a step as long as it lasts, less compaction once it
    stops before the motion does."""
    step = Prepared(make_scene(p_m=1e9, shape="step")).result()
    for t_off, same in ((1.5 * step.t_end, True), (0.5 * step.t_end, False)):
        t = np.linspace(0.0, t_off, 201)
        r = Prepared(table_scene(t, np.full(t.size, 0.5e9))).result()
        assert r.t[0] == 0.0 and r.t[1] > 0.0 and r.p_c[0] == 0.5e9 and r.ended_by == "rest"
        if same:
            assert r.rho_end == pytest.approx(step.rho_end, rel=1e-9)
        else:
            assert r.rho_end < step.rho_end * (1 - 1e-3) and r.t_end > t_off


def test_amplitude_scale_and_period_of_a_trace():
    """The amplitude is the trace's peak pressure (given: the trace rescaled to it), the scale a
    factor on the trace, the period its first hump's duration (given: the trace stretched)."""
    t, p = sampled(1001)
    raw = table_scene(t, p).raw
    for over, p_m, T_ in (({}, p.max(), T), ({"scale": 2.0}, 2 * p.max(), T),
                          ({"amplitude": 0.8e9}, 0.8e9, T), ({"period": 40e-6}, p.max(), 40e-6)):
        s = scene_from_dict({**raw, "pulse": {**raw["pulse"], **over}})
        assert s.pulse.amplitude == pytest.approx(p_m, rel=1e-12) and s.pulse.period == pytest.approx(T_)
        b = s.pulse.load()
        assert pulse.p_c(T_ / 2, b) == pytest.approx(p_m, rel=1e-12)  # the (stretched) peak
        assert pulse.p_c(T_ * 1.0001, b) == 0.0  # 0 after the last point
    # a design varies one number in Pa, the bundle's amplitude, whatever the shape
    P = Prepared(table_scene(t, p))
    assert P.run(P.at(0.2e9)).R_end > P.run(P.at(0.6e9)).R_end


def test_to_dict_round_trips_a_trace_and_keeps_its_physics():
    t, p = sampled(501, 2)
    for s in (table_scene(t, p), current_scene(t, np.sqrt(2 * p / mu_0) / 1e3, 1e3),
              make_scene(decrement=0.5, cycles=3)):
        again = scene_from_dict(s.to_dict())
        assert again == s and again.hash() == s.hash()
        assert Prepared(again).result().summary() == Prepared(s).result().summary()


def test_the_kernels_bundles_are_named_across_the_boundary():
    P = Prepared(make_scene())
    end = P.run(P.pulse)
    assert isinstance(end, kernel.End) and end.code == kernel.END_REST and end.attempts == P.steps
    assert isinstance(P.par, path.Path) and P.par.R0 == 10e-3 and P.par.R_min < P.par.R_sw < P.par.R0


def shortest_rise_by_hand(t, g, rise):
    """The shortest rise by ``rise`` over all pairs of points, or within one segment (O(n^2))."""
    best = math.inf
    for j in range(1, t.size):
        if g[j] - g[j - 1] >= rise:
            best = min(best, (t[j] - t[j - 1]) * rise / (g[j] - g[j - 1]))
        for i in range(j):
            if g[j] - g[i] >= rise:
                best = min(best, t[j] - t[i])
    return best


def test_rise_time_of_sin2_and_of_a_trace_sampled_from_it():
    """sin^2 rises by half its peak fastest from 1/4 to 3/4 of it, symmetric about its steepest
    point T/4: sin^2(pi/3) - sin^2(pi/6) = 1/2, so T/6 (the implicit FE's step limit for traces,
    fem.auto.implicit_max_step); a table sampled from it gives T/6 within one sample spacing, a
    current trace of the same pressure the same, a 0.3 % noise on it does not count as a rise."""
    b = pulse.sin2(0.5e9, T)
    assert pulse.rise_time(b) == T / 6.0
    assert math.sin(math.pi / 3) ** 2 - math.sin(math.pi / 6) ** 2 == pytest.approx(0.5, rel=1e-15)
    assert pulse.rise_time(pulse.step(1e9)) == 0.0
    t, p = sampled(2001, 2)
    tab = table_scene(t, p).pulse.load()
    assert abs(pulse.rise_time(tab) - T / 6.0) <= t[1] - t[0]
    k = 2000.0
    cur = current_scene(t, np.sqrt(2.0 * p / mu_0) / k, k).pulse.load()
    assert pulse.rise_time(cur) == pytest.approx(pulse.rise_time(tab), rel=1e-9)
    noisy = p * (1.0 + 0.003 * np.random.default_rng(5).standard_normal(p.size))
    assert pulse.rise_time(table_scene(t, np.abs(noisy)).pulse.load()) == pytest.approx(T / 6.0, rel=0.01)
    # a table rising within 1 ns to its peak rises by half of it in 0.5 ns (inside one segment)
    sharp = table_scene([0.0, 1e-9, 10e-6, 29e-6], [0.0, 0.5e9, 0.4e9, 0.0]).pulse.load()
    assert pulse.rise_time(sharp) == pytest.approx(0.5e-9, rel=1e-9)


@pytest.mark.parametrize("seed", range(8))
def test_theshortest_rise_in_one_pass_is_the_shortest_over_all_pairs(seed):
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.1, 1.0, 40))
    g = rng.uniform(0.0, 1.0, 40) * (rng.uniform(size=40) > 0.2)
    for rise in (0.3, 0.5, 0.9, 1.5):
        assert pulse.shortest_rise(t, g, rise) == shortest_rise_by_hand(t, g, rise)
