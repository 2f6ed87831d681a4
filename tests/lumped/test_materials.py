"""Material laws: porosity functions (2), hardening laws, copper (3), the uniform path (4)-(6)."""
import math

import numpy as np
import pytest
from scipy.integrate import quad

from lumped import copper
from lumped.hardening import (
    SaturatingHardening,
    TableHardening,
    hardening_from_compaction_curve,
    uniaxial_Gamma0,
    uniaxial_pressure_factor,
)
from lumped.porosity import Psi, phi
from lumped.powders import ALPHA_AM, AM
from lumped.uniform import R_of_theta, UniformPath, dGamma0_dtheta, p_el, theta_of_R


def test_porosity_functions_values_and_limits():
    assert phi(0.0) == 1.0
    assert phi(0.5) == pytest.approx(0.5 ** (5 / 3), rel=1e-15)
    assert Psi(0.5) == pytest.approx((2 / 3) * (1 - 0.5 + 0.125) / 0.5 * 0.5 ** (5 / 3), rel=1e-14)
    th = np.array([1e-8, 1e-6])
    assert np.allclose(Psi(th) * th, 2 / 3, rtol=1e-5)  # Psi ~ 2/(3 theta) as theta -> 0
    assert np.all(np.diff(Psi(np.linspace(0.05, 0.9, 50))) < 0)


def test_saturating_law_values_saturation_and_derivative():
    h = AM.hardening
    assert h.tau0(0.0) == 0.0
    assert h.tau0(100.0) == pytest.approx(h.tau0_max, rel=1e-12)
    G = np.linspace(0.05, 3, 40)
    fd = (h.tau0(G + 1e-7) - h.tau0(G - 1e-7)) / 2e-7
    assert np.allclose(h.dtau0(G), fd, rtol=1e-6)
    assert np.isinf(h.dtau0(0.0))  # n < 1: infinite slope at the start
    with pytest.raises(ValueError):
        SaturatingHardening(-1.0, 0.3, 0.8)


def test_table_law_is_monotone_and_saturates():
    h = TableHardening((0.0, 0.2, 0.5, 1.0), (0.0, 0.5e9, 0.8e9, 1.0e9))
    G = np.linspace(0, 2, 400)
    assert np.all(np.diff(h.tau0(G)) >= -1e-6)
    assert h.tau0(0.5) == pytest.approx(0.8e9)
    assert h.tau0(5.0) == h.tau0_max == 1.0e9
    assert h.dtau0(5.0) == 0.0
    for bad in (((0.1, 0.5), (0.0, 1.0)), ((0.0, 0.5), (1.0, 0.5)), ((0.0,), (1.0,))):
        with pytest.raises(ValueError):
            TableHardening(*bad)


def test_law_from_uniaxial_compaction_curve_recovers_the_law_that_made_it():
    """Method of [1]: a curve p(rho) made from a known law gives that law back, point by point."""
    law, theta0, rho_max = AM.hardening, AM.theta0, AM.rho_max
    theta = np.linspace(theta0 - 0.02, 0.05, 25)
    G = np.array([uniaxial_Gamma0(t, theta0) for t in theta])
    p = law.tau0(G) * uniaxial_pressure_factor(theta)
    rebuilt = hardening_from_compaction_curve(rho_max * (1 - theta), p, rho_max, theta0)
    assert np.allclose(rebuilt.Gamma0[1:], G, rtol=1e-10)
    assert np.allclose(rebuilt.tau0(G), law.tau0(G), rtol=1e-10)
    with pytest.raises(ValueError):
        hardening_from_compaction_curve([1000.0, 900.0], [1e6, 2e6], rho_max, theta0)


def test_copper_eq3_start_value_and_thick_limit():
    # at R = R0 the inner strain is 0: p_c,el = (1 - R0^2/R_c0^2) K / sqrt(3)
    assert copper.p_c_el(10e-3, 11e-3, 10e-3) == pytest.approx(
        (1 - (10 / 11) ** 2) * copper.K / math.sqrt(3), rel=1e-14)
    assert copper.p_c_el(10e-3, 1e3, 10e-3) == pytest.approx(copper.K / math.sqrt(3), rel=1e-9)  # ~31 MPa
    assert copper.sigma_y(0.0) == pytest.approx(10 * copper.K * 0.1)


def test_uniform_kinematics_and_its_inverse():
    r_m, R0, th0 = 1e-3, 10e-3, 0.5
    R = R_of_theta(0.2, r_m, R0, th0)
    assert theta_of_R(R, r_m, R0, th0) == pytest.approx(0.2, abs=1e-15)  # (6) and its inverse agree
    assert theta_of_R(R0, r_m, R0, th0) == pytest.approx(th0, abs=1e-15)
    assert theta_of_R(R_of_theta(0.0, r_m, R0, th0), r_m, R0, th0) == pytest.approx(0.0, abs=1e-15)


@pytest.mark.parametrize("powder,r_m", [(AM, 1e-3), (ALPHA_AM, 0.0), (AM, 8e-3)])
def test_Gamma0_path_matches_quadrature_and_is_finite_at_zero(powder, r_m):
    path = UniformPath(r_m, 10e-3, powder.theta0, powder.hardening)
    for th in (0.0, 1e-7, 0.1, 0.3, powder.theta0 - 1e-3):
        # reference: adaptive quadrature in theta = s^2 (removes the theta^(-1/2) singularity)
        ref = quad(lambda s: -2 * s * dGamma0_dtheta(s * s, R_of_theta(s * s, r_m, 10e-3, powder.theta0),
                                                     r_m),
                   math.sqrt(th), math.sqrt(powder.theta0), epsrel=1e-13, limit=500)[0]
        assert path.Gamma0(th) == pytest.approx(ref, rel=1e-10, abs=1e-14)
    assert np.isfinite(path.Gamma0(0.0)) and 1.0 < path.Gamma0(0.0) < 2.0
    th = np.linspace(0, powder.theta0, 5001)
    assert (np.max(np.abs(path.tau0(th) - powder.hardening.tau0(path.Gamma0(th))))
            < 1e-5 * powder.hardening.tau0_max)


def test_p_el_eq4_without_rod_and_thin_layer_forms():
    th, tau0 = 0.3, 1e9
    # r_m = 0: p_el = sqrt((1 - theta)(Psi + phi/6)) tau0
    assert p_el(th, 5e-3, 0.0, tau0) == pytest.approx(math.sqrt((1 - th) * (Psi(th) + phi(th) / 6)) * tau0,
                                                      rel=1e-14)
    # r_m -> R: the uniaxial form tau0 sqrt((Psi + 2 phi/3)(1 - theta))
    assert p_el(th, 5e-3, 5e-3 * (1 - 1e-9), tau0) == pytest.approx(uniaxial_pressure_factor(th) * tau0,
                                                                    rel=1e-8)


def test_uniform_material_points_move_with_the_uniform_velocity_field():
    """d/dt of the material map (6) is the velocity field of docs/model.md, in powder and shell."""
    from lumped.uniform import R_c_of_R, powder_point_radius, uniform_velocity

    r_m, R0, R_c0 = 1e-3, 10e-3, 11e-3
    r0 = np.linspace(r_m, R0, 7)
    r0s = np.linspace(R0, R_c0, 4)[1:]
    R, v0, dt = 8e-3, -150.0, 1e-9
    for pos in (lambda R: powder_point_radius(r0, R, r_m, R0), lambda R: R_c_of_R(R, R0, r0s)):
        fd = (pos(R + v0 * dt) - pos(R - v0 * dt)) / (2 * dt)
        assert np.allclose(uniform_velocity(pos(R), R, v0, r_m), fd, rtol=1e-6, atol=1e-9)
    # the map keeps each powder ring's mass: rho (r_b^2 - r_a^2) is the same for every ring
    r = powder_point_radius(r0, R, r_m, R0)
    rings = (1 - theta_of_R(R, r_m, R0, 0.5)) * np.diff(r**2) / ((1 - 0.5) * np.diff(r0**2))
    assert np.allclose(rings, 1.0, rtol=1e-12)
