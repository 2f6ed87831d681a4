"""The artificial viscosity in the stiff limit (fem.viscosity_linear, fem.viscosity_quadratic): the FE
error at a given mesh must not grow with elastic_scale.

One sin^2 pulse on the default geometry, run to t = 2T, 25 against 50 powder elements (automatic
shell) at elastic_scale 1, 10, 100. Measured (README "Artificial viscosity", 25/50/200 elements):
rho_end 2907.16/2906.88/2906.33 (scale 1), 2912.17/2912.59/2912.57 (10), 2912.58/2913.24/2913.40
(100) kg/m^3; the viscosity's share of the work 0.28 %, 0.16 %, 0.12 % at 25 elements. With the
linear term on the total volume rate (the former form) scale 100 gave 2772.7 at 50 elements
against 2876.0 at 200 (-3.6 %) and a viscous share of 12.9 %.
"""
import pytest

from fem import run
from fem.settings import scene_from_dict

GEOM = {"rod_radius": 1e-3, "powder_radius": 10e-3, "shell_radius": 11e-3}


def scene(n, scale):
    return scene_from_dict({"geometry": GEOM, "powder": {"name": "AM"},
                            "pulse": {"amplitude": 0.5e9, "period": 29e-6, "cycles": 1},
                            "fem": {"elements_powder": n, "elastic_scale": scale, "t_max": 58e-6,
                                    "integrator": "explicit"}})


@pytest.fixture(scope="module")
def runs():
    return {(n, s): run(scene(n, s)) for s in (1.0, 10.0, 100.0) for n in (25, 50)}


def test_mesh_error_does_not_grow_with_elastic_scale(runs):
    """|rho_end(25) / rho_end(50) - 1| below 5e-4 at every scale (measured 0.96e-4, 1.4e-4, 2.3e-4),
    and at scale 100 at most 3x the value at scale 1 plus 1e-4 (not several-fold)."""
    err = {s: abs(runs[(25, s)].rho_end / runs[(50, s)].rho_end - 1.0) for s in (1.0, 10.0, 100.0)}
    assert all(e < 5e-4 for e in err.values()), err
    assert err[100.0] < 3.0 * err[1.0] + 1e-4


def test_viscous_dissipation_does_not_scale_with_elastic_speed(runs):
    """The viscosity's share of the work of p_c does not rise with the elastic speed (a linear term
    on the total rate grows like sqrt(elastic_scale)); it is booked: the balance closes."""
    share = {s: runs[(25, s)].energy["viscous"] / runs[(25, s)].energy["work"] for s in (1.0, 10.0, 100.0)}
    assert all(v > 0 for v in share.values())
    assert share[100.0] <= share[1.0] and share[10.0] <= share[1.0]
    assert all(abs(r.energy_residual) < 1e-3 for r in runs.values())
