"""Property-based tests over random valid scenes: no crash, no NaN, rho0 <= rho_end <= rho_max,
and for endless trains an end state that no later period can move."""
import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lumped import kernel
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
    r = P.result(scene.pulse.amplitude, scene.pulse.period)
    pw = scene.powder
    for value in (r.rho_end, r.theta_end, r.impact_speed, r.t_end):
        assert math.isfinite(value)
    assert pw.rho0 * (1 - 1e-12) <= r.rho_end <= pw.rho_max
    assert r.ended_by in ("rest", "creep", "zero_porosity")
    assert r.reached_zero == (r.ended_by == "zero_porosity") and (r.impact_speed >= 0)
    if r.ended_by == "rest" and scene.pulse.cycles is None and scene.pulse.shape == "sin2":
        # the end state of an endless train: no later period can move it
        assert kernel.resistance(r.R[-1], P.par, P.x, P.c) >= scene.pulse.amplitude * (1 - 1e-9)
