"""Accuracy of the implicit integrator (docs/fem.md, "Accuracy of the implicit integrator"): its
observed order in the step on an elastic tube (HHT-alpha: second order), the return mapping's
order on a material point (backward Euler: first order, the end-of-step porosity's error far
below the start-of-step one's), the powder alone without contacts, the momentum and the energy
of an impact, the energy balance with the algorithmic dissipation booked, and the default
geometry with its contacts against the explicit integrator."""
import dataclasses
import math

import numpy as np
import pytest

from fem import run, scene_from_dict
from fem.contact import FREE, ROD, ActiveSet
from fem.materials import compile_hardening
from fem.model import build_model, tube_model
from fem.settings import FemSettings
from fem.skorokhod import powder_cache, powder_return, powder_update
from fem.solver import integrate
from lumped.powders import AM

T = 29e-6
GEOM = {"rod_radius": 1e-3, "powder_radius": 10e-3, "shell_radius": 11e-3}


def scene(geometry=GEOM, cycles=None, **fem):
    pulse = {"amplitude": 0.5e9, "period": T} | ({} if cycles is None else {"cycles": cycles})
    return scene_from_dict({"geometry": geometry, "powder": {"name": "AM"}, "pulse": pulse, "fem": fem})


def implicit(k, t_max, alpha=-1.0 / 3.0):
    return dataclasses.replace(FemSettings(), integrator="implicit", dt=T / k, t_max=t_max, hht_alpha=alpha,
                               output_every=10 ** 7, rest_tol=1e-30)


def orders(q, ref):
    e = np.abs(np.asarray(q) - ref)
    return np.log2(e[:-1] / e[1:])


def test_elastic_tube_second_order_in_the_step():
    """A copper tube (free bore, two elements: every mode resolved by these steps) under a sin^2
    pulse below first yield: the outer displacement at 3T/4 converges at second order in the step
    (HHT-alpha, alpha = -1/3), and the energy balance closes to 1e-6 once the algorithmic
    dissipation is booked (positive; zero to round-off for the trapezoidal rule, alpha = 0)."""
    def u_out(k, alpha=-1.0 / 3.0):
        r = integrate(tube_model(5e-3, 10e-3, 2, 10e6, T, cycles=1), implicit(k, 0.75 * T, alpha))
        assert np.all(r.eps_p == 0) and abs(r.energy_residual) < 1e-6
        return r.x[-1] - r.r0[-1], r.energy["numerical"] / r.energy["work"]
    runs = [u_out(k) for k in (100, 200, 400, 3200)]
    p = orders([u for u, _ in runs[:-1]], runs[-1][0])
    assert np.all((p > 1.8) & (p < 2.3))
    assert all(0 < num < 1e-2 for _, num in runs)
    assert abs(u_out(100, 0.0)[1]) < 1e-12


def _uniform_path(update, n):
    """A material point at the interface R driven along the uniform compaction of eq. (6) from
    R0 = 10 mm to 7 mm in ``n`` increments (stiff elasticity): its final porosity."""
    r_m, R0 = 1e-3, 10e-3
    hx, hc, G_hi = compile_hardening(AM.hardening)
    E = AM.E_s * 1e2
    sig, new, D, dp = np.zeros(3), np.empty(3), np.empty((3, 3)), np.empty(3)
    theta, Gamma = AM.theta0, 0.0
    Rs = np.linspace(R0, 7e-3, n + 1)
    for Ra, Rb in zip(Rs[:-1], Rs[1:], strict=True):
        ca, cb = (Ra ** 2 - r_m ** 2) / (R0 ** 2 - r_m ** 2), (Rb ** 2 - r_m ** 2) / (R0 ** 2 - r_m ** 2)
        deps = np.array([math.log((cb / Rb) / (ca / Ra)), math.log(Rb / Ra), 0.0])
        if update == "end":
            theta, Gamma, _, _ = powder_update(sig, theta, Gamma, deps, E, AM.nu_s, hx, hc, G_hi, False,
                                               new, D, dp)
        else:
            cache = powder_cache(theta, Gamma, E, AM.nu_s, hx, hc, G_hi)
            theta, Gamma, _, _ = powder_return(sig, theta, Gamma, deps, *cache, hx, hc, G_hi, False, new, D,
                                               dp)
        sig[:] = new
    return theta, -sig[0]


def test_return_mapping_order_and_the_porosity_of_its_yield_surface():
    """Backward Euler is first order in the increment whichever porosity the yield surface takes;
    with the surface at the start-of-step porosity the stress lags the compaction by an increment
    and the error is many times that with the end-of-step porosity (what made the implicit
    integrator's answer first order with a large constant)."""
    ref_theta, ref_p = _uniform_path("end", 12800)
    err = {}
    for update in ("end", "start"):
        th = np.array([_uniform_path(update, n)[0] for n in (50, 100, 200)])
        p = orders(th, ref_theta)
        assert np.all((p > 0.8) & (p < 1.3))
        err[update] = abs(th[1] - ref_theta)
    assert err["start"] > 5 * err["end"]
    assert _uniform_path("start", 12800)[0] == pytest.approx(ref_theta, abs=1e-4)


def test_powder_alone_first_order_and_small():
    """The powder alone (free bore, no shell: no contact), 20 elements, to t = T: the unloaded
    density converges at first order in the step (the return mapping's), within 5e-4 of the
    finest step at T/400; the energy balance closed to 1e-4 (what remains is the difference of the
    trapezoidal stress power from the nodal forces' work, second order in the step)."""
    m = build_model(scene({**GEOM, "shell_radius": 10e-3}, elements_powder=20))
    m.inner = FREE
    runs = [integrate(m, implicit(k, T)) for k in (200, 400, 800, 3200)]
    rho = [r.rho_end for r in runs]
    p = orders(rho[:-1], rho[-1])
    assert np.all((p > 0.8) & (p < 1.6))
    assert abs(rho[1] / rho[-1] - 1) < 5e-4
    assert max(abs(r.energy_residual) for r in runs) < 1e-4


def test_impact_conserves_momentum_and_dissipates_the_relative_energy():
    """An inelastic impact of the powder/shell pair at a step boundary: the common velocity
    conserves momentum, the kinetic energy lost is that of the relative motion,
    m_p m_s (v_p - v_s)^2 / (2 (m_p + m_s)); the accelerations become the pair's, mass-weighted
    (its equation of motion: the contact force is internal to it). A node landing on the rod stops."""
    m = build_model(scene(elements_powder=4, elements_shell=2))
    c = ActiveSet(m)
    c.tied = False
    p, s = c.pair
    M = m.mass_node
    v = np.zeros(M.size)
    a = np.zeros(M.size)
    v[p], v[s], a[p], a[s] = 30.0, -50.0, 1e7, -3e7
    mom, force = M[p] * v[p] + M[s] * v[s], M[p] * a[p] + M[s] * a[s]
    lost = c.switch(1, v, a, M, np.zeros(M.size), 0.0)
    assert c.tied and v[p] == v[s] and a[p] == a[s]
    assert M[p] * v[p] + M[s] * v[s] == pytest.approx(mom, rel=1e-14)
    assert M[p] * a[p] + M[s] * a[s] == pytest.approx(force, rel=1e-14)
    assert lost == pytest.approx(M[p] * M[s] * 80.0 ** 2 / (2 * (M[p] + M[s])), rel=1e-12)
    assert m.inner == ROD
    c.rod = False
    v[0] = -20.0
    assert c.switch(0, v, a, M, np.zeros(M.size), 0.0) == pytest.approx(0.5 * M[0] * 400.0, rel=1e-14)
    assert v[0] == 0 == a[0]


@pytest.fixture(scope="module")
def default_geometry():
    """The default geometry and endless train on 50 powder elements: implicit at its default
    step, explicit (its converged answer on this mesh is within 1e-4 of the finest)."""
    return {w: run(scene(elements_powder=50, integrator=w)) for w in ("implicit", "explicit")}


def test_implicit_default_step_matches_explicit(default_geometry):
    """At the default step (T/400) the implicit run ends at rest with rho_end within 1e-3 of
    the explicit one and the porosity at the rod (theta_min) within 0.005; the energy balance,
    with the algorithmic dissipation and the impacts booked, closes to 1e-3."""
    imp, exp = default_geometry["implicit"], default_geometry["explicit"]
    assert imp.ended_by == exp.ended_by == "rest"
    assert imp.rho_end == pytest.approx(exp.rho_end, rel=1e-3)
    assert abs(imp.theta_min - exp.theta_min) < 5e-3
    assert abs(imp.energy_residual) < 1e-3
    assert imp.energy["numerical"] > 0 and imp.energy["contact"] > 0


def test_a_release_that_free_motion_would_undo_holds_on():
    """A contact released at an instant where free motion presses (the held pair pulled, the free
    pair would overlap) holds on instead (:meth:`fem.contact.ActiveSet.spurious_release`): the
    default scene at T/200 met one at 42.36 us, whose step taken free ended 3.7 um inside the
    shell, and the next step's impact booked the overlap as 1112 J/m of dissipation (a residual
    of -1.4e-2 by 1.5 T, -7.7e-2 by the end of the run). The energy balance now closes as at the
    other steps."""
    m = build_model(scene(elements_powder=200, elements_shell=21))
    r = integrate(m, implicit(200, 1.5 * T))
    assert abs(r.energy_residual) < 1e-4
    assert abs(r.energy["contact"]) < 0.01 * r.energy["work"]
    c = ActiveSet(m)
    c.tied, c.switched_at = False, [-1.0, 1e-6]
    x1 = m.r0.copy()
    x1[m.split + 1] = x1[m.split] - 1e-9  # the shell's inner node inside the powder's outer one
    assert c.spurious_release(x1, 1e-6) == 1
    assert c.spurious_release(x1, 2e-6) is None  # released at another instant: an impact's event
    x1[m.split + 1] = x1[m.split] + 1e-9
    assert c.spurious_release(x1, 1e-6) is None  # parting: a real release
