"""``python -m comparisons crosscheck``: the extrapolation, the verdict's numbers against the two models
run independently, the output files, bad input."""
import json
import math
import subprocess
import sys

import pytest

from comparisons import report as rep
from fem.refine import richardson
from helpers import ROOT, make_fem_scene


def cli(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "comparisons", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize("p", [1.0, 2.0, 0.5])
def test_richardson_recovers_order_and_limit_of_a_synthetic_sequence(p):
    h = [0.1, 0.05, 0.025]
    vals = [3.0 + 0.7 * hh ** p + 0.05 * hh ** (p + 1) for hh in h]  # leading term of order p, and more
    ex = richardson(vals)
    assert ex.kind == "richardson"
    assert ex.order == pytest.approx(p, abs=0.08)
    # the extrapolation beats the finest value, and the estimated error bounds the true one
    assert abs(ex.value - 3.0) < 0.2 * abs(vals[-1] - 3.0)
    assert abs(ex.value - 3.0) <= ex.error
    assert ex.error == pytest.approx(abs(vals[-1] - 3.0), rel=0.25)  # the correction ~ the finest error


def test_richardson_two_values_and_non_monotone():
    ex = richardson([1.1, 1.05])  # first order assumed
    assert ex.kind == "assumed_order" and ex.value == pytest.approx(1.0) and ex.error == pytest.approx(0.05)
    ex = richardson([1.1, 1.05], order=2.0)
    assert ex.value == pytest.approx(1.05 - 0.05 / 3)
    ex = richardson([1.1, 0.95, 1.02])  # alternating: no order, the finest with the larger difference
    assert ex.kind == "non_monotone" and ex.order is None
    assert ex.value == 1.02 and ex.error == pytest.approx(0.15)
    ex = richardson([1.0, 1.01, 1.03])  # differences grow: an order < 0 is reported, no extrapolation
    assert ex.kind == "non_monotone" and ex.order < 0 and ex.value == 1.03


def test_crosscheck_numbers_are_those_of_the_two_models_run_independently(tmp_path):
    import fem
    from lumped.scene import with_overrides
    from lumped.solver import solve

    out = tmp_path / "cc"
    res = cli("crosscheck", ROOT / "scenes" / "default.toml", "--out", out, "--elements", 40, "--json",
              "--set", "pulse.cycles=1")
    assert res.returncode == 0, res.stderr
    s = json.loads(res.stdout)
    assert list(s) == ["lumped_rho_end", "fem_rho_end", "fem_rho_err", "rel_diff", "fem_theta_min",
                       "fem_theta_max", "fem_theta_std", "lumped_runtime_s", "fem_runtime_s",
                       "rel_diff_uniformity", "rel_diff_uniformity_err", "rel_diff_elastic",
                       "rel_diff_elastic_err", "rel_diff_recompaction", "rel_diff_recompaction_err",
                       "dominant_cause"]
    scene = make_fem_scene(cycles=1)
    lum = solve(scene)
    assert s["lumped_rho_end"] == pytest.approx(lum.rho_end, rel=1e-12)
    # the FE at 10, 20, 40 powder elements (the automatic shell mesh follows), the unloaded density,
    # extrapolated
    vals, spread = [], []
    for elements_powder in (10, 20, 40):
        r = fem.run(with_overrides(scene, {"fem.elements_powder": elements_powder,
                                           "fem.integrator": "explicit"}))
        from comparisons.fem_view import fem_row

        row = fem_row(r, scene)
        vals.append(row["rho_end"])
        spread.append((row["theta_min"], row["theta_max"], row["theta_std"]))
    ex = richardson(vals)
    assert s["fem_rho_end"] == pytest.approx(ex.value, rel=1e-12)
    assert s["fem_rho_err"] == pytest.approx(ex.error, rel=1e-9)
    assert s["rel_diff"] == pytest.approx((ex.value - lum.rho_end) / lum.rho_end, rel=1e-9)
    assert (s["fem_theta_min"], s["fem_theta_max"], s["fem_theta_std"]) == pytest.approx(spread[-1])
    # physics: the unloaded density lies between the initial and the full density, and the lumped
    # (uniform) porosity inside the FE's field; the two models agree on the mean to a few per cent
    rho0, rho_max = scene.powder.rho0, scene.powder.rho_max
    assert all(rho0 < v < rho_max for v in vals)
    assert s["fem_theta_min"] < lum.theta_end < s["fem_theta_max"]
    assert abs(s["rel_diff"]) < 0.03
    assert s["fem_runtime_s"] > 0 and s["lumped_runtime_s"] > 0
    # the files: CSV with provenance and one row per run, report with the verdict, the two plots
    prov, rows = rep.read_csv(out / "crosscheck.csv")
    assert (prov["what"] == "crosscheck" and prov["versions"]["numpy"]
            and prov["source"]["scene"]["pulse"]["cycles"] == 1)
    # one pulse: the train is the one pulse (no runs of its own), then the stiff limit, then the parts
    train = [(r["model"]) for r in rows if r["run"] == "train"]
    assert train == ["lumped", "fem", "fem", "fem", "fem_extrapolated"]
    assert [float(r["rho_end"]) for r in rows[1:4]] == pytest.approx(vals, rel=1e-12)
    assert not [r for r in rows if r["run"] == "one pulse"]
    stiff = [r for r in rows if r["run"] == "stiff limit" and r["model"] == "fem"]
    assert len(stiff) >= 2 and all(float(r["elastic_scale"]) >= 10 for r in stiff)
    parts = {r["model"]: float(r["rel_diff"]) for r in rows if r["run"] == "cause"}
    assert list(parts) == ["uniformity", "elastic", "recompaction", "total"]
    assert parts["recompaction"] == 0.0 and s["rel_diff_recompaction"] == 0.0
    assert parts["uniformity"] + parts["elastic"] == pytest.approx(s["rel_diff"], abs=1e-14)
    text = (out / "report.md").read_text()
    assert f"{100 * s['rel_diff']:+.3f} %" in text and "Split by cause" in text
    assert f"Dominant cause: {s['dominant_cause']}" in text
    for png in ("crosscheck_history.png", "crosscheck_theta.png", "crosscheck_causes.png"):
        assert (out / png).stat().st_size > 10_000


def test_same_inputs_same_numbers(tmp_path):
    a = cli("crosscheck", "--out", tmp_path / "a", "--elements", 8, "--levels", 2, "--json",
            "--set", "pulse.cycles=1")
    b = cli("crosscheck", "--out", tmp_path / "b", "--elements", 8, "--levels", 2, "--json",
            "--set", "pulse.cycles=1")
    assert a.returncode == 0 and b.returncode == 0, a.stderr + b.stderr
    sa, sb = json.loads(a.stdout), json.loads(b.stdout)
    for k in sa:
        if not k.endswith("runtime_s"):
            assert sa[k] == sb[k] or (isinstance(sa[k], float) and math.isnan(sa[k]) and math.isnan(sb[k])), k


@pytest.mark.parametrize("args, what", [
    (["--levels", "1"], "--levels"),
    (["--elements", "3"], "--elements"),
    (["no_such_scene.toml"], "no_such_scene.toml"),
    (["--set", "pulse.amplitude=-1"], "pulse.amplitude"),
    (["--out", "/proc/no/such/dir"], "--out"),
])
def test_bad_input_is_one_error_line_and_exit_2(args, what, capsys):
    from comparisons.cli import main

    try:
        code = main(["crosscheck", *args])
    except SystemExit as e:
        code = e.code
    err = capsys.readouterr().err
    assert code == 2, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:") and what in lines[0], err


@pytest.mark.parametrize("args, what", [
    (["--levels", "50"], "50 levels refined by 2 with the finest at 200 powder elements"),
    (["--levels", "8"], "would leave the coarsest with 1.56"),
])
def test_levels_the_mesh_cannot_support_are_refused_before_anything_runs(args, what, tmp_path, capsys):
    """crosscheck --levels 50 ran 44 levels clamped to 2 elements and reported '50 meshes refined by
    2': a ladder whose coarsest level falls below 2 powder elements, or whose levels do not double,
    is refused (fem.refine.check_levels), before the lumped run and before --out exists."""
    from comparisons.cli import main

    out = tmp_path / "cc"
    code = main(["crosscheck", *args, "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("error: crosscheck: ") and err.count("\n") == 1, err
    assert what in err and not out.exists()


SMALL = ["--elements", "8", "--levels", "2", "--set", "pulse.cycles=1", "--quick"]


@pytest.mark.parametrize("limit, named", [(["--max-steps", "1e3"], "more than --max-steps 1e+03"),
                                          (["--max-work", "100"], "more than --max-work 100 element-steps"),
                                          (["--max-steps", "0"], "--max-steps"),
                                          (["--max-work", "nan"], "--max-work")])
def test_a_refusal_names_the_option_that_raises_the_limit(limit, named, tmp_path, capsys):
    """crosscheck refused scenes with '... more than --max-steps 2e+07 ...; raise the limit' and had no
    such option: the limits it names are its options (read by the number reader: 0 and nan are
    refused), and a refused run writes nothing."""
    from helpers import call

    out = tmp_path / "cc"
    code, _, err = call(capsys, ["comparisons", "crosscheck", *SMALL, *limit, "--out", str(out)])
    assert code == 2 and err.startswith("error: ") and err.count("\n") == 1, err
    assert named in err and not out.exists()


def test_the_option_lets_the_refused_case_run(tmp_path, capsys):
    """The case refused at --max-steps 1e3 runs at a limit just above its estimate (the finest
    level's steps to the cap, fem.cost; the provenance records the limits) and is refused just
    below it."""
    from comparisons.crosscheck.runs import plans_of
    from helpers import call
    from lumped.scene import with_overrides

    scene = with_overrides(make_fem_scene(cycles=1), {"fem.elements_powder": 8})
    need = max(p.estimate.steps for p in plans_of(scene, 2, None, max_steps=math.inf))
    assert 1e3 < need < 1e5
    code, out, err = call(capsys, ["comparisons", "crosscheck", *SMALL, "--max-steps", f"{1.01 * need:g}",
                                   "--out", str(tmp_path / "cc"), "--json"])
    assert code == 0, err
    s = json.loads(out)
    assert scene.powder.rho0 < s["fem_rho_end"] < scene.powder.rho_max and abs(s["rel_diff"]) < 0.05
    prov, _ = rep.read_csv(tmp_path / "cc" / "crosscheck.csv")
    assert prov["max_steps"] == pytest.approx(1.01 * need, rel=1e-5) and prov["max_work"] == 3e9
    code, _, err = call(capsys, ["comparisons", "crosscheck", *SMALL, "--max-steps", f"{0.99 * need:g}",
                                 "--out", str(tmp_path / "cc2")])
    assert code == 2 and "--max-steps" in err


def test_the_limits_follow_the_expected_end_not_the_cap():
    """A thin layer's stiff-limit run (r_m/R0 0.977, elastic scale 1e3, the crosscheck's finest mesh):
    its cap lies ~10 expected ends out, so its steps to the cap exceed the FE's default step limit
    (fem.prepare refuses it) while its work to the expected end is ~1e-3 of the work limit: the
    crosscheck's defaults judge it by that work and plan it."""
    import fem
    from base.errors import InputError
    from comparisons.crosscheck.runs import MAX_WORK, plans_of
    from fem.cost import MAX_STEPS
    from fem.settings import scene_from_dict
    from lumped.scene import with_overrides

    raw = {"geometry": {"rod_radius": 9.77e-3, "powder_radius": 10e-3, "shell_radius": 10e-3},
           "powder": {"name": "AM"}, "pulse": {"amplitude": 0.5e9, "period": 60e-6, "cycles": 1}}
    top = plans_of(scene_from_dict(raw), 3, None)[-1]
    stiff = with_overrides(top.scene, {"fem.elastic_scale": 1e3, "fem.integrator": top.integrator})
    with pytest.raises(InputError, match="more than --max-steps"):
        fem.prepare(stiff)
    plan = plans_of(stiff, 3, None)[-1]  # the crosscheck's defaults
    est = plan.estimate
    assert est.steps > MAX_STEPS and est.t_max > 5 * est.t_expected
    assert est.work < 1e-2 * MAX_WORK


def test_the_stiff_search_ends_at_the_last_scale_whose_ladder_is_allowed():
    """A step limit between the stiff ladder's finest levels at elastic scales 10 and 100 (whose steps
    grow as sqrt(scale)): the split still completes, its stiff limit at 10, not shown converged, the
    reason naming the refused scale and the option (before, the refusal of the finer level ended the
    cross-check)."""
    from comparisons.crosscheck.causes import split
    from comparisons.crosscheck.runs import plans_of
    from lumped.scene import with_overrides

    scene = with_overrides(make_fem_scene(cycles=1), {"fem.elements_powder": 8})
    top = plans_of(scene, 2, None)[-1]
    same = {"fem.integrator": top.integrator}
    steps = [plans_of(with_overrides(top.scene, {"fem.elastic_scale": s, **same}), 1, None)[-1].estimate.steps
             for s in (10.0, 100.0)]
    assert steps[1] / steps[0] == pytest.approx(math.sqrt(10), rel=0.05)
    sp = split(scene, levels=2, max_steps=math.sqrt(steps[0] * steps[1]))
    assert sp.stiff_limit.scale == 10.0 and not sp.stiff_limit.converged
    assert "elastic scale 100 is refused" in sp.stiff_limit.why and "--max-steps" in sp.stiff_limit.why
    assert any("stiff limit is not shown" in n for n in sp.notes)
    assert sp.parts()["uniformity"][0] is not None


def test_a_thin_layers_automatic_mesh_is_raised_to_the_least_ladder():
    """A thin layer inside the atlas's domain (r_m/R0 0.99) has an automatic mesh of a few powder
    elements: crosscheck's three levels refused it ('would leave the coarsest with 1.75'). Its
    finest level now has the least a ladder of three needs (8: the coarsest 2), with a note; a mesh
    the scene sets is kept (and refused as before where too coarse)."""
    from comparisons.crosscheck.runs import ladder_finest, plans_of
    from fem.model import element_counts
    from fem.refine import MIN_LEVEL_ELEMENTS
    from fem.settings import scene_from_dict
    from lumped.scene import with_overrides

    raw = {"geometry": {"rod_radius": 9.9e-3, "powder_radius": 10e-3, "shell_radius": 11e-3},
           "powder": {"name": "AM"}, "pulse": {"amplitude": 0.5e9, "period": 29e-6, "cycles": 1}}
    scene = scene_from_dict(raw)
    own = element_counts(scene)[0]
    assert own < MIN_LEVEL_ELEMENTS * 4
    finest, note = ladder_finest(scene, 3)
    assert finest == MIN_LEVEL_ELEMENTS * 4 and f"has {own} powder elements" in note
    assert [p.elements_powder for p in plans_of(scene, 3, None, finest)] == [2, 4, 8]
    assert ladder_finest(scene, 3, finest=12) == (12, None)
    assert ladder_finest(scene, 2) == ((None, None) if own >= 4 else (4, ladder_finest(scene, 2)[1]))
    fixed = with_overrides(scene, {"fem.elements_powder": own})
    assert ladder_finest(fixed, 3) == (None, None)
    assert ladder_finest(make_fem_scene(), 8) == (None, None)  # 256 > a thick layer's 200: refused as before
