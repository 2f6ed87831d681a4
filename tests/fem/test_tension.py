"""Tension after compaction (docs/fem.md "What every run must report"): the largest
radial or hoop tension in the compact after compaction (max_tension) and the porosity increase by
yielding in tension (dilation; the Skorokhod surface is symmetric: tension yields and dilates where
a real compact cracks)."""
import numpy as np
import pytest

from fem import run
from fem.settings import scene_from_dict

GEOM = {"rod_radius": 1e-3, "powder_radius": 10e-3, "shell_radius": 11e-3}


def scene(geometry=GEOM, p_m=0.5e9, T=29e-6, **fem):
    return scene_from_dict({"geometry": geometry, "powder": {"name": "AM"},
                            "pulse": {"amplitude": p_m, "period": T, "cycles": 1}, "fem": fem})


@pytest.mark.parametrize("integrator,T", [("explicit", 200e-6), ("implicit", 2e-3)])
def test_uniform_slow_compaction_leaves_no_tension(integrator, T):
    """Slow pulse, no rod, no shell (uniform compaction, docs/model.md): no tension worth the name
    after compaction (measured 6 MPa explicit, 0.8 MPa implicit, against p_m = 500 MPa) and no
    dilation at all."""
    r = run(scene(geometry={"rod_radius": 0.0, "powder_radius": 10e-3}, T=T, elements_powder=40,
                  integrator=integrator))
    assert r.ended_by == "rest"
    assert 0.0 <= r.max_tension < 0.02 * 0.5e9
    assert r.dilation == 0.0


@pytest.fixture(scope="module")
def impacts():
    """A 1 GPa pulse on the default geometry: the compact nearly dense (theta ~ 0.02) rebounds."""
    return [run(scene(p_m=1e9, elements_powder=n, elements_shell=5)) for n in (50, 100)]


def test_rebound_of_a_dense_compact_puts_it_in_tension_and_dilates_it(impacts):
    """After compaction, the waves reflected in the dense compact put it into GPa tension (measured
    2.86 / 2.87 GPa at 50 / 100 elements) and it yields in tension: its porosity rises by ~3e-3
    (3.08e-3 / 3.24e-3; 3.30e-3 / 3.31e-3 at 200 / 400: converged), all of it after t_compacted;
    tension within 5 %, dilation within 6 % between 50 and 100 elements."""
    for r in impacts:
        assert r.ended_by == "rest"
        h = r.history
        assert r.max_tension > 1e9
        assert r.max_tension >= r.sigma[r.region == 0, :2].max()  # the end state is after compaction
        assert r.dilation > 1e-3
        assert h["dilation"][np.searchsorted(h["t"], r.t_compacted)] < 1e-2 * r.dilation
        assert r.dilation == pytest.approx(h["dilation"][-1])
    a, b = impacts
    assert b.max_tension == pytest.approx(a.max_tension, rel=0.05)
    assert b.dilation == pytest.approx(a.dilation, rel=0.06)
