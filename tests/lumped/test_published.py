"""The paper's published numbers (docs/model.md, docs/powders.md): values within 1 %, extrema within
1.5 us."""
import numpy as np
import pytest

from helpers import make_scene
from lumped.solver import Prepared
from lumped.threshold import p_m0

US = 1e-6


def parabola_vertex(x, y):
    """Vertex of the parabola through the grid minimum/maximum and its two neighbours."""
    k = int(np.clip(np.argmin(y), 1, len(y) - 2))
    a, b, _ = np.polyfit(x[k - 1:k + 2], y[k - 1:k + 2], 2)
    return -b / (2 * a), np.polyval([a, b, _], -b / (2 * a))


@pytest.mark.parametrize("powder,T_pub,p_pub", [("AM", 29.0, 1.11e9), ("alpha-AM", 21.0, 2.13e9)])
def test_threshold_minimum_value_and_location(powder, T_pub, p_pub):
    scene = make_scene(powder=powder)
    prepared = Prepared(scene)
    assert p_m0(scene, T=T_pub * US, rtol=1e-6, prepared=prepared) == pytest.approx(p_pub, rel=0.01)
    T = np.arange(T_pub - 8, T_pub + 8.5, 1.0) * US
    p = []
    for Ti in T:
        p.append(p_m0(scene, T=Ti, rtol=1e-7, guess=p[-1] if p else p_pub, prepared=prepared))
    T_min, p_min = parabola_vertex(T / US, np.array(p))
    assert abs(T_min - T_pub) < 1.5
    assert p_min == pytest.approx(p_pub, rel=0.01)


def test_threshold_step_limit_AM():
    assert p_m0(make_scene(shape="step"), rtol=1e-6) == pytest.approx(1.94e9, rel=0.01)
    # and the periodic pulse approaches it as T -> 0
    scene = make_scene()
    assert p_m0(scene, T=0.2 * US, rtol=1e-5) == pytest.approx(p_m0(make_scene(shape="step"), rtol=1e-5),
                                                               rel=0.01)


@pytest.mark.parametrize("powder,p_m,T_pub,rho_pub",
                         [("alpha-AM", 0.3e9, 27.6, 1841.0), ("AM", 0.2e9, 34.4, 2247.0)])
def test_fig5_curve1_maximum_value_and_location(powder, p_m, T_pub, rho_pub):
    scene = make_scene(powder=powder, p_m=p_m, r_m=1e-3, R_c0=10e-3)  # r_m/R0 = 0.1, no shell
    assert not scene.geometry.has_shell
    prepared = Prepared(scene)
    T = np.arange(T_pub - 6, T_pub + 6.5, 1.0) * US
    rho = np.array([prepared.result(prepared.at(p_m, Ti)).rho_end for Ti in T])
    T_max, rho_max = parabola_vertex(T / US, -rho)
    assert abs(T_max - T_pub) < 1.5
    assert -rho_max == pytest.approx(rho_pub, rel=0.01)
    assert prepared.result(prepared.at(p_m, T_pub * US)).rho_end == pytest.approx(rho_pub, rel=0.01)
