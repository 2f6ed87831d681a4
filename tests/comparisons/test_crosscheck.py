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
