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
    assert end.check(th3, 30, 0.0, 1.0) != "rest"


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
    assert L.ended_by == "rest" and L.t_end > 30 * m.pulse.T
    assert time_cap(m, sc.fem, L) >= 2 * L.t_end
    assert time_cap(m, sc.fem) < time_cap(m, sc.fem, L)  # without the lumped result: the pulse's own cap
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


# -- recompaction under an endless train ------------------------------------------------------
def test_recompaction_fit_of_steady_geometric_and_slow_gains():
    """The fit of the last windows' gains (fem.end_rule.recompaction): a steady gain never falls
    below rest_tol (no limit); gains falling geometrically by q sum to g q / (1 - q) beyond the
    last, the limit reported; gains falling slowly (q = 0.9) reach rest_tol after
    log(tol / g) / log(q) more windows, too ill-conditioned a limit to report."""
    from fem.end_rule import DECAY_EXTRAPOLATE, FIT_WINDOWS, recompaction

    tol = 1e-4
    steady = recompaction(2000.0, [3e-3] * FIT_WINDOWS, 2.0, tol)
    assert steady.windows_to_rest > 1e6 and steady.rho_limit is None  # (a fitted slope at round-off)
    assert steady.decay == pytest.approx(1.0) and steady.rate == pytest.approx(np.sqrt(1 + 3e-3) - 1)
    q = 0.3
    gains = [1e-2 * q ** k for k in range(FIT_WINDOWS)]
    geo = recompaction(2000.0, gains, 1.0, tol)
    later = sum(gains[-1] * q ** k for k in range(1, 200))  # the rest of the series, summed
    assert q <= DECAY_EXTRAPOLATE and geo.decay == pytest.approx(q)
    assert geo.rho_limit == pytest.approx(2000.0 * (1 + later), rel=1e-12)
    assert geo.windows_to_rest == pytest.approx(np.log(tol / gains[-1]) / np.log(q))
    slow = recompaction(2000.0, [5e-3 * 0.9 ** k for k in range(FIT_WINDOWS)], 1.0, tol)
    assert slow.rho_limit is None
    assert slow.windows_to_rest == pytest.approx(np.log(tol / (5e-3 * 0.81)) / np.log(0.9))


def _feed(model, gains, rest_tol=1e-4):
    """Drive an EndRule through windows whose unloaded density rises by ``gains`` (relative);
    returns what each check said."""
    end = EndRule(model, rest_tol)
    th = model.theta0.astype(float).copy()
    end.start(th, 0)
    pw = model.powder
    out = []
    for k, g in enumerate(gains):
        th[pw] = 1.0 - (1.0 - th[pw]) * (1.0 + g)  # unloaded density rho_max (1 - theta) up by g
        out.append(end.check(th, 100 * (k + 1), 0.0, 1.0))
    return out, end


def test_an_endless_train_that_keeps_recompacting_ends_as_such_with_its_rate(model):
    """After the first window's compaction, steady gains of 3e-3 per period: "recompacting" as
    soon as the fitted windows are there (never the cap), with the measured rate; the same gains
    growing (the compaction still under way) go on, and a finite train never ends so (its humps
    stop, and rest follows)."""
    from fem.end_rule import FIT_WINDOWS

    said, end = _feed(model, [0.3] + [3e-3] * 6)
    assert said == [None] * FIT_WINDOWS + ["recompacting"] + [None] * 0 + said[FIT_WINDOWS + 1:]
    assert said.index("recompacting") == FIT_WINDOWS
    assert end.recompaction.rate == pytest.approx(3e-3 / (1 + 3e-3), rel=1e-6)
    growing, _ = _feed(model, [0.3] + [1e-3 * 3 ** k for k in range(5)])
    assert "recompacting" not in growing
    finite = build_model(load_scene(ROOT / "scenes/default.toml",
                                    {"fem.elements_powder": 20, "fem.elements_shell": 3, "pulse.cycles": 8}))
    said, _ = _feed(finite, [0.3] + [3e-3] * 6 + [0.0])
    assert said[-1] == "rest" and "recompacting" not in said


def test_decaying_recompaction_goes_on_to_rest(model):
    """Gains halving from 8e-4: below rest_tol = 1e-4 within a few windows, so the run goes on and
    ends by rest; gains falling by 0.4 from 0.1: rest would need more windows than allowed, so the run
    ends as recompacting, with the limit of the geometric series reported."""
    said, _ = _feed(model, [0.3, 8e-4, 4e-4, 2e-4, 1e-4 * 0.99])
    assert said[-1] == "rest" and "recompacting" not in said
    gains = [0.3] + [0.1 * 0.4 ** k for k in range(3)]
    said, end = _feed(model, gains)
    rel = [g / (1 + g) for g in gains]  # the change relative to the new density
    q = np.sqrt(rel[-1] / rel[-3])  # the least-squares slope of three equally spaced points
    assert said[-1] == "recompacting" and end.recompaction.decay == pytest.approx(q, rel=1e-9)
    rho = model.rho_max * (1 - model.theta0[0]) * np.prod(1 + np.array(gains))
    assert end.recompaction.rho_limit == pytest.approx(rho * (1 + rel[-1] * q / (1 - q)), rel=1e-9)


@pytest.mark.parametrize("R_m, integrator", [(9.9e-3, "explicit"), (9.99e-3, "explicit")])
def test_thin_layers_under_the_endless_train_end_as_recompacting(R_m, integrator):
    """A 100 um / 10 um layer under the endless train: each hump recompacts the elastic compact by
    a steady gain well above rest_tol (measured 0.3-0.8 % per period); the run ends as
    "recompacting" with that rate within a few windows, never by the cap, energy balanced."""
    from fem import run

    sc = load_scene(ROOT / "scenes/default.toml", {"geometry.rod_radius": R_m, "fem.integrator": integrator})
    r = run(sc)
    assert r.ended_by == "recompacting" and r.t_end < 10 * sc.pulse.period
    assert 1e-3 < r.recompaction_rate < 3e-2
    assert abs(r.energy_residual) < 1e-3
    assert r.summary()["recompaction_rate"] == r.recompaction_rate


def test_default_scene_recompaction_falls_below_rest_tol():
    """The default scene (50 + 5 elements): the second hump recompacts by ~2e-3, the third by less
    than rest_tol: rest, the last window's rate reported below rest_tol."""
    from fem import run

    r = run(load_scene(ROOT / "scenes/default.toml", {"fem.elements_powder": 50, "fem.elements_shell": 5}))
    assert r.ended_by == "rest" and abs(r.recompaction_rate) < 1e-4 and r.rho_limit is None


# -- an initial state that already meets an end rule --------------------------------------------
@pytest.mark.parametrize("over", [
    {"powder.theta0": 1e-3},  # within the zero-porosity tolerance of rho_max from the start
    {"powder.theta0": 1e-3, "fem.integrator": "implicit"},
    {"powder.theta0": 1e-3, "pulse.shape": "step", "pulse.amplitude": 2e9},  # a dense compact ringing
    {"pulse.amplitude": 1e3},  # a pulse that hardly moves the powder
    {"pulse.amplitude": 1e3, "pulse.shape": "step"},
])
def test_an_end_rule_ends_only_a_run_that_moved(over):
    """A powder that starts within the zero-porosity tolerance does not end by zero porosity after
    one step (nothing moved): the pulse runs its whole window and the run rests where the lumped
    model does; a pulse too weak to compact ends by rest after a whole window, not at once; a dense
    compact under a step rests once its ringing no longer decays (not the cap)."""
    from fem import run

    sc = load_scene(ROOT / "scenes/default.toml", {"fem.elements_powder": 40, **over})
    r, L = run(sc), lumped_solve(sc)
    end = EndRule(build_model(sc), sc.fem.rest_tol)
    assert r.ended_by == "rest" and r.t_end >= end.window * (1 - 1e-12) and r.steps > 10
    assert r.rho_end == pytest.approx(L.rho_end, rel=5e-4)
    assert r.rho_end >= sc.powder.rho0 * (1 - 1e-9)
