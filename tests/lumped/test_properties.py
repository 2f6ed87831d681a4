"""Property-based tests over random valid scenes: no crash, no NaN, never decompacted, an end state
that the remaining pressure cannot move (step, endless train), creep at the quasi-static state,
and one more period never less dense."""
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lumped import path
from lumped.scene import scene_from_dict
from lumped.solver import Prepared


@st.composite
def scenes(draw):
    R0 = draw(st.floats(1e-3, 50e-3))
    r_m = draw(st.one_of(st.just(0.0), st.floats(1e-6, 0.98))) * R0
    R_c0 = R0 * draw(st.one_of(st.just(1.0), st.floats(1.0, 30.0)))
    shape = draw(st.sampled_from(["sin2", "step"]))
    pulse = {"amplitude": draw(st.floats(1e7, 6e9)), "period": draw(st.floats(0.5e-6, 2e-3)), "shape": shape}
    if shape == "sin2":
        cycles = draw(st.one_of(st.none(), st.integers(1, 4)))
        if cycles is not None:
            pulse["cycles"] = cycles
    powder = {"name": draw(st.sampled_from(["AM", "alpha-AM"])), "theta0": draw(st.floats(0.15, 0.85))}
    return scene_from_dict({"geometry": {"rod_radius": r_m, "powder_radius": R0, "shell_radius": R_c0},
                            "powder": powder, "pulse": pulse})


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes())
def test_random_scenes_end_sanely(scene):
    P = Prepared(scene)
    pu, pw = scene.pulse, scene.powder
    r = P.result()
    for value in (r.rho_end, r.theta_end, r.impact_speed, r.t_end):
        assert math.isfinite(value)
    assert r.ended_by in ("rest", "creep", "zero_porosity")
    assert r.impact_speed >= 0 and r.t_end >= 0
    assert r.rho_end >= pw.rho0 * (1 - 1e-12)  # the powder never moves outwards
    resist = path.resistance(r.R[-1], P.par)
    if r.ended_by == "rest":
        # a rest no remaining pressure can move: the constant p_m/2 of a step, p_m of an endless train
        if pu.shape == "step":
            assert resist >= 0.5 * pu.amplitude * (1 - 1e-9)
        elif pu.cycles is None:
            assert resist >= pu.amplitude * (1 - 1e-9)
    elif r.ended_by == "creep":  # finished at the quasi-static state of the endless train
        assert pu.cycles is None and resist == pytest.approx(pu.amplitude, rel=1e-6)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes().filter(lambda s: s.pulse.shape == "sin2" and s.pulse.cycles is not None))
def test_one_more_period_never_decompacts(scene):
    """A train of n + 1 periods is the n-train followed by more pressure: never less dense."""
    from lumped.scene import with_overrides

    n = scene.pulse.cycles
    longer = with_overrides(scene, {"pulse.cycles": n + 1})
    a = Prepared(scene).result()
    b = Prepared(longer).result()
    assert b.rho_end >= a.rho_end * (1 - 1e-9)
