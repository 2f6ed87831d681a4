"""Whole FE runs: mass, energy balance, convergence under refinement for both
integrators, and the slow-pulse agreement with the lumped model.

Sizes are chosen for the suite's time budget (all of this file: ~15 s on 2 cores): the explicit
refinement study runs the default geometry to t = T (one pulse, pressure back at zero; the
ringing after it only prolongs the run, see the README) on 25/50/100 powder elements, the implicit
one refines the step of a 2 ms pulse on 50 elements.
"""
import meshio
import numpy as np
import pytest

from fem import run
from fem.settings import scene_from_dict
from lumped.solver import solve as lumped_solve

GEOM = {"rod_radius": 1e-3, "powder_radius": 10e-3, "shell_radius": 11e-3}


def scene(geometry=GEOM, p_m=0.5e9, T=29e-6, cycles=1, **fem):
    return scene_from_dict({"geometry": geometry, "powder": {"name": "AM"},
                            "pulse": {"amplitude": p_m, "period": T, "cycles": cycles}, "fem": fem})


@pytest.fixture(scope="module")
def explicit_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("explicit")
    return run(scene(elements_powder=50, elements_shell=5, t_max=2 * 29e-6, output_every=400), out=out), out


@pytest.fixture(scope="module")
def explicit_run(explicit_out):
    return explicit_out[0]


@pytest.fixture(scope="module")
def implicit_run():
    return run(scene(T=2e-3, elements_powder=50, elements_shell=5, integrator="implicit"))


def initial_mass(sc):
    """Mass per unit length from the scene's data alone (powder at its loose density, copper)."""
    g = sc.geometry
    return (sc.powder.rho0 * np.pi * (g.powder_radius ** 2 - g.rod_radius ** 2)
            + 8960.0 * np.pi * (g.shell_radius ** 2 - g.powder_radius ** 2))


def test_mass_from_written_fields(explicit_out):
    """The mass integrated from the written density field over the written (current) mesh equals
    the scene's initial mass in every frame (to round-off); the lumped nodal masses (scikit-fem's
    assembly) sum to it; the written unloaded density is rho_max (1 - theta) and gives rho_end
    as the powder's mass over its unloaded volume."""
    r, out = explicit_out
    M0 = initial_mass(scene())
    assert r.mass_node.sum() == pytest.approx(M0, rel=1e-12)
    with meshio.xdmf.TimeSeriesReader(str(out / "result.xdmf")) as rd:
        pts, cells = rd.read_points_cells()
        a, b = cells[0].data.T
        assert rd.num_steps > 3
        for k in range(rd.num_steps):
            t, pd, cd = rd.read_data(k)
            x = pts[:, 0] + pd["u"]
            V = np.pi * (x[b] ** 2 - x[a] ** 2)
            m = cd["rho"][0] * V
            assert m.sum() == pytest.approx(M0, rel=1e-12)
    pw = cd["region"][0] == 0
    assert np.allclose(cd["rho_unloaded"][0][pw], 3660.0 * (1 - cd["theta"][0][pw]), rtol=1e-14)
    assert np.allclose(cd["rho_unloaded"][0][~pw], 8960.0, rtol=1e-14)
    assert r.rho_end == pytest.approx(m[pw].sum() / np.sum(m[pw] / cd["rho_unloaded"][0][pw]), rel=1e-12)
    assert r.rho_loaded == pytest.approx(m[pw].sum() / V[pw].sum(), rel=1e-12)
    assert np.array_equal(r.left, a) and np.allclose(r.x, x)


@pytest.mark.parametrize("which", ["explicit", "implicit", "implicit-stiff"])
def test_mass_exact_and_porosity_consistent(which, explicit_run, implicit_run):
    """The porosity from the plastic volume change gives rho_max (1 - theta) = m_e/V_e up to the
    elastic volume strain only: below 2 % at these stresses (residual pressure ~1 GPa held by the
    shell), and below 3e-4 with the moduli x 100 (implicit run, 2 ms pulse): no mass is lost in
    the porosity update."""
    if which == "implicit-stiff":
        r = run(scene(T=2e-3, elements_powder=30, elements_shell=3, integrator="implicit",
                      elastic_scale=100.0))
        tol = 3e-4
    else:
        r = explicit_run if which == "explicit" else implicit_run
        tol = 0.02
    pw = r.region == 0
    rho_theta = 3660.0 * (1 - r.theta[pw])
    assert np.max(np.abs(rho_theta / r.rho[pw] - 1)) < tol
    assert abs(r.rho_end / r.rho_loaded - 1) < tol


@pytest.mark.parametrize("which", ["explicit", "implicit"])
def test_energy_balance(which, explicit_run, implicit_run):
    """Work of p_c = kinetic + elastic + plastic + viscous (explicit) or algorithmic (implicit,
    ``numerical``) dissipation + what impacts dissipate; the residual below 1e-3 of the work."""
    r = explicit_run if which == "explicit" else implicit_run
    e = r.energy
    assert e["work"] > 0 and e["plastic"] > 0.9 * e["work"]
    assert e["elastic"] >= 0 and e["kinetic"] >= 0
    assert abs(r.energy_residual) < 1e-3
    if which == "explicit":
        assert e["viscous"] > 0 and e["numerical"] == 0
    else:
        assert e["numerical"] > 0 and e["viscous"] == 0


def test_explicit_mesh_convergence():
    """rho_end at t = T under mesh refinement (25/50/100 powder elements, automatic shell): with the
    viscosity of kernels.bulk_viscosity (linear term on the elastic part of the volume rate) the mesh error
    is at the 1e-4 level already at 25 elements (measured 2907.32, 2907.05, 2906.72, 2906.51 at
    25..200: no clean order), and the viscous dissipation vanishes under refinement (share of the
    work 0.20 %, 0.071 %, 0.028 %: more than halved per halving of the element size)."""
    runs = [run(scene(elements_powder=n, t_max=29e-6, integrator="explicit")) for n in (25, 50, 100)]
    rho = np.array([r.rho_end for r in runs])
    assert np.all(np.abs(rho / rho[-1] - 1.0) < 3e-4)
    share = np.array([r.energy["viscous"] / r.energy["work"] for r in runs])
    assert np.all(share > 0) and np.all(share[:-1] / share[1:] > 2.0)


def test_implicit_step_convergence_slow_pulse():
    """rho_end of a 2 ms pulse under step refinement (T/200 .. T/1600, 50 elements, HHT
    alpha = -1/3): the four steps agree within 5e-4 (the return mapping's first-order error in
    the step is this small with the yield surface at the end-of-step porosity, and irregular at this
    level: points switch between elastic and plastic within a step), and within 0.2 % of the
    lumped model's value (the FE shell spreads its plastic zone through its thickness,
    docs/fem.md)."""
    rho = np.array([run(scene(T=2e-3, elements_powder=50, elements_shell=5, integrator="implicit",
                              dt=2e-3 / k)).rho_end for k in (200, 400, 800, 1600)])
    assert np.ptp(rho) < 5e-4 * rho[-1]
    lumped = lumped_solve(scene(T=2e-3)).rho_end
    assert rho[-1] == pytest.approx(lumped, rel=2e-3)


@pytest.mark.parametrize("integrator,T,n", [("explicit", 200e-6, 40), ("implicit", 2e-3, 40)])
def test_slow_pulse_no_rod_no_shell_matches_lumped(integrator, T, n):
    """Slow pulse, no rod, no shell: compaction is uniform (docs/model.md): FE rho_end within 1.5 % of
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
    """Above the threshold p_m0(29 us) = 1.11 GPa (docs/powders.md) the lumped model reaches zero
    porosity; so does the FE (its unloaded density within 1e-3 of rho_max), ending at the elastic
    impact (stresses of GPa in the now dense compact)."""
    sc = scene(p_m=2e9, elements_powder=40, elements_shell=4)
    assert lumped_solve(sc).reached_zero
    r = run(sc)
    assert r.ended_by == "zero_porosity"
    assert r.theta_end <= 1e-3 and r.theta_min >= 0.0
    assert r.sigma[r.region == 0, 0].max() < -1e9
    assert r.reached_zero and r.rho_end >= 3660.0 * (1 - 1e-3)
    assert abs(r.energy_residual) < 5e-3


def test_step_pulse_rests_under_load():
    """Under a step the pressure never returns to zero: the run ends when compaction (the unloaded
    density) and motion have ceased (docs/fem.md)."""
    sc = scene_from_dict({"geometry": GEOM, "powder": {"name": "AM"},
                          "pulse": {"amplitude": 0.5e9, "shape": "step"},
                          "fem": {"elements_powder": 40, "elements_shell": 4}})
    r = run(sc)
    assert r.ended_by == "rest"
    # compaction has ceased: the unloaded density did not change over the last window (5 transit
    # times), the kinetic energy there is the undamped elastic ringing's (measured: 0.3 % of the
    # work against 20-25 % while compacting; 1.1 % of the outer displacement)
    from fem.model import build_model

    Rc, t, rho = r.history["R_c"], r.history["t"], r.history["rho_unloaded"]
    late = t >= t[-1] - 5 * build_model(sc).transit_time()
    assert r.history["kinetic"][late].max() <= 1e-2 * r.energy["work"]
    assert r.history["kinetic"].max() > 0.1 * r.energy["work"]
    assert np.ptp(rho[late]) < 1e-4 * r.rho_end
    assert np.ptp(Rc[late]) < 0.03 * (11e-3 - Rc[-1])
    assert r.t_compacted < t[-1] - 5 * build_model(sc).transit_time()
    assert 1675.0 < r.rho_end < 3660.0


def test_stiff_limit_elasticity_vanishes():
    """docs/fem.md: the effect of the (FE-only) elasticity must vanish in the stiff limit. Slow pulse,
    no rod, no shell, implicit: with elastic_scale 1, 10, 100 the elastic part of the end density
    (rho_loaded against the unloaded rho_end) falls like 1/scale, and rho_end approaches the lumped
    (rigid-plastic) value (measured 0.02 % at scale 100)."""
    sc = dict(geometry={"rod_radius": 0.0, "powder_radius": 10e-3}, T=2e-3, elements_powder=30,
              integrator="implicit", dt=2e-3 / 800)
    lumped = lumped_solve(scene(**sc)).rho_end
    elastic, rho = [], []
    for s in (1.0, 10.0, 100.0):
        r = run(scene(elastic_scale=s, **sc))
        elastic.append(r.rho_loaded - r.rho_end)
        rho.append(r.rho_end)
    assert elastic[0] > 0
    assert 5 < elastic[0] / elastic[1] < 20 and 5 < elastic[1] / elastic[2] < 20
    assert rho[2] == pytest.approx(lumped, rel=5e-4)


def test_default_scene_rests_within_four_periods_near_lumped():
    """docs/fem.md "End of a run": the default scene (200 + 20 elements) ends by rest within 4 periods,
    its unloaded rho_end within 0.3 % of the lumped model's 2908.2 kg/m^3; t_compacted (one
    definition for both models) lies within the run."""
    from fem.settings import load_scene
    from helpers import ROOT

    sc = load_scene(ROOT / "scenes/default.toml")
    r = run(sc)
    lumped = lumped_solve(sc)
    assert lumped.rho_end == pytest.approx(2908.2, abs=0.1)
    assert r.ended_by == "rest" and r.t_end <= 4 * 29e-6 * (1 + 1e-9)
    assert r.rho_end == pytest.approx(lumped.rho_end, rel=3e-3)
    assert 0 < r.t_compacted < r.t_end
    assert r.theta_end == pytest.approx(1 - r.rho_end / 3660.0)


def test_single_pulse_extrapolates_to_the_lumped_value():
    """fem.refine on one pulse of the default scene (50/100/200 + 5/10/20 elements): extrapolated
    rho_end within 0.1 % of the lumped model's (measured 2906.96 against 2908.2, -0.04 %), and every
    level already within 0.1 % (2907.87, 2907.55, 2907.34): the viscosity's linear term acts on the
    elastic part of the volume rate only (kernels.bulk_viscosity), so the mesh error is ~10x below
    the former first-order one (order 1.01, 200/400/800 elements then gave 2907.11); what is left
    converges monotonically, observed order 0.63."""
    from fem.refine import refinement_study
    from fem.settings import load_scene
    from helpers import ROOT

    sc = load_scene(ROOT / "scenes/default.toml", {"pulse.cycles": 1, "fem.elements_powder": 50,
                                                    "fem.elements_shell": 5})
    out = refinement_study(sc, levels=3)
    assert all(row["ended_by"] == "rest" for row in out["levels"])
    assert 0.4 < out["order"] < 1.5
    lumped = lumped_solve(sc).rho_end
    assert out["rho_extrapolated"] == pytest.approx(lumped, rel=1e-3)
    assert all(row["rho_end"] == pytest.approx(lumped, rel=1e-3) for row in out["levels"])
    assert list(out) == ["levels", "order", "rho_extrapolated", "rho_error"]  # the documented keys
    assert 0.0 < out["rho_error"] < abs(out["levels"][-1]["rho_end"] - out["levels"][0]["rho_end"])


@pytest.mark.parametrize("scale", [1.0, 10.0])
def test_later_pulses_recompact_only_an_elastic_rebound(scale):
    """Endless train, default geometry (50 + 5 elements): after the first pulse the compact
    springs back, yields in tension at the rod (dilation) and the later pulses compact it again by
    2.0e-3 (relative, unloaded density) - the lumped rigid-plastic model, at rest after one pulse,
    cannot. An elasticity effect: with the moduli x 10 the dilation falls ~10x and the later pulses
    add 1.8e-6."""
    from fem.settings import load_scene
    from helpers import ROOT

    sc = load_scene(ROOT / "scenes/default.toml", {"fem.elastic_scale": scale, "fem.elements_powder": 50,
                                                    "fem.elements_shell": 5})
    r = run(sc)
    h = r.history
    later = r.rho_end / h["rho_unloaded"][np.searchsorted(h["t"], 29e-6 * (1 - 1e-9))] - 1
    assert r.ended_by == "rest"
    if scale == 1.0:
        assert 1e-3 < later < 4e-3 and r.dilation > 1e-3
    else:
        assert abs(later) < 2e-5 and r.dilation < 2e-4
