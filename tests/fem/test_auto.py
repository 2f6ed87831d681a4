"""The automatic integrator (fem.auto): the cheaper of the two at equal error on the scene's own mesh
and pulse; a finer mesh never trades the explicit answer for a worse implicit one."""
import math

import numpy as np
import pytest

from fem import prepare, run
from fem.auto import FRONT_STEPS, RHO_TOL, TIME_ERROR, equal_error_steps
from fem.mesh import POWDER
from fem.plan import peak_speed
from fem.settings import load_scene
from helpers import ROOT

UNLIMITED = {"max_steps": math.inf, "max_work": math.inf}


def plan(**over):
    return prepare(load_scene(ROOT / "scenes/default.toml", over), **UNLIMITED)


@pytest.mark.parametrize("n", [25, 200, 3000])
def test_a_pulse_short_against_the_elastic_round_trip_stays_explicit_on_every_mesh(n):
    """The default scene's period is ~10 elastic round trips: the implicit integrator's damping of
    the waves it does not resolve changes the rebound and the recompaction (measured: T/400 on 800
    elements put theta at the rod 0.008 off the explicit run's), so "auto" keeps the explicit
    reference at 25, 200 and 3000 powder elements alike (the implicit one used to be picked at 3000:
    theta at the rod 0.037 against 0.121)."""
    p = plan(**{"fem.elements_powder": n})
    assert p.integrator == "explicit"
    assert equal_error_steps(p.model, peak_speed(p.lumped)) is None


def test_coarse_and_fine_meshes_give_the_same_answer():
    """Default scene (endless train), "auto" on 25 and 200 powder elements: rho_end within 0.05 %
    (measured 2913.15 and 2912.90; 800 elements 2912.77); theta at the rod 0.126 and 0.121: the
    innermost of 25 elements is 360 um wide and averages the porosity's rise away from the rod,
    which 200 elements (45 um) resolve (800 elements: 0.120), so the bound there is 0.006, not the
    0.005 between resolved meshes; both integrators alike."""
    r25, r200 = (run(plan(**{"fem.elements_powder": n})) for n in (25, 200))
    assert r25.integrator == r200.integrator == "explicit"
    assert r25.rho_end == pytest.approx(r200.rho_end, rel=5e-4)
    assert abs(r25.theta_min - r200.theta_min) < 6e-3
    # like with like: the 200-element field over the 25-element mesh's innermost element (the
    # porosity of the unloaded volume of the fine elements inside it) is the coarse value (measured
    # 0.1268 against 0.1263; 800 elements 0.1273): the gap above is the coarse mesh's resolution
    a, b, _ = powder_elements(r25)
    i = int(np.argmin(r25.theta[r25.region == POWDER]))
    fa, fb, m = powder_elements(r200)
    th = r200.theta[r200.region == POWDER]
    inside = (0.5 * (fa + fb) >= a[i]) & (0.5 * (fa + fb) <= b[i])
    assert inside.sum() >= 6
    averaged = 1.0 - m[inside].sum() / (m[inside] / (1.0 - th[inside])).sum()
    assert abs(averaged - r25.theta_min) < 2e-3


def powder_elements(r):
    """(inner radius, outer radius, mass) of each powder element of an FE result, at the end."""
    pw = r.region == POWDER
    return r.x[r.left][pw], r.x[r.left + 1][pw], r.mass_e[pw]


def test_the_implicit_equal_error_step_resolves_the_pulse_and_the_front():
    """500 us pulse (170 round trips: the implicit integrator is trusted): at least the steps per
    period its time error needs for RHO_TOL, and the front limit FRONT_STEPS T v / h_min (h_min:
    the smallest powder element), which grows with the element count: refining the mesh shortens
    the implicit step with it."""
    C, p = TIME_ERROR
    steps = {}
    for n in (25, 200, 3000):
        pl = plan(**{"pulse.period": 500e-6, "fem.elements_powder": n})
        v = peak_speed(pl.lumped)
        h = (pl.model.r0[pl.model.left + 1] - pl.model.r0[pl.model.left])[pl.model.powder]
        steps[n] = equal_error_steps(pl.model, v)
        assert steps[n] == pytest.approx(max((C / RHO_TOL) ** (1 / p), FRONT_STEPS * 500e-6 * v / h.min()))
    assert steps[3000] > steps[200] >= steps[25] >= (C / RHO_TOL) ** (1 / p)


@pytest.mark.parametrize("n, T, chosen", [
    (25, 500e-6, "explicit"),  # measured: explicit 0.24 s, the cheapest implicit at equal error 0.45 s
    (200, 500e-6, "implicit"),  # measured: explicit 14.4 s, the implicit at T/400 1.8 s
    (200, 10e-3, "implicit"),  # explicit ~2e6 steps per period
    (200, 29.0, "implicit"),  # quasi-static: the implicit integrator in a few thousand steps
])
def test_auto_picks_the_cheaper_at_equal_error(n, T, chosen):
    """Where benchmarks/bench_auto.py measured both integrators to equal error (RHO_TOL, THETA_TOL)
    the rule picks the one that was the cheaper; picking the implicit one it steps at the equal-error
    step (its time error within RHO_TOL)."""
    p = plan(**{"fem.elements_powder": n, "pulse.period": T})
    assert p.integrator == chosen
    if chosen == "implicit":
        assert p.dt == pytest.approx(T / equal_error_steps(p.model, peak_speed(p.lumped)))
        C, order = TIME_ERROR
        assert C * (p.dt / T) ** order <= RHO_TOL * (1 + 1e-12)


def test_forced_integrators_and_a_set_step_are_kept():
    assert plan(**{"fem.integrator": "implicit"}).dt == pytest.approx(29e-6 / 400)
    assert plan(**{"fem.integrator": "explicit", "pulse.period": 10e-3}).integrator == "explicit"
    assert plan(**{"pulse.period": 10e-3, "fem.dt": 10e-3 / 500}).dt == pytest.approx(10e-3 / 500)
