"""The end rule of an FE run (docs/fem.md, "End of a run"; fem.end_rule): on the unloaded density,
over whole periods, in more than one step; the cap beyond the lumped model's rest time."""
import numpy as np
import pytest

from fem.end_rule import EndRule, time_cap
from fem.model import build_model
from fem.result import reached_zero_porosity, unloaded_density
from fem.settings import load_scene
from helpers import ROOT
from lumped.solver import solve as lumped_solve


@pytest.fixture(scope="module")
def model():
    return build_model(load_scene(ROOT / "scenes/default.toml",
                                  {"fem.elements_powder": 20, "fem.elements_shell": 3}))


def test_rest_needs_an_unchanged_unloaded_density_over_more_than_one_step(model):
    th = model.theta0.astype(float).copy()
    end = EndRule(model, 1e-4)
    end.start(th, 0)
    assert end.next_check == pytest.approx(29e-6)
    assert not end.check(th, 1, 0.0, 1.0)  # one step in the period: never rest
    assert end.next_check == pytest.approx(2 * 29e-6)
    assert end.check(th, 10, 0.0, 1.0)
    th2 = th.copy()
    th2[model.powder] *= 1 - 5e-5  # unloaded density up by ~0.6e-4 relative: still rest
    assert end.check(th2, 20, 0.0, 1.0)
    th3 = th2.copy()
    th3[model.powder] -= 1e-3  # up by ~1.2e-3: not at rest
    assert not end.check(th3, 30, 0.0, 1.0)


def test_unloaded_density_is_mass_over_unloaded_volume(model):
    """M / sum(m_e / (rho_max (1 - theta_e))), not a mean of densities: a two-valued porosity."""
    th = model.theta0.astype(float).copy()
    pw = np.flatnonzero(model.powder)
    th[pw[: pw.size // 2]] = 0.1
    th[pw[pw.size // 2:]] = 0.3
    m = model.mass_e[pw]
    V = np.sum(m / (3660.0 * (1 - th[pw])))
    assert unloaded_density(model, th) == pytest.approx(m.sum() / V, rel=1e-14)
    assert unloaded_density(model, th) < np.sum(m * 3660.0 * (1 - th[pw])) / m.sum()  # harmonic < arithmetic
    th[pw] = 1e-3 * 0.999
    assert reached_zero_porosity(model, unloaded_density(model, th))
    th[pw] = 1.01e-3
    assert not reached_zero_porosity(model, unloaded_density(model, th))


def test_time_cap_beyond_the_lumped_rest_time():
    """A 0.5 us pulse train: 30 periods are 15 us, the lumped model compacts for ~23 us; the cap
    lies beyond."""
    sc = load_scene(ROOT / "scenes/default.toml", {"pulse.period": 0.5e-6, "fem.elements_powder": 20,
                                                    "fem.elements_shell": 3})
    m = build_model(sc)
    L = lumped_solve(sc)
    assert L.ended_by == "rest" and L.t_end > 30 * m.T
    assert time_cap(m, sc.fem, L) >= 2 * L.t_end
    assert time_cap(m, sc.fem) < 2 * L.t_end  # without the lumped result: the pulse's own cap
    assert time_cap(m, load_scene(ROOT / "scenes/default.toml", {"fem.t_max": 1e-5}).fem, L) == 1e-5


def test_short_pulse_train_ends_by_rest_beyond_the_lumped_rest_time():
    """pulse.period = 0.5 us (a cap at 30 periods, 15 us, would end it still compacting): the window
    spans whole periods over five transit times (here 15 periods), the run rests after the lumped
    model's 23 us (measured: 48 us at 50 elements, 2441.7 against the lumped 2458.6, -0.7 %;
    200 elements: rest at 104 us, 2459.7, +0.04 %)."""
    from fem import run

    sc = load_scene(ROOT / "scenes/default.toml", {"pulse.period": 0.5e-6, "fem.elements_powder": 50,
                                                    "fem.elements_shell": 5})
    r = run(sc)
    L = lumped_solve(sc)
    assert r.ended_by == "rest" and r.t_end > L.t_end
    assert r.rho_end == pytest.approx(L.rho_end, rel=0.015)
