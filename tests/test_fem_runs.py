"""Whole FE runs (issue 3 "Verify"): mass, energy balance, convergence under refinement for both
integrators, and the slow-pulse agreement with the lumped model.

Sizes are chosen for the suite's time budget (all of this file: ~15 s on 2 cores): the explicit
refinement study runs the default geometry to t = T (one pulse, pressure back at zero; the
ringing after it only prolongs the run, see the README) on 25/50/100 powder elements, the implicit
one refines the step of a 2 ms pulse on 50 elements.
"""
import numpy as np
import pytest

from fem import run
from lumped.scene import scene_from_dict
from lumped.solver import solve as lumped_solve

GEOM = {"rod_radius": 1e-3, "powder_radius": 10e-3, "shell_radius": 11e-3}


def scene(geometry=GEOM, p_m=0.5e9, T=29e-6, cycles=1, **fem):
    return scene_from_dict({"geometry": geometry, "powder": {"name": "AM"},
                            "pulse": {"amplitude": p_m, "period": T, "cycles": cycles}, "fem": fem})


@pytest.fixture(scope="module")
def explicit_run():
    return run(scene(elements_powder=50, elements_shell=5, t_max=2 * 29e-6))


@pytest.fixture(scope="module")
def implicit_run():
    return run(scene(T=2e-3, elements_powder=50, elements_shell=5, integrator="implicit"))


@pytest.mark.parametrize("which", ["explicit", "implicit", "implicit-stiff"])
def test_mass_exact_and_porosity_consistent(which, explicit_run, implicit_run):
    """Mass per element is fixed (density m_e/V_e): the total is the initial mass to round-off.
    The porosity from the plastic volume change gives rho_max (1 - theta) = m_e/V_e up to the
    elastic volume strain only: below 2 % at these stresses (residual pressure ~1 GPa held by the
    shell), and below 3e-4 with the moduli x 100 (implicit run, 2 ms pulse): no mass is lost in
    the porosity update."""
    if which == "implicit-stiff":
        r = run(scene(T=2e-3, elements_powder=30, elements_shell=3, integrator="implicit", elastic_scale=100.0))
        tol = 3e-4
    else:
        r = explicit_run if which == "explicit" else implicit_run
        tol = 0.02
    assert r.mass_final == pytest.approx(r.mass_initial, rel=1e-13)
    pw = r.region == 0
    rho_theta = 3660.0 * (1 - r.theta[pw])
    assert np.max(np.abs(rho_theta / r.rho[pw] - 1)) < tol
    m = (r.rho * np.pi * np.diff(r.x ** 2))[pw]
    assert r.rho_end == pytest.approx(np.sum(r.rho[pw] * m) / np.sum(m), rel=1e-12)


@pytest.mark.parametrize("which", ["explicit", "implicit"])
def test_energy_balance(which, explicit_run, implicit_run):
    """Work of p_c = kinetic + elastic + plastic + viscous energy, residual < 0.5 % of the work
    (measured: ~1e-6 explicit, ~1e-4 implicit, where the HHT dissipation is in the residual)."""
    r = explicit_run if which == "explicit" else implicit_run
    e = r.energy
    assert e["work"] > 0 and e["plastic"] > 0.9 * e["work"]
    assert e["elastic"] >= 0 and e["kinetic"] >= 0
    assert abs(r.energy_residual) < 5e-3
    if which == "explicit":
        assert e["viscous"] > 0


def test_explicit_mesh_convergence_order():
    """rho_end at t = T under mesh refinement (25/50/100 powder elements, fem.refine): the linear
    viscosity makes it first order in the element size (fem.md); observed order 1.02."""
    from fem.refine import refinement_study

    out = refinement_study(scene(elements_powder=25, elements_shell=3, t_max=29e-6), levels=3)
    rho = np.array([row["rho_end"] for row in out["levels"]])
    d = np.diff(rho)
    assert np.all(d > 0)  # monotone: coarse meshes dissipate more in the viscosity
    assert 0.8 < out["order"] < 1.3
    assert rho[-1] < out["rho_extrapolated"] < rho[-1] * 1.005


def test_implicit_step_convergence_order():
    """rho_end of a 2 ms pulse under step refinement (T/200 .. T/1600, 50 elements, HHT
    alpha = -1/3): converges with an observed order between 1 and 2 (backward-Euler return
    mapping; measured 1.8, 1.2) towards the lumped model's value (within 0.1 %)."""
    rho = np.array([run(scene(T=2e-3, elements_powder=50, elements_shell=5, integrator="implicit",
                              dt=2e-3 / k)).rho_end for k in (200, 400, 800, 1600)])
    d = np.diff(rho)
    assert np.all(d < 0)
    orders = np.log2(d[:-1] / d[1:])
    assert np.all((orders > 0.8) & (orders < 2.5))
    lumped = lumped_solve(scene(T=2e-3)).rho_end
    assert rho[-1] == pytest.approx(lumped, rel=1e-3)


@pytest.mark.parametrize("integrator,T,n", [("explicit", 200e-6, 40), ("implicit", 2e-3, 40)])
def test_slow_pulse_no_rod_no_shell_matches_lumped(integrator, T, n):
    """Slow pulse, no rod, no shell: compaction is uniform (model.md): FE rho_end within 1.5 % of
    the lumped model's (measured 0.5 % explicit at 200 us, 0.25 % implicit at 2 ms), porosity
    spread tiny."""
    sc = scene(geometry={"rod_radius": 0.0, "powder_radius": 10e-3}, T=T, elements_powder=n,
               integrator=integrator)
    lumped = lumped_solve(sc)
    r = run(sc)
    assert r.ended_by == "rest" and lumped.ended_by == "rest"
    assert r.rho_end == pytest.approx(lumped.rho_end, rel=0.015)
    assert r.theta_max - r.theta_min < 2e-3
    assert r.theta_std < 1e-3


def test_zero_porosity_end_like_lumped():
    """Above the threshold p_m0(29 us) = 1.11 GPa (powders.md) the lumped model reaches zero
    porosity; so does the FE (every point below 1e-3), ending at the elastic impact (stresses of
    GPa in the now dense compact)."""
    sc = scene(p_m=2e9, elements_powder=40, elements_shell=4)
    assert lumped_solve(sc).reached_zero
    r = run(sc)
    assert r.ended_by == "zero_porosity"
    assert r.theta_max <= 1e-3 and r.theta_min >= 0.0
    assert r.sigma[r.region == 0, 0].max() < -1e9
    assert r.mass_final == pytest.approx(r.mass_initial, rel=1e-13)
    assert abs(r.energy_residual) < 5e-3


def test_step_pulse_rests_under_load():
    """Under a step the pressure never returns to zero: the run ends when yielding and motion have
    ceased, the density is taken under load (fem.md)."""
    sc = scene_from_dict({"geometry": GEOM, "powder": {"name": "AM"}, "pulse": {"amplitude": 0.5e9, "shape": "step"},
                          "fem": {"elements_powder": 40, "elements_shell": 4}})
    r = run(sc)
    assert r.ended_by == "rest"
    assert r.energy["kinetic"] <= 1e-4 * r.energy["work"]
    # motion has ceased up to the undamped elastic ringing: the outer radius is stationary
    Rc, t = r.history["R_c"], r.history["t"]
    late = t > 0.8 * t[-1]
    assert np.ptp(Rc[late]) < 0.01 * (11e-3 - Rc[-1])
    assert 1675.0 < r.rho_end < 3660.0


def test_stiff_limit_elasticity_vanishes():
    """fem.md: the effect of the (FE-only) elasticity must vanish in the stiff limit. Slow pulse,
    no rod, no shell, implicit: with elastic_scale 1, 10, 100 the elastic part of the end density
    (m/V against rho_max (1 - theta)) falls like 1/scale, and rho_end approaches the lumped
    (rigid-plastic) value (measured 0.02 % at scale 100)."""
    sc = dict(geometry={"rod_radius": 0.0, "powder_radius": 10e-3}, T=2e-3, elements_powder=30,
              integrator="implicit", dt=2e-3 / 800)
    lumped = lumped_solve(scene(**sc)).rho_end
    elastic, rho = [], []
    for s in (1.0, 10.0, 100.0):
        r = run(scene(elastic_scale=s, **sc))
        pw = r.region == 0
        m = (r.rho * np.pi * np.diff(r.x ** 2))[pw]
        rho_theta = 3660.0 * (1 - np.sum(m * r.theta[pw]) / m.sum())
        elastic.append(r.rho_end - rho_theta)
        rho.append(r.rho_end)
    assert elastic[0] > 0
    assert 5 < elastic[0] / elastic[1] < 20 and 5 < elastic[1] / elastic[2] < 20
    assert rho[2] == pytest.approx(lumped, rel=5e-4)
