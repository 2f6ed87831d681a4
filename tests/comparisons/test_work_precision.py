"""``python -m comparisons work-precision --quick``: orders, references, the cheapest runs, the crossover."""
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
    # both FE integrators converge under refinement: errors fall level by level, at a positive order
    for m in ("fem-explicit", "fem-implicit"):
        errs = [float(r["error"]) for r in by[m]]
        assert all(b < a for a, b in pairwise(errs)), (m, errs)
        assert all(float(r["order"]) > 0.5 for r in by[m][1:]), m
    # its reference is the Richardson extrapolation of the three levels, with that correction as its error
    from fem.refine import richardson

    fem_rows = by["fem-explicit"] + by["fem-implicit"]
    refs = {float(r["reference"]) for r in fem_rows}
    assert len(refs) == 1  # one reference for both integrators of a scene
    ref = refs.pop()
    # the reference is the extrapolation (of the integrators' series of three or more levels) whose
    # estimated error is the smallest, and its relative error is that correction
    exs = [richardson([float(r["rho_end"]) for r in by[k]]) for k in ("fem-explicit", "fem-implicit")
           if len(by[k]) >= 3]
    best = min(exs, key=lambda e: e.error)
    assert ref == pytest.approx(best.value, rel=1e-12)
    assert float(fem_rows[0]["reference_err"]) == pytest.approx(best.error / best.value, rel=1e-9)
    for r in fem_rows:
        assert float(r["error"]) == pytest.approx(abs(float(r["rho_end"]) - ref) / ref, rel=1e-9)
    # the lumped solver converges with its tolerance: 1e-12 is far more accurate than 1e-4
    lum = {float(r["value"]): float(r["error"]) for r in by["lumped"]}
    assert lum[1e-12] < 1e-9 < lum[1e-4]
    # the stiff limit (elastic_scale 10, 100), each against its own reference: elasticity's effect on
    # the unloaded rho_end is small (docs/fem.md: it must vanish in the stiff limit), well below 0.1 %
    for m in ("fem-explicit-stiff10", "fem-explicit-stiff100"):
        stiff_ref = float(by[m][0]["reference"])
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
