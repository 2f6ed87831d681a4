"""``python -m comparisons work-precision --quick``: orders, references, the cheapest runs, the crossover."""
import functools
import json
import math
from itertools import pairwise

import pytest

from comparisons import report as rep
from comparisons.cli import main
from comparisons.work_precision import measures as wpr


def test_crossover_and_orders_on_synthetic_series():
    expl = [{"error": e, "runtime_s": 0.1 / e} for e in (1e-1, 1e-2, 1e-3)]
    impl = [{"error": e, "runtime_s": 0.4 / e} for e in (3e-2, 3e-3, 3e-4)]
    c = wpr.crossover(expl, impl)
    assert c["ratio"] == pytest.approx(4.0, rel=1e-9)
    assert wpr.crossover(expl, [{"error": 1e-6, "runtime_s": 1}, {"error": 1e-7, "runtime_s": 2}]) is None
    rows = [{"knob": "elements", "elements_powder": n, "error": 0.3 / n ** 2} for n in (10, 20, 40)]
    assert wpr.orders(rows)[1:] == pytest.approx([2.0, 2.0])
    assert wpr.cheapest([{"error": 0.02, "runtime_s": 1}, {"error": 0.005, "runtime_s": 3},
                        {"error": 0.001, "runtime_s": 2}], 1e-2)["runtime_s"] == 2


def test_quick_study_numbers(tmp_path, capsys):
    out = tmp_path / "wp"
    code = main(["work-precision", "--quick", "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 0, err
    prov, rows = rep.read_csv(out / "work_precision.csv")
    by = {}
    for r in rows:
        by.setdefault(r["model"], []).append(r)
    # the FE reference lies beyond the plotted runs: from the finest plotted explicit mesh and the
    # finer one of the rows fem-reference (not plotted), the end rule tightened with the mesh
    fem_rows = by["fem-explicit"] + by["fem-implicit"]
    refs = {float(r["reference"]) for r in fem_rows}
    assert len(refs) == 1  # one reference for both integrators of a scene
    ref = refs.pop()
    ref_runs = by["fem-reference"]
    assert min(int(r["elements_powder"]) for r in ref_runs) > max(int(r["elements_powder"]) for r in fem_rows)
    assert ref == pytest.approx(float(ref_runs[-1]["rho_end"]), rel=1e-12)  # one reference level: that run
    assert ref not in {float(r["rho_end"]) for r in fem_rows}
    finest = by["fem-explicit"][-1]
    assert float(fem_rows[0]["reference_err"]) == pytest.approx(
        abs(float(finest["rho_end"]) - ref) / ref, rel=1e-9)
    for m in ("fem-explicit", "fem-reference", "fem-explicit-stiff10"):  # 1e-4 / 4 per halving
        for r in by[m]:
            assert float(r["rest_tol"]) == pytest.approx(1e-4 * (10 / float(r["elements_powder"])) ** 2)
    for r in fem_rows:
        assert float(r["error"]) == pytest.approx(abs(float(r["rho_end"]) - ref) / ref, rel=1e-9)
        assert float(r["error"]) > 0.0
    # the implicit converges level by level at a positive order; the explicit's coarse meshes on this
    # scene (10-40 elements, its endless train) are not yet asymptotic (1.3e-3, 1.7e-5, 4.9e-5
    # measured): its order is asserted on the short pulse (test_reference_beyond_...), here only
    # that refining 4x gains more than 10x
    errs = [float(r["error"]) for r in by["fem-implicit"]]
    assert all(b < a for a, b in pairwise(errs)), errs
    assert all(float(r["order"]) > 0.5 for r in by["fem-implicit"][1:])
    errs = [float(r["error"]) for r in by["fem-explicit"]]
    assert errs[-1] < 0.1 * errs[0], errs
    # the lumped solver converges with its tolerance: 1e-12 is far more accurate than 1e-4
    lum = {float(r["value"]): float(r["error"]) for r in by["lumped"]}
    assert lum[1e-12] < 1e-9 < lum[1e-4]
    # the stiff limit (elastic_scale 10, 100), each against its own reference: elasticity's effect on
    # the unloaded rho_end is small (docs/fem.md: it must vanish in the stiff limit), well below 0.1 %
    for m in ("fem-explicit-stiff10", "fem-explicit-stiff100"):
        stiff_ref = float(by[m][0]["reference"])
        own = by[m.replace("explicit", "reference")]  # its own reference runs, past its plotted ones
        assert stiff_ref == pytest.approx(float(own[-1]["rho_end"]), rel=1e-12)
        assert abs(stiff_ref - ref) / ref < 1e-3, (m, stiff_ref, ref)
    text = (out / "report.md").read_text()
    for s in ("The cheapest way to 1 %", "Crossover", "Richardson"):
        assert s in text
    assert (out / "work_precision.png").stat().st_size > 10_000
    assert math.isfinite(ref)


def test_bad_input(tmp_path, capsys):
    code = main(["work-precision", "--scenes", "nope", "--out", str(tmp_path / "w")])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("error:") and "nope" in err and len(err.strip().splitlines()) == 1


#: explicit levels only (the implicit series is the same code for every shape, and dear)
TINY = {"default": ((4, 8, 16), ())}
GEOMETRY = """[geometry]
rod_radius = 1.0e-3
powder_radius = 10.0e-3
shell_radius = 11.0e-3
[powder]
name = "AM"
"""


def tiny(monkeypatch, tmp_path, pulse):
    """A scene file of ``pulse`` (default geometry, AM) and the study on tiny levels: the FE
    explicit only (the implicit series is the same code for every shape, and dear), two rtols."""
    from comparisons.work_precision import study

    monkeypatch.setattr(study, "QUICK", TINY)
    monkeypatch.setattr(study, "warm_fem", lambda scene: None)  # the run times are not asserted here
    monkeypatch.setattr(study, "lumped_series", functools.partial(study.lumped_series, rtols=(1e-4, 1e-12),
                                                                  repeats=1))
    path = tmp_path / "s.toml"
    path.write_text(GEOMETRY + "[pulse]\n" + "".join(f"{k} = {json.dumps(v)}\n" for k, v in pulse.items()))
    return path


def converged(explicit, lumped):
    """The FE explicit converges to its extrapolation (errors falling, order > 0.5), ending at
    rest; the lumped solver with rtol."""
    errs = [float(r["error"]) for r in explicit]
    assert errs[2] < errs[1] < errs[0] < 1e-2 and wpr.orders(explicit)[2] > 0.5, errs
    assert all(r["ended_by"] == "rest" for r in explicit)
    lum = {float(r["value"]): float(r["error"]) for r in lumped}
    assert lum[1e-12] < 1e-9 < lum[1e-4]


def test_a_table_scene_from_the_command_line(tmp_path, capsys, monkeypatch):
    """``--scene FILE``: the series on a scene of its own (here a table, one hump of 5 us)."""
    path = tiny(monkeypatch, tmp_path, {"shape": "table", "time": [0.0, 1e-6, 2.5e-6, 4e-6, 5e-6, 8e-6],
                                        "pressure": [0.0, 0.3e9, 0.5e9, 0.3e9, 0.0, 0.0]})
    out = tmp_path / "wp"
    code = main(["work-precision", "--scene", str(path), "--quick", "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 0, err
    prov, rows = rep.read_csv(out / "work_precision.csv")
    assert {r["scene"] for r in rows} == {"scene"} and prov["source"]["sha256"]
    by = {}
    for r in rows:
        by.setdefault(r["model"], []).append({k: float(v) if v and k in ("error", "value", "elements_powder")
                                              else v for k, v in r.items()})
    assert set(by) == {"lumped", "fem-explicit", "fem-reference"}  # no stiff series (the default scene's)
    converged(by["fem-explicit"], by["lumped"])
    code = main(["work-precision", "--scene", str(path), "--scenes", "long", "--out", str(tmp_path / "x")])
    assert code == 2 and "--scene" in capsys.readouterr().err


def test_a_damped_train(tmp_path, monkeypatch):
    from comparisons.work_precision import study
    from fem.settings import load_scene

    path = tiny(monkeypatch, tmp_path, {"amplitude": 0.5e9, "period": 5e-6, "decrement": 0.3})
    out, stiff = study.work_precision(load_scene(path), [study.OWN], quick=True)
    assert not stiff and out[study.OWN]["scene"].pulse.decrement == 0.3
    converged(out[study.OWN]["explicit"], out[study.OWN]["lumped"])


def test_reference_beyond_the_plotted_runs_and_convergence_with_the_end_rule_tightened():
    """The short pulse (T = 5 us, one pulse), explicit on 8, 16, 32 powder elements (plotted), the
    end rule tightened with the mesh (rest_tol 1e-4 / 4 per halving); the reference is the
    Richardson extrapolation of the finest plotted and two finer meshes that are not plotted (64,
    128): no plotted run is its own reference, and the errors against it fall at about the second
    order of the P1 elements (measured 2.1, 2.3)."""
    from comparisons.crosscheck.study import DEFAULT_SCENE
    from comparisons.work_precision import study
    from fem.settings import load_scene
    from lumped.scene import with_overrides

    scene = with_overrides(load_scene(DEFAULT_SCENE), study.SCENES["short"])
    plotted = study.fem_series(scene, (8, 16, 32))
    refs = study.reference_runs(scene, (8, 16, 32))
    assert [r["elements_powder"] for r in refs] == [64, 128]
    assert [r["rest_tol"] for r in plotted + refs] == pytest.approx([1e-4 / 4 ** k for k in range(5)])
    ref, err, which = study.fem_reference(plotted[-1], refs)
    assert "not plotted" in which and "richardson" in which
    assert all(r["rho_end"] != ref for r in plotted + refs)
    errors = [abs(r["rho_end"] - ref) / ref for r in plotted]
    assert err / ref < 0.2 * errors[-1]  # the reference is well below the finest plotted run's error
    orders = [math.log2(a / b) for a, b in pairwise(errors)]
    assert all(1.5 < p < 3.0 for p in orders), (errors, orders)
