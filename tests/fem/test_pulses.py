"""The FE under pulses as presses make them (docs/fem-usage.md, "End of a run"): decrement 1 is
today's endless train bit for bit; a damped train comes to rest (where the endless one ends as
recompacting), with the energy balanced; a sampled sin^2 trace, and a current trace, give sin^2's
answer within the mesh's error; a trace's run ends after the trace. Small meshes (refinement 0.5)."""
import math

import numpy as np
import pytest
from scipy.constants import mu_0

import fem
from fem.end_rule import ENVELOPE_FLOOR, EndRule, default_time_cap, expected_end, load_end, window
from fem.model import build_model
from fem.settings import load_scene, scene_from_dict
from helpers import ROOT

DEFAULT = ROOT / "scenes" / "default.toml"
COARSE = {"fem.refinement": 0.5}
#: The paper's Fig. 3 thin layer (AM, 0.2 GPa, 20 us, r_m/R0 0.95, R_c0/R0 1.1) and a thick shell.
THIN = {"pulse.amplitude": 0.2e9, "pulse.period": 20e-6, "geometry.rod_radius": 9.5e-3}
THICK = {"geometry.shell_radius": 30e-3}


def scene(over=None, **kw):
    return load_scene(DEFAULT, {**COARSE, **(over or {}), **kw})


def with_trace(sc, t, values, key="pressure", **pulse):
    d = sc.to_dict()
    d["pulse"] = {"shape": "table" if key == "pressure" else "current", "time": list(map(float, t)),
                  key: list(map(float, values)), **pulse}
    return scene_from_dict(d)


def sampled(sc, n, periods):
    T, p_m = sc.pulse.period, sc.pulse.amplitude
    t = np.linspace(0.0, periods * T, n)
    return t, p_m * np.sin(np.pi * t / T) ** 2


def test_decrement_one_is_the_endless_train_bit_for_bit():
    small = {"fem.elements_powder": 20, "fem.elements_shell": 3}
    a = fem.run(load_scene(DEFAULT, small))
    b = fem.run(load_scene(DEFAULT, {**small, "pulse.decrement": 1.0}))
    assert a.summary() | {"runtime_s": 0} == b.summary() | {"runtime_s": 0}


@pytest.mark.parametrize("name,over", [("default", {}), ("Fig. 3 thin layer", THIN), ("thick shell", THICK)])
def test_a_damped_train_comes_to_rest_with_the_energy_balanced(name, over):
    r = fem.run(scene(over, **{"pulse.decrement": 0.9}))
    assert r.ended_by == "rest", name
    assert abs(r.energy_residual) < 1e-3
    assert r.t_end > 2 * scene(over).pulse.period  # it ran through later humps, and stopped


def test_the_thin_layer_recompacts_under_the_endless_train_and_comes_to_rest_under_a_damped_one():
    endless = fem.run(scene(THIN))
    damped = [fem.run(scene(THIN, **{"pulse.decrement": d})) for d in (0.9, 0.5)]
    assert endless.ended_by == "recompacting" and all(r.ended_by == "rest" for r in damped)
    assert damped[1].rho_end < damped[0].rho_end < endless.rho_end


def test_a_sampled_sin2_trace_gives_sin2_within_the_mesh_error():
    """One hump, and three: the trace of 10^4 points per period against sin^2 (cycles 1 and 3),
    within a small fraction of the mesh's own error (the coarse mesh against the default one)."""
    sc = scene()
    one = fem.run(scene(**{"pulse.cycles": 1}))
    mesh_error = abs(fem.run(load_scene(DEFAULT, {"pulse.cycles": 1})).rho_end - one.rho_end)
    assert mesh_error > 1e-5 * one.rho_end  # 7e-5 measured
    for periods, ref in ((1, one), (3, fem.run(scene(**{"pulse.cycles": 3})))):
        t, p = sampled(sc, 10_000 * periods + 1, periods)
        tab = fem.run(with_trace(sc, t, p))
        assert tab.ended_by == "rest" and abs(tab.energy_residual) < 1e-3
        assert abs(tab.rho_end - ref.rho_end) < 0.05 * mesh_error, periods


def test_a_current_trace_gives_its_pressure_table_and_the_run_ends_after_the_trace():
    sc = scene()
    t, p = sampled(sc, 20_001, 2)
    k = 2000.0
    tab = fem.run(with_trace(sc, t, p))
    cur = fem.run(with_trace(sc, t, np.sqrt(2.0 * p / mu_0) / k, "current", field_per_ampere=k))
    assert cur.rho_end == pytest.approx(tab.rho_end, rel=1e-6)
    m = build_model(with_trace(sc, t, p))
    assert 1.98 * sc.pulse.period < load_end(m) <= 2 * sc.pulse.period  # its last point above 1e-3 p_m
    assert tab.ended_by == "rest" and tab.t_end >= load_end(m) + window(m) * (1 - 1e-9)


def test_implicit_under_a_trace():
    """The implicit integrator takes a trace's pressure at its step times: a smooth one gives
    sin^2's answer (a long pulse, where it is trusted)."""
    over = {"pulse.period": 2e-3, "pulse.cycles": 1, "fem.integrator": "implicit", "fem.dt": 2e-3 / 100}
    ref = fem.run(scene(over))
    sc = scene({k: v for k, v in over.items() if k != "pulse.cycles"})
    tab = fem.run(with_trace(sc, *sampled(sc, 4001, 1)))
    assert tab.integrator == ref.integrator == "implicit"
    assert tab.rho_end == pytest.approx(ref.rho_end, rel=1e-5)


def test_the_end_rule_and_the_cap_of_each_shape():
    T = 29e-6
    undamped = build_model(scene())
    damped = build_model(scene(**{"pulse.decrement": 0.5}))
    assert EndRule(undamped, 1e-4).endless and not EndRule(damped, 1e-4).endless
    floor_periods = math.ceil(math.log(ENVELOPE_FLOOR) / math.log(0.5))  # the envelope below 1e-3: 10
    assert load_end(damped) == pytest.approx(floor_periods * T)
    assert default_time_cap(damped) == pytest.approx(max((floor_periods + 30) * T, 3 * window(damped)))
    assert load_end(build_model(scene(**{"pulse.decrement": 0.5, "pulse.cycles": 4}))) == pytest.approx(4 * T)
    assert math.isinf(load_end(undamped))
    sc = scene()
    t = np.linspace(0.0, 10 * T, 2001)
    quiet = np.where(t < 2 * T, 0.5e9 * np.sin(np.pi * t / T) ** 2, 1e-5 * 0.5e9)  # a quiet record after 2 T
    m = build_model(with_trace(sc, t, quiet))
    assert load_end(m) == pytest.approx(2 * T, rel=1e-2)
    assert default_time_cap(m) == pytest.approx(load_end(m) + max(30 * T, 3 * window(m)))
    rule = EndRule(m, 1e-4)
    assert rule.rest_from == load_end(m) and rule.periods_per_window is None
    from lumped.solver import solve as lumped_solve

    lum = lumped_solve(sc)
    assert expected_end(m, lum, math.inf) >= load_end(m) + window(m)


def rising(sc, rise, peak=0.5e9):
    """A crowbarred discharge's table: up to ``peak`` within ``rise``, down to 0 over 29 us."""
    return with_trace(sc, [0.0, rise, 10e-6, 20e-6, 29e-6], [0.0, peak, 0.8 * peak, 0.3 * peak, 0.0])


def test_the_implicit_step_resolves_a_traces_rise():
    """The implicit integrator takes the pressure at its step ends: under a trace its step is at
    most 1/RISE_STEPS of the fastest rise by half the peak (fem.auto.implicit_max_step), whatever
    fem.dt asks; sin^2 keeps its T/400, a trace sampled from sin^2 too (its rise T/6 is longer),
    the explicit step is not touched. Its point, on 8 elements over the first 1 us of a 100 ns
    rise: the work of p_c booked right (energy residual measured -2.5e-7; with the step of T/400,
    72 ns, which jumps the rise: -5.6e-6)."""
    from fem.auto import RISE_STEPS, implicit_max_step, max_step
    from lumped.pulse import rise_time

    T = 29e-6
    small = {"fem.elements_powder": 8, "fem.elements_shell": 2, "fem.integrator": "implicit"}
    plain = fem.prepare(scene(small))
    assert implicit_max_step(plain.model) == max_step(plain.model) and plain.settings.dt is None
    smooth = with_trace(scene(small), *sampled(scene(), 2001, 1))
    spacing = T / 2000 / RISE_STEPS
    assert implicit_max_step(build_model(smooth)) == pytest.approx(T / 6 / RISE_STEPS, abs=spacing)
    assert fem.prepare(smooth).estimate.dt == pytest.approx(T / 400, rel=1e-9) == plain.estimate.dt
    for extra in ({}, {"fem.dt": T / 100}):
        sc = rising(scene({**small, **extra}), 100e-9)
        m = build_model(sc)
        assert rise_time(m.pulse) == pytest.approx(50e-9, rel=1e-9)
        assert implicit_max_step(m) == pytest.approx(50e-9 / RISE_STEPS, rel=1e-9)
        assert fem.prepare(sc).estimate.dt == pytest.approx(50e-9 / RISE_STEPS, rel=1e-9)
    explicit = fem.prepare(rising(scene({**small, "fem.integrator": "explicit"}), 100e-9))
    assert explicit.estimate.dt == pytest.approx(fem.prepare(scene({**small, "fem.integrator": "explicit"}))
                                                 .estimate.dt, rel=1e-3)
    r = fem.run(rising(scene({**small, "fem.t_max": 1e-6}), 100e-9))
    assert r.ended_by == "time_cap" and r.steps >= 1e-6 / (50e-9 / RISE_STEPS) - 2
    assert abs(r.energy_residual) < 1e-6


def test_a_sharp_rise_is_a_sudden_load_for_the_integrators_choice():
    """fem.auto's quasi-static test weighs a trace by its fastest rise too (load_time: six rises, a
    sin^2 period): a 500 us pulse sampled from sin^2 is trusted to the implicit integrator as sin^2
    is; the same length rising within 1 us is not (a sudden load, whose waves HHT would damp)."""
    from fem.auto import equal_error_steps, load_time
    from fem.plan import peak_speed

    long = {"pulse.period": 500e-6}
    ref = fem.prepare(scene(long), max_steps=math.inf, max_work=math.inf)
    v = peak_speed(ref.lumped)
    n_ref = equal_error_steps(ref.model, v)
    assert n_ref is not None
    smooth = build_model(with_trace(scene(long), *sampled(scene(long), 4001, 1)))
    assert load_time(smooth) == pytest.approx(500e-6, rel=2e-3)
    assert equal_error_steps(smooth, v) == pytest.approx(n_ref, rel=1e-12)
    sharp = build_model(with_trace(scene(long), [0.0, 1e-6, 250e-6, 500e-6], [0.0, 0.5e9, 0.3e9, 0.0]))
    assert load_time(sharp) == pytest.approx(3e-6, rel=1e-9)
    assert equal_error_steps(sharp, v) is None
