"""The claims' verdicts from synthetic curves: each verdict holds on curves built to satisfy its
claim, and flips when the numbers that decide it are moved (a maximum shifted, a linear term
added, a scaling exponent changed); and the measures behind them on exact cases."""
import math

import numpy as np
import pytest

from comparisons.claims import rods, scaling, shells
from comparisons.claims.cases import PaperCurve, paper_curves
from comparisons.claims.catalog import CLAIMS, IDS, judge
from comparisons.claims.measures import Curve, distance, peak, power_fit, rises
from comparisons.claims.verdict import Part, decide

US, R0 = 1e-6, 10e-3
ERR = 0.05  # kg/m^3: the synthetic curves' numerical error


def pc(fig, idx, param, key, powder="alpha-AM", quantity="rho_end"):
    return PaperCurve(fig, idx, f"curve {idx}", {"powder": {"name": powder}}, key, (), quantity, param)


def curve(x, y, log=False, err=ERR):
    x = np.asarray(x, dtype=float)
    return Curve(x, np.asarray(y, dtype=float), np.full(x.size, err), None, (), log)


def bump(T, T_star, height, base, width=0.5):
    return base + height * np.exp(-np.log(T / T_star) ** 2 / (2 * width ** 2))


T4 = np.geomspace(1.5e-6, 200e-6, 25)
RODS = (0.0, 0.4, 0.6, 0.8, 0.95, 0.99)


def fig4(T_star=lambda x: 40e-6 * math.sqrt(1 - x), height=lambda x: 300 - 100 * x, bumps=None):
    """Fig. 4 curves: a maximum at ``T_star(r_m/R0)`` (default ~ sqrt(h0), eq. (13)), lower for
    thicker rods, over a base that falls with the rod; ``bumps``: ``{rod: f(T)}`` added."""
    out = {}
    for i, x in enumerate(RODS):
        y = bump(T4, T_star(x), height(x), 1500 - 20 * x)
        if bumps and x in bumps:
            y = y + bumps[x](T4)
        out[(4, i)] = (pc(4, i, x, "pulse.period"), curve(T4, y, log=True))
    return out


X3 = np.array([0, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.85, 0.9, 0.95, 0.99])


def fig3(linear=0.0, fall=True):
    """Fig. 3: short periods (AM 20 us, alpha-AM 15 us) rise as r_m^2 to a maximum near 0.85 and fall
    fast (unless ``fall`` is False); long periods fall as r_m^2; ``linear``: a linear term added
    to AM's short-period curve."""
    out = {}
    for i, (powder, T, short) in enumerate((("AM", 20e-6, True), ("AM", 200e-6, False),
                                            ("alpha-AM", 15e-6, True), ("alpha-AM", 100e-6, False))):
        x = X3
        if short:
            y = 2000 + 150 * x ** 2 - (4e4 * np.maximum(x - 0.85, 0) ** 2 if fall else 0)
            if powder == "AM":
                y = y + linear * x
        else:
            y = 1900 - 100 * x ** 2
        out[(3, i)] = (pc(3, i, T, "geometry.rod_radius", powder), curve(x * R0, y, err=0.005))
    return out


SHELLS = (1.0, 1.1, 1.5, 3.0, 10.0, 30.0)
TR = np.geomspace(15e-6, 300e-6, 21)


def fig5(power=0.5):
    """Fig. 5: one curve of ``T / (ln R_c0/R0)^power`` whose height tends to a limit like
    ``1/ln(R_c0/R0)`` (eq. (14): collapse as the shell thickens), on the shells' T_r grid."""
    out = {}
    for i, x in enumerate(SHELLS):
        s = math.sqrt(math.log(x)) if x > 1 else 1.0
        T = TR * s
        scale = math.log(x) ** power if x > 1 else 1.0
        y = bump(T / scale, 100e-6, 150 + (50 / math.log(x) if x > 1 else 0), 1480)
        out[(5, i)] = (pc(5, i, x, "pulse.period"), curve(T, y, log=True))
    return out


D6 = np.array([0, 0.25, 0.5, 0.75, 1, 1.5, 2, 2.5, 3, 4, 5, 6, 8, 10]) * 1e-3


def fig6(max_at=2e-3, long_height=40.0):
    """Fig. 6: per powder, the T* curve falls from Delta0 = 0; the long-period one has a maximum of
    ``long_height`` at ``max_at``."""
    out = {}
    for i, (powder, T, short) in enumerate((("AM", 34.4e-6, True), ("AM", 150e-6, False),
                                            ("alpha-AM", 27.6e-6, True), ("alpha-AM", 70e-6, False))):
        if short:
            y = 1500 + 350 * np.exp(-D6 / 2e-3)
        else:
            y = 1640 + long_height * np.exp(-((D6 - max_at) / 2.5e-3) ** 2)
        out[(6, i)] = (pc(6, i, T, "geometry.shell_radius", powder), curve(R0 + D6, y))
    return out


T1 = np.array([10, 14, 17, 20, 22, 24, 26, 28, 30, 33, 38, 46]) * US


def fig1(T_min=None):
    T_min = T_min or {"AM": 29 * US, "alpha-AM": 21 * US}
    out = {}
    for i, powder in enumerate(("AM", "alpha-AM")):
        y = 1e9 * (1 + 5 * np.log(T1 / T_min[powder]) ** 2)
        out[(1, i)] = (pc(1, i, powder, "pulse.period", powder, "p_m0"), curve(T1, y, log=True, err=1e6))
    return out


def verdict(check, cs):
    parts, ev = check(cs)
    return decide("claim", "model", parts, ev, "")


def test_no_rod_best_holds_and_flips_when_a_rods_maximum_moves():
    assert verdict(rods.no_rod_best, fig4()).verdict == "holds"
    moved = fig4(T_star=lambda x: 60e-6 if x == 0.8 else 40e-6 * math.sqrt(1 - x))
    v = verdict(rods.no_rod_best, moved)
    assert v.verdict == "holds_partly" and "0.8" not in v.holds_for and "0.6" in v.holds_for
    higher = fig4(height=lambda x: 300 + 100 * x)
    assert verdict(rods.no_rod_best, higher).verdict == "fails"


def test_falls_with_rod_holds_partly_where_a_curve_rises():
    assert verdict(rods.falls_with_rod, fig4()).verdict == "holds"
    rise = {0.6: lambda T: 200 * np.exp(-np.log(T / 100e-6) ** 2 / 0.02)}
    v = verdict(rods.falls_with_rod, fig4(bumps=rise))
    assert v.verdict == "holds_partly"
    assert any(p.holds is False and "rises" in p.why for p in v.parts)
    assert v.evidence["largest_rise_kg_m3"] > 10


def test_weak_small_rod_fails_with_a_linear_term():
    v = verdict(rods.weak_small_rod, fig3())
    assert v.verdict == "holds"
    assert all(abs(n - 2) < 0.05 for k, n in v.evidence.items() if k.startswith("exponent[")
               and "alpha-AM@15" in k)
    v = verdict(rods.weak_small_rod, fig3(linear=400.0))
    assert v.verdict == "holds_partly" and not any(p.holds for p in v.parts if p.label == "AM T = 20 us")


def test_short_period_max_needs_an_interior_maximum_and_a_fast_fall():
    assert verdict(rods.short_period_max, fig3()).verdict == "holds"
    assert verdict(rods.short_period_max, fig3(fall=False)).verdict == "fails"


def test_thin_layer_scaling_flips_with_the_exponent():
    v = verdict(scaling.thin_layer_scaling, fig4())
    assert v.verdict == "holds", v.text()
    key = "h0/R0=0.05 & h0/R0=0.01"
    assert v.evidence[f"exponent[{key}]"] == pytest.approx(0.5, abs=2 * v.evidence[f"exponent_sigma[{key}]"])
    linear = verdict(scaling.thin_layer_scaling, fig4(T_star=lambda x: 40e-6 * (1 - x)))
    assert linear.verdict != "holds"
    assert [p.holds for p in linear.parts if p.label.startswith(("T*", "collapse"))] == [False, False]


def test_thick_shell_similarity_flips_when_the_curves_scale_otherwise():
    v = verdict(scaling.thick_shell_similarity, fig5())
    assert v.verdict == "holds", v.text()
    assert verdict(scaling.thick_shell_similarity, fig5(power=1.0)).verdict != "holds"
    assert not verdict(scaling.thick_shell_similarity, fig5(power=0.0)).parts[0].holds


def test_fig6_claims_follow_the_long_period_maximum():
    assert verdict(shells.thin_shell_best, fig6()).verdict == "holds"
    assert verdict(shells.slight_max, fig6()).verdict == "holds"
    far = verdict(shells.slight_max, fig6(max_at=6e-3))
    assert far.verdict == "fails" and all("0.6" in p.why for p in far.parts)
    # a long-period maximum above the T* curve's value at Delta0 = 0: no longer the densest there
    assert verdict(shells.thin_shell_best, fig6(long_height=300.0)).verdict == "holds_partly"


def test_threshold_minimum_near_the_published_periods():
    assert verdict(shells.threshold_minimum, fig1()).verdict == "holds"
    v = verdict(shells.threshold_minimum, fig1({"AM": 38 * US, "alpha-AM": 21 * US}))
    assert v.verdict == "holds_partly" and v.holds_for == "alpha-AM"


def test_judge_gives_every_claim_a_verdict_for_every_model():
    cs = {**fig1(), **fig3(), **fig4(), **fig5(), **fig6()}
    out = judge({"lumped": cs, "fem": fig1()})
    assert tuple(out) == IDS and len(IDS) == len(CLAIMS) == 9
    assert all(out[i]["lumped"].verdict == "holds" for i in IDS), {i: out[i]["lumped"].text() for i in IDS}
    assert out["fig1-threshold-minimum"]["fem"].verdict == "holds"


def test_decide_counts_parts():
    yes, no, na = Part("a", True), Part("b", False), Part("c", None)
    assert decide("x", "m", [yes, yes], {}, "").verdict == "holds"
    assert decide("x", "m", [yes, no], {}, "").holds_for == "a"
    assert decide("x", "m", [no, no], {}, "").verdict == "fails"
    assert decide("x", "m", [na], {}, "").verdict == "undecided"
    assert decide("x", "m", [yes, na], {}, "").verdict == "holds_partly"


def test_peak_vertex_of_a_parabola_and_its_uncertainty():
    x = np.linspace(0, 10, 11)
    p = peak(curve(x, 5 - (x - 3.3) ** 2))
    assert p.x == pytest.approx(3.3, abs=1e-9) and p.u == pytest.approx(0, abs=1e-9) and p.interior
    flat = peak(curve(x, -0.001 * (x - 3.3) ** 2))  # within the errors everywhere near the maximum
    assert flat.x_lo <= 1.0 and flat.x_hi >= 5.0
    edge = peak(curve(x, x))
    assert edge.index == 10 and not edge.interior


def test_power_fit_distance_and_rises_on_exact_cases():
    x = np.array([1.0, 2.0, 4.0, 8.0])
    f = power_fit(x, 3 * x ** 0.5, np.zeros(4))
    assert f.n == pytest.approx(0.5) and f.sigma == pytest.approx(0, abs=1e-12)
    a = curve(np.geomspace(1, 10, 9), np.arange(9.0), log=True)
    assert distance(a, a).max_diff == pytest.approx(0) and distance(a, a).excess < 0
    assert rises([0, 1, 2], [3.0, 3.05, 2.0], [0.05] * 3) == []  # a rise within the errors
    assert rises([0, 1, 2], [3.0, 3.5, 2.0], [0.05] * 3) == [(0.0, 1.0, pytest.approx(0.5))]


def test_paper_curves_follow_the_figures():
    full = paper_curves("full")
    assert {c.figure for c in full} == {1, 3, 4, 5, 6}
    assert min(len(c.values) for c in full) >= 12
    shells5 = [c for c in full if c.figure == 5 and c.param > 1]
    tr = [np.array(c.values) / math.sqrt(math.log(c.param)) for c in shells5]
    assert all(np.allclose(t, tr[0], rtol=1e-5) for t in tr)  # one grid in T_r (eq. (14))
