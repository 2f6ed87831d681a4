"""The extreme scenes (short and long pulses, a thin layer, zero porosity, thick shells, stiff), each with
the default settings but a coarser powder mesh (the suite's time budget): each must end by rest, zero
porosity or (an endless train) "recompacting", not by the time cap, in reasonable time. The automatic
integrator (fem.auto) and mesh (fem.mesh.scene_nodes) are what make them end; steps and times at the
default mesh are in docs/results.md ("Extreme scenes", benchmarks/bench_ends.py).
"""
import pytest

from fem import run
from fem.model import build_model
from fem.settings import load_scene
from lumped.solver import solve as lumped_solve


def scene(over, n=40):
    return load_scene("scenes/default.toml", {"fem.elements_powder": n, **over})


def test_short_pulse_compacts_past_the_old_cap():
    """T = 0.5 us: the lumped model compacts for 23 us (46 periods); the FE ends by rest after it,
    not by a cap at 30 periods, near the lumped density (measured 22.5 us, -0.5 % at 200 elements)."""
    sc = scene({"pulse.period": 0.5e-6})
    r, L = run(sc), lumped_solve(sc)
    assert r.ended_by == "rest" and r.integrator == "explicit"
    assert r.t_end > 15e-6
    assert r.rho_end == pytest.approx(L.rho_end, rel=0.01)


def test_long_pulse_goes_implicit():
    """T = 10 ms: explicit would take ~2e6 steps per period; "auto" picks the implicit integrator,
    which ends by rest in hundreds of steps near the lumped density."""
    sc = scene({"pulse.period": 10e-3}, n=20)
    r, L = run(sc), lumped_solve(sc)
    assert r.integrator == "implicit" and r.ended_by == "rest"
    assert r.steps < 5000
    assert r.rho_end == pytest.approx(L.rho_end, rel=0.01)


def test_thin_layer_mesh_and_end():
    """rod 9.99 mm in a 10 mm powder radius: a 10 um layer gets 4 elements (not 200 of 50 nm, a 5 ps
    explicit step); the pulse is only ~70 elastic round trips long, too short for the implicit
    integrator's damping of the ringing that drives the recompaction (fem.auto.QUASI_STATIC), so
    "auto" takes the explicit one, which ends by rest within 1 % of the lumped density (a nearly
    uniform layer), its energy balanced. One pulse (``cycles = 1``) to keep the test short."""
    sc = load_scene("scenes/default.toml", {"geometry.rod_radius": 9.99e-3, "pulse.cycles": 1})
    m = build_model(sc)
    assert int(m.powder.sum()) == 4
    r, L = run(sc), lumped_solve(sc)
    assert r.integrator == "explicit" and r.ended_by == "rest"
    assert r.rho_end == pytest.approx(L.rho_end, rel=0.01)
    assert abs(r.energy_residual) < 1e-3


def test_hard_powder_high_pressure_reaches_zero_porosity():
    """alpha-AM at 5 GPa: the lumped model reaches zero porosity, and so does the FE (on the unloaded
    density, not on every point: one element at theta 1.07e-3 used to run 717k steps to the cap)."""
    sc = scene({"powder.name": "alpha-AM", "pulse.amplitude": 5e9})
    assert lumped_solve(sc).reached_zero
    r = run(sc)
    assert r.ended_by == "zero_porosity"
    assert r.rho_end >= (1.0 - 1e-3) * 3986.0


@pytest.mark.parametrize("R_c0", [0.3, 1.0])
def test_thick_shell_single_pulse_rests_after_the_round_trip(R_c0):
    """A shell of 0.3 m / 1 m (elastic transit 62 us / 216 us, T = 29 us): one pulse ends by rest,
    not the cap, once the load has crossed the shell and a window as long as the round trip of
    its echo has seen the unloaded density unchanged."""
    sc = scene({"geometry.shell_radius": R_c0, "pulse.cycles": 1}, n=20)
    m = build_model(sc)
    r = run(sc)
    assert r.ended_by == "rest"
    assert r.t_end > 2 * m.transit_time()
    assert r.rho_end > 1.05 * sc.powder.rho0  # it compacted
    assert abs(r.energy_residual) < 1e-3


def test_thick_shell_endless_train_ends_as_recompacting():
    """0.3 m shell, endless train: the shell's echoes and every later hump keep compacting the
    powder window after window; the run ends as "recompacting" with its rate (well above
    rest_tol per period), not by the cap."""
    r = run(scene({"geometry.shell_radius": 0.3}, n=20))
    assert r.ended_by == "recompacting" and r.recompaction_rate > 1e-3
    assert abs(r.energy_residual) < 1e-3


def test_stiff_scene_ends():
    """elastic_scale = 100 (sound speeds x 10): ends by rest, near the lumped (rigid-plastic) density
    (measured +0.18 % at 200 elements: the FE field is not uniform)."""
    sc = scene({"fem.elastic_scale": 100.0}, n=20)
    r, L = run(sc), lumped_solve(sc)
    assert r.ended_by == "rest"
    assert r.rho_end == pytest.approx(L.rho_end, rel=0.005)


def test_forced_integrator_is_kept():
    """Explicit or implicit may still be forced."""
    sc = scene({"pulse.period": 10e-3, "fem.integrator": "explicit", "fem.t_max": 5e-6}, n=10)
    assert run(sc).integrator == "explicit"
    sc = scene({"fem.integrator": "implicit", "fem.t_max": 5e-6}, n=10)
    assert run(sc).integrator == "implicit"


def test_thin_layer_single_pulse_converges_under_refinement():
    """A 100 um layer (r_m/R0 = 0.99), one pulse, 4 / 8 / 16 powder elements (the shell refined
    with them): each level ends by rest with its energy balanced, and the levels agree within
    0.1 % (the layer compacts nearly uniformly), near the lumped density."""
    from fem.refine import refinement_study

    sc = load_scene("scenes/default.toml", {"geometry.rod_radius": 9.9e-3, "pulse.cycles": 1})
    out = refinement_study(sc, levels=3)
    rho = [row["rho_end"] for row in out["levels"]]
    assert [row["elements_powder"] for row in out["levels"]] == [4, 8, 16]
    assert all(row["ended_by"] == "rest" and abs(row["energy_residual"]) < 1e-3 for row in out["levels"])
    assert max(rho) / min(rho) - 1 < 1e-3
    assert rho[-1] == pytest.approx(lumped_solve(sc).rho_end, rel=0.01)
