"""Eq. (1) approaches its limit forms (12), (13), thin shell, (14); the four scale laws of docs/model.md."""
import math

import numpy as np
import pytest

from helpers import make_scene
from lumped import copper
from lumped.hardening import uniaxial_Gamma0
from lumped.limits import thick_shell_acceleration, thin_layer_acceleration, thin_shell_terms
from lumped.motion import acceleration, acceleration_no_rod
from lumped.powders import AM
from lumped.scene import with_overrides
from lumped.solver import Prepared, solve
from lumped.uniform import R_of_theta, UniformPath

RHO_C = copper.rho_c


def shell_terms(R, R_c):
    S1 = 2 * math.log(R_c / R)
    return S1, S1 - 1 + (R / R_c) ** 2


def test_no_rod_limit_12():
    R, v, th, dp = 8e-3, -120.0, 0.3, 2e8
    rho = 3660 * (1 - th)
    S1, S2 = shell_terms(R, 9.5e-3)
    a12 = acceleration_no_rod(R, v, rho, RHO_C, dp, S1, S2)
    diffs = [abs(acceleration(R, v, th, rho, RHO_C, eps * R, dp, S1, S2) / a12 - 1)
             for eps in (1e-2, 1e-3, 1e-4)]
    assert diffs[0] > diffs[1] > diffs[2] and diffs[2] < 1e-6
    assert diffs[0] / diffs[2] > 1e3  # second order in r_m/R (with a log)


def test_thin_layer_limit_13_and_uniaxial_hardening():
    R0, R_c, th, dp = 10e-3, 11e-3, 0.4, 1e8
    rho = 3660 * (1 - th)
    S1, S2 = shell_terms(R0, R_c)
    a13 = thin_layer_acceleration(R0, R_c, dp)
    diffs = [abs(acceleration(R0, 0.0, th, rho, RHO_C, R0 - h0, dp, S1, S2) / a13 - 1)
             for h0 in (1e-5, 1e-6, 1e-7)]
    assert diffs[0] > diffs[1] > diffs[2] and diffs[2] < 1e-4
    assert diffs[0] / diffs[1] == pytest.approx(10, rel=0.1)  # first order in h0
    # the path (5) tends to the uniaxial Gamma0 as r_m -> R0
    ref = uniaxial_Gamma0(0.2, AM.theta0)
    rel = [abs(UniformPath(R0 - h0, R0, AM.theta0, AM.hardening).Gamma0(0.2) / ref - 1)
           for h0 in (1e-5, 1e-6, 1e-7)]
    assert rel[0] > rel[1] > rel[2] and rel[2] < 1e-5


def test_thin_shell_limit():
    R0, th = 10e-3, 0.3
    R = R_of_theta(th, 1e-3, R0, AM.theta0)
    rho = 3660 * (1 - th)
    rel_p, rel_a = [], []
    for d0 in (1e-4, 1e-5, 1e-6):
        R_c = math.sqrt((R0 + d0) ** 2 + R**2 - R0**2)
        p_full = copper.p_c_el(R, R_c, R0)
        p_thin, S1t, S2t = thin_shell_terms(R, R0, d0)
        rel_p.append(abs(p_thin / p_full - 1))
        dp_f, dp_t = 3e8 - p_full, 3e8 - p_thin
        a_full = acceleration(R, -100.0, th, rho, RHO_C, 1e-3, dp_f, *shell_terms(R, R_c))
        a_thin = acceleration(R, -100.0, th, rho, RHO_C, 1e-3, dp_t, S1t, S2t)
        rel_a.append(abs(a_thin / a_full - 1))
    assert rel_p[0] > rel_p[1] > rel_p[2] and rel_p[2] < 1e-3
    assert rel_p[0] / rel_p[1] == pytest.approx(10, rel=0.1)  # (3) -> thin form: first order in Delta0
    assert rel_a[0] > rel_a[1] > rel_a[2] and rel_a[2] < 1e-6
    assert rel_a[0] / rel_a[1] > 9  # at least first order


def test_thick_shell_limit_14():
    R, v, th = 9e-3, -80.0, 0.3
    rho = 3660 * (1 - th)
    rel = []
    for k in (1e2, 1e5, 1e10):
        R_c = k * R
        dp = 5e8 - copper.p_c_el(R, R_c, 10e-3)
        a1 = acceleration(R, v, th, rho, RHO_C, 1e-3, dp, *shell_terms(R, R_c))
        rel.append(abs(thick_shell_acceleration(R, v, R_c, dp) / a1 - 1))
    assert rel[0] > rel[1] > rel[2] and rel[2] < 0.05  # falls like 1/ln(R_c/R)


@pytest.mark.parametrize("T", [10e-6, 29e-6, 80e-6])
def test_scale_law_1_radii_and_period(T):
    s = make_scene(T=T)
    k = 3.0
    big = with_overrides(s, {"geometry.rod_radius": 3e-3, "geometry.powder_radius": 30e-3,
                             "geometry.shell_radius": 33e-3, "pulse.period": k * T})
    assert solve(big).rho_end == pytest.approx(solve(s).rho_end, rel=1e-7)


def optimal_period(scene, lo, hi):
    """Golden-section search of the period that maximises rho_end."""
    prepared = Prepared(scene)
    f = lambda T: -prepared.result(prepared.at(scene.pulse.amplitude, T)).rho_end  # noqa: E731
    g = (math.sqrt(5) - 1) / 2
    a, b = lo, hi
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = f(c), f(d)
    while b - a > 1e-4 * (a + b):
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = f(d)
    return 0.5 * (a + b)


def test_scale_law_2_thin_layer_optimal_period_goes_like_sqrt_h0():
    T = []
    for h0 in (0.02e-3, 0.08e-3):
        s = make_scene(powder="alpha-AM", p_m=0.3e9, r_m=10e-3 - h0)
        T.append(optimal_period(s, 0.3e-6, 6e-6))
    assert T[1] / T[0] == pytest.approx(2.0, rel=0.05)


def test_scale_law_3_thick_shell_curves_collapse_in_reduced_period():
    peaks = []
    for k in (10.0, 30.0):
        s = make_scene(powder="alpha-AM", p_m=0.3e9, R_c0=k * 10e-3)
        T_opt = optimal_period(s, 60e-6, 400e-6)
        peaks.append((T_opt / math.sqrt(math.log(k)), Prepared(s).result(s.pulse.load(0.3e9, T_opt)).rho_end))
    assert peaks[1][0] == pytest.approx(peaks[0][0], rel=0.03)
    assert peaks[1][1] == pytest.approx(peaks[0][1], rel=0.003)


def test_scale_law_4_zero_slope_at_small_rod():
    base = make_scene(r_m=0.0, R_c0=11e-3)
    rho0 = solve(base).rho_end
    eps = np.array([0.01, 0.02, 0.04]) * 10e-3
    d = np.array([solve(with_overrides(base, {"geometry.rod_radius": e})).rho_end - rho0 for e in eps])
    slope = d / eps
    assert abs(slope[0]) < abs(slope[1]) < abs(slope[2])  # the slope vanishes as r_m -> 0
    assert 2.5 < d[2] / d[1] < 5.0  # ~ r_m^2 (with a log), no linear term
