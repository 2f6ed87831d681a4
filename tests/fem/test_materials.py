"""Constitutive updates of the FE model (docs/fem.md "Powder", "Copper shell")."""
import math

import numpy as np
import pytest

from fem.materials import compile_hardening, copper_update, tau0_eval
from fem.skorokhod import powder_cache, powder_return, powder_update
from lumped import copper
from lumped.hardening import TableHardening
from lumped.porosity import Psi, phi
from lumped.powders import ALPHA_AM, AM
from lumped.uniform import UniformPath, p_el, theta_of_R


@pytest.mark.parametrize("powder", [AM, ALPHA_AM])
def test_compiled_hardening_matches_law(powder):
    """The compiled spline of tau0 reproduces the lumped law (the one definition) to 1e-7 tau0_max."""
    law = powder.hardening
    hx, hc, G_hi = compile_hardening(law)
    G = np.r_[0.0, np.geomspace(1e-10, 3 * G_hi, 4000)]
    got = np.array([tau0_eval(hx, hc, G_hi, g)[0] for g in G])
    assert np.max(np.abs(got - law.tau0(G))) <= 1e-7 * law.tau0_max
    d = np.array([tau0_eval(hx, hc, G_hi, g)[1] for g in G[G > 1e-4]])
    assert np.allclose(d, law.dtau0(G[G > 1e-4]), rtol=1e-4, atol=1e-6 * law.tau0_max)


def test_compiled_table_hardening():
    law = TableHardening((0.0, 0.1, 0.3, 1.0), (0.0, 2e8, 5e8, 6e8))
    hx, hc, G_hi = compile_hardening(law)
    G = np.linspace(0, 2, 777)
    got = np.array([tau0_eval(hx, hc, G_hi, g)[0] for g in G])
    assert np.max(np.abs(got - law.tau0(G))) <= 1e-5 * law.tau0_max


def _powder_step(sig_n, theta, Gamma, deps, scale=1.0, powder=AM, frozen=False):
    """One return mapping: the implicit integrator's (surface at the end-of-step porosity), or with
    ``frozen`` the explicit one's (surface at the start-of-step porosity)."""
    hx, hc, G_hi = compile_hardening(powder.hardening)
    sig = np.empty(3)
    D = np.empty((3, 3))
    dp = np.empty(3)
    sig_n, deps = np.asarray(sig_n, float), np.asarray(deps, float)
    if frozen:
        cache = powder_cache(theta, Gamma, powder.E_s * scale, powder.nu_s, hx, hc, G_hi)
        out = powder_return(sig_n, theta, Gamma, deps, *cache, hx, hc, G_hi, True, sig, D, dp)
    else:
        out = powder_update(sig_n, theta, Gamma, deps, powder.E_s * scale, powder.nu_s, hx, hc, G_hi, True,
                            sig, D, dp)
    return out, sig, D, dp


def _on_surface(direction, theta, Gamma):
    """The stress along ``direction`` on the yield surface at (theta, Gamma0) (0 at Gamma0 = 0)."""
    m = direction.mean()
    s = direction - m
    F1 = s @ s / phi(theta) + m * m / Psi(theta)
    return direction * math.sqrt((1 - theta) / F1) * float(AM.hardening.tau0(Gamma))


@pytest.mark.parametrize("frozen", [False, True])
@pytest.mark.parametrize("theta,Gamma", [(0.54224, 0.0), (0.4, 0.3), (0.1, 1.0), (0.01, 1.5)])
@pytest.mark.parametrize("deps", [(-1e-3, -1e-3, 0.0), (-2e-3, 5e-4, 0.0), (3e-4, -1e-3, 0.0)])
def test_return_mapping_on_yield_surface(theta, Gamma, deps, frozen):
    """After a plastic step the stress is on the yield surface F = 0, dGamma0 = 2 tau0 dlambda
    (tau0 at the new Gamma0), the plastic strain is the associated flow
    dlambda (2 s/phi + 2 sigma_m/(3 Psi) I), and dGamma0 equals the hardening rate
    sqrt(phi d'p:d'p + Psi (tr dp)^2) / sqrt(1 - theta) (docs/fem.md), all at the end-of-step
    porosity (the implicit integrator's return mapping) or, ``frozen``, at the start-of-step one
    (the explicit integrator's)."""
    law = AM.hardening
    deps = np.asarray(deps)
    nu = AM.nu_s  # start on the surface, in the direction the elastic increment points to
    sig_n = _on_surface(nu / (1 - 2 * nu) * deps.sum() + deps + np.array([0, 0, 0.3 * deps.sum()]), theta,
                        Gamma)
    (th1, G1, dl, g), sig, D, dp = _powder_step(sig_n, theta, Gamma, deps, frozen=frozen)
    assert dl > 0 and g > 0
    th_s = theta if frozen else th1  # the porosity of the yield surface
    ph, Ps = phi(th_s), Psi(th_s)
    m = sig.mean()
    s = sig - m
    tau = law.tau0(G1)
    F = s @ s / ph + m * m / Ps - (1 - th_s) * tau ** 2
    # tau0 of the law vs its compiled spline (1e-7 tau0_max, test above): F to 1e-6 relative
    assert abs(F) <= 1e-6 * (1 - th_s) * tau ** 2
    assert g == pytest.approx(2 * tau * dl, rel=1e-7)  # with the law's tau0
    flow = dl * (2 * s / ph + 2 * m / (3 * Ps))
    assert np.allclose(dp, flow, rtol=1e-10, atol=1e-16)
    dev = dp - dp.mean()
    rate = math.sqrt(ph * dev @ dev + Ps * dp.sum() ** 2) / math.sqrt(1 - th_s)
    assert g == pytest.approx(rate, rel=1e-8)
    # porosity from the plastic volume change: 1 - theta1 = (1 - theta) exp(-tr dp)
    assert 1 - th1 == pytest.approx((1 - theta) * math.exp(-dp.sum()), rel=1e-14)


def test_return_mapping_elastic_inside():
    (th1, G1, dl, g), sig, D, dp = _powder_step([-1e8, -1e8, -1e8], 0.3, 0.5, [1e-5, 1e-5, 0.0])
    assert dl == 0 and g == 0 and th1 == 0.3 and np.all(dp == 0)


@pytest.mark.parametrize("deps", [(-1e-3, -1e-3, 0.0), (-2e-3, 5e-4, 0.0)])
@pytest.mark.parametrize("sig_n,theta,Gamma", [([-1e7, -2e7, -1.5e7], 0.4, 0.3),
                                               ([0.0, 0.0, 0.0], AM.theta0, 0.05)])
def test_powder_tangent_matches_finite_differences(deps, sig_n, theta, Gamma):
    """The consistent tangent of the implicit integrator's return mapping (the end-of-step
    porosity's response included) is the derivative of its stress, by central differences; the
    loose powder's step changes the porosity most."""
    deps = np.array(deps)
    _, sig, D, _ = _powder_step(sig_n, theta, Gamma, deps)
    h = 1e-9
    for j in range(2):
        e = np.zeros(3)
        e[j] = h
        sp = _powder_step(sig_n, theta, Gamma, deps + e)[1]
        sm = _powder_step(sig_n, theta, Gamma, deps - e)[1]
        assert np.allclose(D[:, j], (sp - sm) / (2 * h), rtol=1e-5, atol=1e-6 * np.abs(D).max())


def test_rigid_limit_reproduces_lumped_law_on_uniform_path():
    """Prescribed uniform compaction (eq. 6) of the material point at the interface R, stiff
    elasticity (E x 1e4): the return mapping gives -sigma_r = p_el of eq. (4) at R, Gamma0 of
    eq. (5), and the porosity of eq. (6) (mass exact)."""
    r_m, R0, theta0 = 1e-3, 10e-3, AM.theta0
    path = UniformPath(r_m, R0, theta0, AM.hardening)
    hx, hc, G_hi = compile_hardening(AM.hardening)
    sig = np.zeros(3)
    theta, Gamma = theta0, 0.0
    new = np.empty(3)
    D = np.empty((3, 3))
    dp = np.empty(3)
    Rs = np.linspace(R0, 7.0e-3, 6001)  # down to theta ~ 0.08
    checked = 0
    for k in range(1, Rs.size):
        Ra, Rb = Rs[k - 1], Rs[k]
        # a material point at the interface: hoop and radial log strains of the uniform field
        # (r^2 - r_m^2 = c (r0^2 - r_m^2): dr/dr0 = r0 c / r with c = (R^2 - r_m^2)/(R0^2 - r_m^2))
        ca, cb = (Ra ** 2 - r_m ** 2) / (R0 ** 2 - r_m ** 2), (Rb ** 2 - r_m ** 2) / (R0 ** 2 - r_m ** 2)
        deps = np.array([math.log((cb / Rb) / (ca / Ra)), math.log(Rb / Ra), 0.0])
        theta, Gamma, dl, g = powder_update(sig, theta, Gamma, deps, AM.E_s * 1e4, AM.nu_s, hx, hc, G_hi,
                                            False, new, D, dp)
        sig[:] = new
        if k % 500 == 0:
            th_kin = theta_of_R(Rb, r_m, R0, theta0)
            assert theta == pytest.approx(th_kin, abs=2e-4)
            assert Gamma == pytest.approx(float(path.Gamma0(th_kin)), rel=2e-3)
            ref = p_el(th_kin, Rb, r_m, float(path.tau0(th_kin)))
            assert -sig[0] == pytest.approx(ref, rel=3e-3)
            checked += 1
    assert checked == 12


def test_copper_radial_return():
    """Mises radial return: on the yield surface sigma_y(eps_p) of lumped.copper, the tangent is
    the derivative of the update, and the no-hardening option keeps sigma_y(0)."""
    sig_n = np.array([-1e7, -3e7, -2e7])
    deps = np.array([2e-3, -3e-3, 0.0])
    sig, D, dp = np.empty(3), np.empty((3, 3)), np.empty(3)
    de = copper_update(sig_n, 0.01, deps, copper.E, copper.nu, True, True, sig, D, dp)
    assert de > 0
    s = sig - sig.mean()
    assert math.sqrt(1.5 * s @ s) == pytest.approx(copper.sigma_y(0.01 + de), rel=1e-12)
    assert math.sqrt(2 / 3 * dp @ dp) == pytest.approx(de, rel=1e-12)
    h = 1e-10
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        sp, sm = np.empty(3), np.empty(3)
        copper_update(sig_n, 0.01, deps + e, copper.E, copper.nu, True, False, sp, D.copy(), dp)
        copper_update(sig_n, 0.01, deps - e, copper.E, copper.nu, True, False, sm, D.copy(), dp)
        assert np.allclose(D[:, j], (sp - sm) / (2 * h), rtol=1e-5, atol=1e-6 * copper.E)
    copper_update(sig_n, 0.01, deps, copper.E, copper.nu, False, False, sig, D, dp)
    s = sig - sig.mean()
    assert math.sqrt(1.5 * s @ s) == pytest.approx(copper.sigma_y(0.0), rel=1e-12)


def test_powder_cache_dense_limit():
    K, G, ph, iPs, tau = powder_cache(0.0, 1.0, AM.E_s, AM.nu_s, *compile_hardening(AM.hardening))
    assert iPs == 0.0 and ph == 1.0 and K > G > 0


@pytest.mark.parametrize("powder", [AM, ALPHA_AM])
def test_spline_return_agrees_with_the_bracketing_solve(powder):
    """The return's solve on the compiled law's own variable (fem.skorokhod.spline_return: Newton
    on one cubic per interval) against the bracketing solve on Gamma0 it falls back on: the same
    hardening increment within both tolerances (1e-9 relative) over 2000 yielding states, from the
    loose powder's first hardening to near the law's saturation, with increments from 1e-9 to 10
    times Gamma0, so that the iteration crosses the law's intervals, and comes back across them."""
    from fem.skorokhod import bracket_return, spline_start, yield_check, yield_return

    hx, hc, G_hi = compile_hardening(powder.hardening)
    rng = np.random.default_rng(27)
    checked = 0
    for _ in range(2000):
        theta = rng.uniform(0.02, powder.theta0)
        Gamma = G_hi * 10.0 ** rng.uniform(-8.0, -0.1)
        K, G, ph, iPs, tau = powder_cache(theta, Gamma, powder.E_s, powder.nu_s, hx, hc, G_hi)
        # a stress on the surface, loaded by a strain increment of the size a step may take
        d = rng.normal(size=3)
        s = d - d.mean()
        m = -abs(rng.normal()) * 1e8
        scale = math.sqrt((1 - theta) * tau * tau / (s @ s / ph + m * m * iPs))
        deps = -np.abs(rng.normal(size=3)) * 10.0 ** rng.uniform(-7.0, -2.0)
        lam = K - 2.0 * G / 3.0
        trial = (s + m) * scale + lam * deps.sum() + 2.0 * G * deps
        inside, mt, s0, s1, s2, ss = yield_check(*trial, 1.0 / ph, iPs, (1 - theta) * tau * tau)
        if inside:
            continue
        s_n, j, _, t1, t2, t3 = spline_start(Gamma, hx, hc, G_hi)
        fast = yield_return(mt, s0, s1, s2, ss, *deps, Gamma, K, G, 1 - theta, math.sqrt(1 - theta), ph,
                            1 / ph, iPs, tau, (s_n, j, t1, t2, t3), hx, hc, G_hi)
        slow = bracket_return(mt, s0, s1, s2, ss, *deps, Gamma, K, G, 1 - theta, ph, iPs, tau, hx, hc, G_hi)
        assert fast[0] == pytest.approx(slow[0], rel=1e-9)
        assert fast[2] == pytest.approx(slow[2], rel=1e-12)  # tau0 at Gamma0 + g
        checked += 1
    assert checked > 1500
