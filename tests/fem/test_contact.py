"""Unilateral contacts (docs/fem.md "Kinematics"): the compact lifts off the rod, the
shell separates and closes again conserving momentum, the energy balance closes with what the
impacts dissipate."""
import numpy as np
import pytest

from fem import run
from fem.contact import FREE, ROD, explicit_contacts
from fem.elements import Body
from fem.settings import scene_from_dict
from fem.status import N_ENERGY, W_CONTACT

GEOM = {"rod_radius": 1e-3, "powder_radius": 10e-3, "shell_radius": 11e-3}


def scene(T=29e-6, cycles=1, **fem):
    return scene_from_dict({"geometry": GEOM, "powder": {"name": "AM"},
                            "pulse": {"amplitude": 0.5e9, "period": T, "cycles": cycles}, "fem": fem})


@pytest.fixture(scope="module")
def runs():
    """Two pulses: the shell separates after the first and the second closes the gap again."""
    return {"explicit": run(scene(cycles=2, elements_powder=50, elements_shell=5)),
            "implicit": run(scene(T=2e-3, cycles=2, elements_powder=50, elements_shell=5,
                                  integrator="implicit"))}


@pytest.mark.parametrize("which", ["explicit", "implicit"])
def test_compact_lifts_off_the_rod(runs, which):
    """The compact springs back and leaves the rod: a gap at the end, the radial stress at the rod
    (innermost element's midpoint, half an element from the free surface) near zero against the
    compaction's stress there (measured 0.9 % at 50 elements, 0.1 % at 200, explicit; 0.03 %
    implicit); no tension is held by the rod (a glued rod would hold tension)."""
    r = runs[which]
    assert r.ended_by == "rest"
    assert r.gap_rod > 1e-7
    peak = -r.history["sigma_r_inner"].min()
    assert peak > 1e8
    assert abs(r.sigma[0, 0]) < 2e-2 * peak
    assert np.all(r.history["gap_rod"] >= -1e-15)  # never inside the rod


@pytest.mark.parametrize("which", ["explicit", "implicit"])
def test_shell_separates_and_closes_again(runs, which):
    """Powder and shell: the gap opens (the contact pressure would turn tensile) and closes again
    (an impact) during the run; never a penetration; the energy balance closes with the contact
    term (what the impacts dissipate is >= 0)."""
    r = runs[which]
    g = r.history["gap_shell"]
    assert g.min() >= -1e-12 * 11e-3
    is_open = g > 1e-9
    assert np.any(np.diff(is_open.astype(int)) == 1) and np.any(np.diff(is_open.astype(int)) == -1)
    assert r.energy["contact"] >= -1e-9 * r.energy["work"]
    assert abs(r.energy_residual) < (1e-5 if which == "explicit" else 5e-4)


def test_energy_balance_needs_the_contact_term(runs):
    """Explicit: the impacts dissipate far more than the residual; leaving their term out would
    not close the balance."""
    r = runs["explicit"]
    e = r.energy
    assert e["contact"] > 30 * abs(e["residual"])
    assert abs(e["residual"] + e["contact"]) / e["work"] > 1e-5


def body(m_p=2.0, m_s=3.0, inner=FREE, r_rod=0.0):
    """Three nodes: a free inner node, the powder's interface node 1, the shell's node 2."""
    mass = np.array([1.0, m_p, m_s])
    return Body(mass, np.ones(2), np.array([0, 1]), np.ones(2), np.full(2, 0.3), 1, inner, r_rod, True)


@pytest.mark.parametrize("vp,vs,gap", [(3.0, -1.0, 1e-6), (3.0, -1.0, 0.0), (0.5, 0.2, 0.0)])
def test_closing_impulse_conserves_momentum_and_books_the_loss(vp, vs, gap):
    """A pair that would penetrate within the step: equal and opposite impulses, the gap exactly
    closed at the end of the step, momentum conserved, the dissipation booked equal to the kinetic
    energy lost (no other force in this step)."""
    b = body()
    dt = 1e-6
    x = np.array([0.5, 1.0, 1.0 + gap])
    v = np.array([0.0, vp, vs])
    en = np.zeros(N_ENERGY)
    m = b.mass_node
    p0 = m[1] * vp + m[2] * vs
    ke0 = 0.5 * (m[1] * vp ** 2 + m[2] * vs ** 2)
    explicit_contacts(x, v, 0.0, vp, vs, b, dt, en)
    assert m[1] * v[1] + m[2] * v[2] == pytest.approx(p0, rel=1e-14, abs=1e-14)
    assert (x[2] + dt * v[2]) - (x[1] + dt * v[1]) == pytest.approx(0.0, abs=1e-15)
    ke1 = 0.5 * (m[1] * v[1] ** 2 + m[2] * v[2] ** 2)
    assert en[W_CONTACT] == pytest.approx(ke0 - ke1, rel=1e-12)
    assert en[W_CONTACT] > 0


def test_separating_pair_and_lifting_node_are_free():
    """A pair moving apart and a node leaving the rod: no impulse (no tension, no adhesion)."""
    b = body(inner=ROD, r_rod=0.5)
    x = np.array([0.5, 1.0, 1.0])
    v = np.array([0.1, -1.0, 2.0])
    en = np.zeros(N_ENERGY)
    explicit_contacts(x, v, 0.1, -1.0, 2.0, b, 1e-6, en)
    assert list(v) == [0.1, -1.0, 2.0] and en[W_CONTACT] == 0.0


def test_rod_stops_an_approaching_node():
    """A node that would enter the rod within the step stops on it; its kinetic energy is dissipated."""
    b = body(inner=ROD, r_rod=0.5)
    dt = 1e-6
    x = np.array([0.5 + 1e-7, 1.0, 1.2])
    v = np.array([-1.0, 0.0, 0.0])
    en = np.zeros(N_ENERGY)
    explicit_contacts(x, v, -1.0, 0.0, 0.0, b, dt, en)
    assert x[0] + dt * v[0] == pytest.approx(0.5, abs=1e-15)
    assert en[W_CONTACT] == pytest.approx(0.5 * 1.0 * (1.0 - v[0] ** 2), rel=1e-12)


def test_a_closed_contact_reports_a_gap_of_zero_never_a_negative_one():
    """Under a step load the compact ends pressed on the rod and the shell on the compact: both gaps
    are closed, and reported as 0 (the radii's round-off gave -1.7e-18 m at the shell)."""
    r = run(scene_from_dict({"geometry": GEOM, "powder": {"name": "AM"},
                             "pulse": {"amplitude": 0.5e9, "shape": "step"},
                             "fem": {"elements_powder": 16}}))
    assert r.gap_rod == 0.0 and r.gap_shell == 0.0
