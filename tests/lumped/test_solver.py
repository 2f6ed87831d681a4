"""The lumped solver: the first integral of (1) under a constant load, the end-state logic
(rest, creep, zero porosity, finite trains), the low-porosity solution (9)-(10), accuracy and robustness."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from helpers import make_scene
from lumped import copper, motion
from lumped.path import resistance as path_resistance_at
from lumped.pulse import p_c
from lumped.scene import with_overrides
from lumped.solver import Prepared, solve
from lumped.threshold import p_m0
from lumped.uniform import R_c_of_R, R_of_theta, UniformPath, p_el, theta_of_R
from lumped.zero_porosity import finish


def resistance(scene, R):
    P = Prepared(scene)
    return path_resistance_at(R, P.par)


def direct_acceleration(scene, path, R, v, p_c):
    """a0 of eq. (1) / (12) evaluated from its parts (uniform path, (3), (4), (6)), not the kernel's
    tables."""
    g, pw = scene.geometry, scene.powder
    theta = theta_of_R(R, g.rod_radius, g.powder_radius, pw.theta0)
    dp = p_c - p_el(theta, R, g.rod_radius, float(path.tau0(theta)))
    S1 = S2 = 0.0
    if g.has_shell:
        R_c = R_c_of_R(R, g.powder_radius, g.shell_radius)
        dp -= copper.p_c_el(R, R_c, g.powder_radius)
        S1 = 2.0 * math.log(R_c / R)
        S2 = S1 - 1.0 + (R / R_c) ** 2
    return motion.acceleration(R, v, theta, pw.rho_max * (1.0 - theta), copper.rho_c, g.rod_radius, dp,
                               S1, S2)


def first_integral(scene, R_end):
    """Under a constant pressure (step pulse) (1) is autonomous: ``w = v^2`` as a function of ``R``
    obeys ``dw/dR = 2 a0(R, -sqrt(w))`` from ``w(R0) = 0``. Integrated in ``R`` with scipy, apart
    from the kernel's integration in time; returns the dense solution and the stop radius (or None)."""
    g, pw = scene.geometry, scene.powder
    path = UniformPath(g.rod_radius, g.powder_radius, pw.theta0, pw.hardening)
    p_c = 0.5 * scene.pulse.amplitude

    def stop(R, w):
        return w[0]
    stop.terminal, stop.direction = True, -1
    sol = solve_ivp(lambda R, w: [2.0 * direct_acceleration(scene, path, R, -math.sqrt(max(w[0], 0.0)), p_c)],
                    (g.powder_radius, R_end), [0.0], events=stop, rtol=1e-11, atol=1e-16, method="DOP853",
                    dense_output=True)
    return sol, (sol.t_events[0][0] if sol.t_events[0].size else None)


@pytest.mark.parametrize("kw", [{}, {"r_m": 0.0}, {"R_c0": 10e-3}, {"R_c0": 30e-3}, {"r_m": 6e-3}])
def test_step_pulse_follows_the_first_integral_of_the_equation_of_motion(kw):
    """The kernel's trajectory in time (DOP853 on the tabulated (1), stop event) against the first
    integral v^2(R) integrated independently: speeds to 1e-7 of the largest, the stop radius to 1e-8 R0."""
    s = make_scene(shape="step", p_m=1.0e9, **kw)
    r = solve(s)
    assert r.ended_by == "rest" and r.stops == 1
    R0 = s.geometry.powder_radius
    sol, R_stop = first_integral(s, R_of_theta(0.0, s.geometry.rod_radius, R0, s.powder.theta0) * (1 + 1e-9))
    assert R_stop is not None
    v_fi = -np.sqrt(np.maximum(sol.sol(r.R[:-1])[0], 0.0))  # not at the stop: there v ~ sqrt(w)
    assert np.abs(r.v[:-1] - v_fi).max() < 1e-7 * np.abs(r.v).max()
    assert abs(r.R[-1] - R_stop) < 1e-8 * R0 and r.v[-1] == 0.0
    assert resistance(s, r.R[-1]) >= 0.5 * s.pulse.amplitude  # at rest for good under the constant load


def test_impact_speed_at_zero_porosity_is_the_first_integral_there():
    """Above p_m0 (step): the speed at theta = 0 from the hand-over to (10) against v^2(R_min) of the
    first integral (the integrand's theta^(-1/2) singularity is integrable)."""
    s = make_scene(shape="step", p_m=3.0e9)
    r = solve(s)
    assert r.ended_by == "zero_porosity"
    g = s.geometry
    sol, R_stop = first_integral(
        s, R_of_theta(0.0, g.rod_radius, g.powder_radius, s.powder.theta0) * (1 + 1e-12))
    assert R_stop is None
    assert r.impact_speed == pytest.approx(math.sqrt(sol.y[0, -1]), rel=1e-5)


@pytest.mark.parametrize("kw", [{}, {"r_m": 0.0}, {"R_c0": 10e-3}, {"p_m": 1.5e9}, {"T": 2e-6, "p_m": 0.2e9}])
def test_the_powder_never_moves_outwards(kw):
    r = solve(make_scene(**kw))
    assert np.all(np.diff(r.t) >= 0)
    assert np.all(np.diff(r.R) <= 0) and np.all(r.v <= 0)


def test_end_at_rest_cannot_be_moved_by_a_later_period():
    s = make_scene()  # default scene: AM, 0.5 GPa, 29 us
    r = solve(s)
    assert r.ended_by == "rest" and not r.reached_zero
    assert resistance(s, r.R[-1]) >= s.pulse.amplitude
    assert s.powder.rho0 < r.rho_end < s.powder.rho_max


def test_creep_ends_at_the_quasi_static_state_and_finite_trains_approach_it_from_below():
    s = make_scene(p_m=0.039e9, T=1.14e-6, r_m=6.05e-3)  # stops with p_el + p_c,el < p_m
    r = solve(s)
    assert r.ended_by == "creep" and r.stops >= 2
    R_qs = r.R[-1]
    assert resistance(s, R_qs) == pytest.approx(s.pulse.amplitude, rel=1e-9)
    rho = [solve(with_overrides(s, {"pulse.cycles": n})).rho_end for n in (5, 50, 400)]
    assert rho[0] < rho[1] < rho[2] < r.rho_end  # each period moves it on, never past R_qs
    gaps = r.rho_end - np.array(rho)
    assert gaps[2] < 0.75 * gaps[1] < 0.75 * gaps[0]


def test_finite_trains_end_at_the_first_rest_after_them_and_never_beyond_the_endless_train():
    """Each period can only compact further (the powder never moves outwards): one hump <= two
    humps <= the endless train; a train ends at a rest no remaining pressure can move."""
    for T in (2e-6, 10e-6):
        one, two, endless = (solve(make_scene(T=T, **kw)) for kw in ({"cycles": 1}, {"cycles": 2}, {}))
        assert one.ended_by == two.ended_by == "rest" == endless.ended_by
        assert one.rho_end < two.rho_end <= endless.rho_end
        assert one.t_end < two.t_end  # the second hump moved it again
        s = make_scene(T=T, cycles=1)
        assert resistance(s, one.R[-1]) >= p_c(one.t_end, s.pulse.load())


def test_stick_slip_restarts_from_rest_many_times():
    """Slow pulses: many stops and restarts within the rising pressure, each restart from zero
    excess (the zero-length-step trap of docs/model.md)."""
    r = solve(make_scene(T=10e-3))
    assert r.stops > 3 and r.ended_by == "rest"
    assert np.isfinite(r.rho_end)


def test_low_porosity_solution_10_against_direct_integration_of_9():
    """From (y0, y0'), (9) y'' sqrt(y) = 1 integrated numerically gives the stop point and the
    speed at y = 0 of the closed form (10)."""
    alpha, gamma, R_min = 1.0, 1.0, 0.0  # then L = 1, R = y
    for y0, yp0 in ((1.0, -1.5), (1.0, -2.5), (0.5, -1.0), (0.3, -3.0)):
        reached, R_end, speed, dt = finish(R_min + y0, yp0, R_min, alpha, gamma)
        assert reached == (yp0 * yp0 >= 4 * math.sqrt(y0))
        stop = lambda t, z: z[1]  # noqa: E731
        stop.terminal = True
        hit = lambda t, z: z[0] - 1e-12  # noqa: E731
        hit.terminal = True
        sol = solve_ivp(lambda t, z: [z[1], 1 / math.sqrt(max(z[0], 1e-300))], (0, 100), [y0, yp0],
                        events=[stop, hit], rtol=1e-11, atol=1e-13, method="DOP853")
        if reached:
            assert sol.t_events[1].size == 1
            assert speed == pytest.approx(abs(sol.y_events[1][0][1]), rel=1e-4)
            assert dt == pytest.approx(sol.t_events[1][0], rel=1e-4)
        else:
            assert sol.t_events[0].size == 1
            assert R_end == pytest.approx(sol.y_events[0][0][0], rel=1e-6)
            assert dt == pytest.approx(sol.t_events[0][0], rel=1e-5)


def test_zero_porosity_end_reports_impact_speed_growing_with_amplitude():
    s = make_scene()
    p0 = p_m0(s, rtol=1e-6)
    speeds = [solve(with_overrides(s, {"pulse.amplitude": p0 * f})).impact_speed for f in (1.001, 1.05, 1.3)]
    assert 0 < speeds[0] < speeds[1] < speeds[2]
    below = solve(with_overrides(s, {"pulse.amplitude": p0 * 0.999}))
    assert not below.reached_zero and below.theta_end < 0.01


def test_result_is_converged_in_rtol_and_insensitive_to_the_switch_porosity():
    s = make_scene()
    base = Prepared(s).result(s.pulse.load(0.5e9, 29e-6)).rho_end
    assert Prepared(s, rtol=1e-13).result(s.pulse.load(0.5e9, 29e-6)).rho_end == pytest.approx(base, rel=1e-8)
    p = [p_m0(s, rtol=1e-8, prepared=Prepared(s, theta_switch=ts, rtol=1e-12)) for ts in (1e-3, 1e-4, 1e-9)]
    assert p[1] == pytest.approx(p[2], rel=2e-6) and p[0] == pytest.approx(p[2], rel=5e-5)


def test_hand_over_correction_removes_the_leading_bias():
    """Without the regular part of the acceleration (f = 0), (10) at theta = 1e-3 errs by ~4e-4."""
    from lumped import zero_porosity

    s = make_scene()
    P = Prepared(s, theta_switch=1e-3, rtol=1e-12)
    R, v, par = P.par.R_sw, -150.0, P.par
    corrected = zero_porosity.finish(R, v, par.R_min, par.alpha, par.gamma, 3e9)
    plain = zero_porosity.finish(R, v, par.R_min, par.alpha, par.gamma)
    assert corrected[2] < plain[2]  # a decelerating regular part takes energy
    exact = p_m0(s, rtol=1e-8, prepared=Prepared(s, theta_switch=1e-9, rtol=1e-12))
    assert abs(p_m0(s, rtol=1e-8, prepared=P) / exact - 1) < 5e-5


def test_threshold_refuses_bad_tolerance_and_grows_for_long_pulses():
    s = make_scene()
    with pytest.raises(ValueError):
        p_m0(s, rtol=0.0)
    assert p_m0(s, T=300e-6) > 2 * p_m0(s, T=29e-6)  # p_m0 -> inf as T -> inf (quasi-static)
