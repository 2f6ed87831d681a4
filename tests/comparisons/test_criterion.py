"""The criterion of the validity atlas: the groups are the FE's physics (its wave speeds), the fit
finds the group that decides a known boundary and misclassifies few held-out points of it."""
import math

import pytest

from comparisons.atlas import criterion
from comparisons.atlas import study as atlas


def test_group_wave_speeds_are_the_fe_ones():
    from fem.elements import wave_speed
    from fem.mesh import POWDER, SHELL
    from lumped import copper
    from lumped.groups import groups, longitudinal_speed
    from lumped.powders import AM

    c_p = wave_speed(POWDER, AM.E_s, AM.nu_s, AM.theta0, AM.rho0)
    c_cu = wave_speed(SHELL, copper.E, copper.nu, 0.0, copper.rho_c)
    from lumped.porosity import phi

    E = AM.E_s * float(phi(AM.theta0))
    assert longitudinal_speed(E, AM.nu_s, AM.rho0) == pytest.approx(c_p, rel=1e-12)
    assert longitudinal_speed(copper.E, copper.nu, copper.rho_c) == pytest.approx(c_cu, rel=1e-12)
    g = groups(1e-3, 10e-3, 11e-3, AM, 0.5e9, 29e-6, 1.11e9)
    assert g["period_elastic"] == pytest.approx(29e-6 * c_p / 9e-3, rel=1e-12)
    assert g["shell_transit"] == pytest.approx(1e-3 / c_cu / 29e-6, rel=1e-12)
    assert g["period_wave"] == pytest.approx(29e-6 / (9e-3 * math.sqrt(AM.rho0 / 0.5e9)), rel=1e-12)
    assert g["mass_ratio"] == pytest.approx(8960 * (11 ** 2 - 10 ** 2) / (AM.rho0 * (10 ** 2 - 1)), rel=1e-12)
    assert groups(1e-3, 10e-3, 10e-3, AM, 0.5e9, 29e-6, 1.11e9)["shell_transit"] == 0.0


def synthetic_rows(rule):
    """The atlas grid of AM with parts set by ``rule(groups) -> (uniformity, elastic, recompaction)``."""
    rows = []
    for p, T, x, rc, f, names in atlas.points(("AM",)):
        r = {"powder": p, "T": T * 1e-6, "r_m_R0": x, "R_c0_R0": rc, "fraction": f, "p_m": f * 1.11e9,
             "panels": ";".join(names)}
        u, e, c = rule(criterion.row_groups(r, {"AM": 1.11e9}))
        r.update(rel_diff_uniformity=u, rel_diff_elastic=e, rel_diff_recompaction=c)
        rows.append(r)
    return rows


def test_fit_finds_the_group_of_a_known_boundary_and_validates_it_on_held_out_points():
    # uniformity beyond 1 % below a period_wave of 300, recompaction beyond 1 % for shells slower
    # than a tenth of the period; elastic never
    rows = synthetic_rows(lambda g: (0.03 if g["period_wave"] < 300 else 0.002, 0.001,
                                     -0.02 if g["shell_transit"] > 0.1 else 0.0))
    crit = criterion.fit(rows, {"AM": 1.11e9})
    u, c = crit["causes"]["uniformity"], crit["causes"]["recompaction"]
    assert "period_wave" in u["groups"]
    assert {"shell_transit", "mass_ratio"} & set(c["groups"])  # no shell: both vanish
    assert u["misclassified_test"] <= 0.03 and c["misclassified_test"] <= 0.03
    assert crit["causes"]["elastic"]["beyond_threshold"] == 0
    assert crit["points"]["test"] > 0.15 * len(rows) and crit["points"]["train"] > 0.6 * len(rows)
    assert crit["combined"]["misclassified_test"] <= 0.05
    # held-out points are fixed by their coordinates: the same points whatever the order
    assert [criterion.held_out(r) for r in rows[::-1]] == [criterion.held_out(r) for r in rows][::-1]


def test_shipped_criterion_misclassifies_few_held_out_atlas_points():
    # recomputed from the shipped atlas with lumped's own rule (lumped.groups.score), on the points no
    # fit has seen: as criterion.json says, and at most 25 % (docs/results.md reports the measured rate);
    # the lumped model's interpolated validity misclassifies at most 20 % of them
    import json

    import numpy as np

    from helpers import ROOT
    from lumped.groups import features, score
    from lumped.validity import read_table

    prov, rows = read_table(ROOT / "lumped" / "data" / "atlas.csv")
    crit = json.loads((ROOT / "lumped" / "data" / "criterion.json").read_text())
    rows = [r for r in rows if r["status"] == "ok" and criterion.held_out(r)]
    assert len(rows) >= 100
    wrong, wrong_by = 0, dict.fromkeys(criterion.CAUSES, 0)
    for r in rows:
        f = features(criterion.row_groups(r, crit["p_m0_star"]))
        beyond = {}
        for c in criterion.CAUSES:
            b = crit["causes"][c]
            beyond[c] = float(score(b, *(np.array([f[g]]) for g in b["groups"]))[0]) > 0
            wrong_by[c] += beyond[c] != (abs(float(r[f"rel_diff_{c}"])) > criterion.THRESHOLD)
        truth = max(abs(float(r[f"rel_diff_{c}"])) for c in criterion.CAUSES) > criterion.THRESHOLD
        wrong += any(beyond.values()) != truth
    rate = wrong / len(rows)
    assert rate == pytest.approx(crit["combined"]["misclassified_test"], abs=1e-12)
    assert rate <= 0.25
    assert crit["interpolation"]["misclassified"] <= 0.20
    assert crit["interpolation"]["in_domain"] >= 0.95 * crit["interpolation"]["held_out"]
    for c in criterion.CAUSES:
        assert wrong_by[c] / len(rows) == pytest.approx(crit["causes"][c]["misclassified_test"], abs=1e-12)
