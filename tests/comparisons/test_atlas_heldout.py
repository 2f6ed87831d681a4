"""The held-out scenes of the validity atlas (comparisons.atlas.heldout): seeded, inside the atlas's
domain, off its grid, every powder and panel drawn."""
import collections
import math

import pytest

from comparisons.atlas import study as at
from comparisons.atlas.heldout import GRID, OFF_GRID, off_grid, raw_scene, sample
from fem.settings import scene_from_dict

P_M0_STAR = {"AM": 1.11e9, "alpha-AM": 2.13e9}


def test_same_seed_same_scenes_other_seed_others():
    a = sample(40, seed=5)
    assert a == sample(40, seed=5)
    assert [h.T for h in a] != [h.T for h in sample(40, seed=6)]


def test_every_powder_and_panel_about_equally_often():
    n = 120
    counts = collections.Counter((h.powder, h.panel) for h in sample(n))
    assert len(counts) == 2 * len(at.PANELS)
    assert set(counts.values()) == {n // (2 * len(at.PANELS))}


def test_inside_the_domain_and_off_the_grid():
    for h in sample(200):
        name, ykey, fixed = next(p for p in at.PANELS if p[0] == h.panel)
        coords = {"T_us": h.T * 1e6, "r_m_R0": h.r_m_R0, "R_c0_R0": h.R_c0_R0, "fraction": h.fraction}
        for key, value in fixed.items():  # the panel's fixed values, exactly
            assert coords[key] == value
        for key in ("T_us", ykey):  # the drawn ones: inside the grid's span, between its lines
            assert min(GRID[key]) < coords[key] < max(GRID[key])
            assert off_grid(key, coords[key])
        # the period, judged here on its own: at least OFF_GRID of the local log spacing from the grid
        x = math.log(h.T * 1e6)
        a = max(math.log(g) for g in GRID["T_us"] if math.log(g) < x)
        b = min(math.log(g) for g in GRID["T_us"] if math.log(g) > x)
        assert min(x - a, b - x) >= OFF_GRID * (b - a)


def test_off_grid_refuses_grid_values_and_values_beside_them():
    for key in ("T_us", "r_m_R0", "R_c0_R0", "fraction"):
        for g in GRID[key]:
            assert not off_grid(key, g)
    assert not off_grid("r_m_R0", 0.3 + 0.01)  # within 15 % of the 0.2 spacing
    assert off_grid("r_m_R0", 0.4)
    assert not off_grid("fraction", 0.95)  # beyond the grid's span


def test_the_decrement_has_its_own_stream():
    plain, damped = sample(30), sample(30, decrement=True)
    assert [(h.T, h.r_m_R0, h.R_c0_R0, h.fraction) for h in plain] == \
        [(h.T, h.r_m_R0, h.R_c0_R0, h.fraction) for h in damped]
    assert all(h.decrement is None for h in plain)
    assert all(0 < h.decrement < 1 and off_grid("decrement", h.decrement) for h in damped)


def test_the_scenes_are_valid_scenes_at_their_amplitude():
    for h in sample(20):
        s = scene_from_dict(raw_scene(h, P_M0_STAR), source="held-out")
        assert s.pulse.amplitude == pytest.approx(h.fraction * P_M0_STAR[h.powder])
        assert s.geometry.powder_radius == at.R0
        assert s.pulse.cycles is None  # the endless train the atlas's grid runs


def test_bad_n_is_refused():
    with pytest.raises(ValueError, match="n must be"):
        sample(0)
