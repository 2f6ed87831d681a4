"""Classical solutions: Lame's thick cylinder, the elastic wave's arrival at the
rod, and the elastic-perfectly-plastic thick cylinder. Copper-only tubes (fem.model.tube_model)."""
import dataclasses
import math

import numpy as np
import pytest

from fem.model import tube_model
from fem.settings import FemSettings
from fem.solver import integrate
from lumped import copper

A, B = 5e-3, 10e-3


def implicit(t_max, dt):
    return dataclasses.replace(FemSettings(), integrator="implicit", t_max=t_max, dt=dt, output_every=10 ** 6)


def test_lame_thick_cylinder_quasi_static():
    """External pressure p (a sin^2 pulse of 1 ms, read at its peak: quasi-static, the wave transit
    is ~1 us), free inner surface, plane strain: stresses and displacements of Lame's solution."""
    p = 10e6  # below first yield (Mises 47 MPa at the bore vs sigma_y(0) = 54 MPa)
    r = integrate(tube_model(A, B, 40, p, 1e-3), implicit(0.5e-3, 1e-5))
    assert r.ended_by == "time_cap" and r.t_end == pytest.approx(0.5e-3)
    assert np.all(r.eps_p == 0)
    E, nu = copper.E, copper.nu
    k = p * B * B / (B * B - A * A)
    rc = 0.5 * (r.x[1:] + r.x[:-1])
    sr, st = -k * (1 - A * A / rc ** 2), -k * (1 + A * A / rc ** 2)
    assert np.max(np.abs(r.sigma[:, 0] - sr)) < 1e-3 * k
    assert np.max(np.abs(r.sigma[:, 1] - st)) < 1e-3 * k
    assert np.max(np.abs(r.sigma[:, 2] - nu * (sr + st))) < 1e-3 * k
    rn = r.r0
    srn, stn = -k * (1 - A * A / rn ** 2), -k * (1 + A * A / rn ** 2)
    u = rn * ((1 - nu ** 2) * stn - nu * (1 + nu) * srn) / E
    assert np.max(np.abs((r.x - r.r0) - u)) < 1e-3 * np.abs(u).max()


def test_elastic_wave_arrival_at_rod():
    """A pressure step on a copper tube on a rigid rod (10 -> 20 mm): the radial stress on the rod
    rises when the longitudinal wave, c_L = sqrt((K + 4G/3)/rho), arrives; the arrival (stress
    crossing p: the front doubles at the wall, the crossing is its half height) is
    (R_c0 - r_m)/c_L to a fraction of the element transit time."""
    a, b, p = 10e-3, 20e-3, 5e6
    E, nu = copper.E, copper.nu
    c = math.sqrt(E * (1 - nu) / ((1 + nu) * (1 - 2 * nu)) / copper.rho_c)
    errs = []
    for n in (100, 400):
        h = (b - a) / n
        t_arr = (b - a - h / 2) / c  # to the first element's quadrature point
        m = tube_model(a, b, n, 2 * p, 1.0, shape="step", fixed_inner=True)  # step = p_m / 2
        r = integrate(m, dataclasses.replace(FemSettings(), t_max=1.3 * t_arr, output_every=1))
        t, s0 = r.history["t"], -r.history["sigma_r_inner"]
        assert np.all(s0[t < 0.9 * t_arr] < 0.05 * p)  # nothing before the wave
        i = int(np.argmax(s0 >= p))
        assert s0[i] >= p
        errs.append((t[i] - t_arr) / t_arr)
    # measured: -0.12 % (100 elements), -0.16 % (400); the step's time resolution is ~0.5 h / c_L
    assert abs(errs[0]) < 0.01
    assert abs(errs[1]) < 0.004


@pytest.mark.parametrize("c", [6.5e-3, 8.0e-3])
def test_elastic_perfectly_plastic_thick_cylinder(c):
    """Copper without hardening (test-only option; sigma_y = sigma_y(0)), near-incompressible
    (nu = 0.49: the classical plane-strain solution assumes plastic incompressibility, so that
    Mises gives sigma_theta - sigma_r = -Y, Y = 2 sigma_y/sqrt 3), slowly loaded to
    p = Y [ln(c/a) + (1 - c^2/b^2)/2]: the plastic front stands at c, sigma_r = -Y ln(r/a) inside."""
    sy = copper.sigma_y(0.0)
    Y = 2 * sy / math.sqrt(3)
    p = Y * (math.log(c / A) + 0.5 * (1 - c * c / B ** 2))
    n = 100
    h = (B - A) / n
    r = integrate(tube_model(A, B, n, p, 1e-3, copper_hardening=False, nu=0.49), implicit(0.5e-3, 5e-6))
    rc = 0.5 * (r.x[1:] + r.x[:-1])
    plastic = r.eps_p > 0
    assert plastic[0] and not plastic[-1]
    assert np.all(np.diff(plastic.astype(int)) <= 0)  # one contiguous plastic zone from the bore
    front = r.x[np.nonzero(plastic)[0].max() + 1]
    assert abs(front - c) <= 1.0 * h
    zone = plastic & (rc < c - 2 * h)
    assert np.max(np.abs(r.sigma[zone, 0] + Y * np.log(rc[zone] / A))) < 5e-3 * p
    assert np.max(np.abs(r.sigma[zone, 1] - r.sigma[zone, 0] + Y)) < 2e-3 * Y
    # outer surface: the applied pressure
    assert r.sigma[-1, 0] == pytest.approx(-p, rel=0.02)
