"""``python -m comparisons claims --quick``: every claim gets a verdict for every model, each
verdict's evidence is in the CSV, each FE point comes from two meshes and the report states the
mesh change measured; a second run takes the FE points from the store."""
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from comparisons.claims.catalog import IDS, MODELS
from comparisons.claims.report import percent
from comparisons.claims.runs import THRESHOLD_RTOL
from comparisons.claims.verdict import VERDICTS
from comparisons.report import read_csv

ROOT = Path(__file__).resolve().parents[2]


def claims(*args):
    return subprocess.run([sys.executable, "-m", "comparisons", "claims", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=1200)


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("claims")
    p = claims("--quick", "--json", "--out", str(out), "--workers", "2")
    assert p.returncode == 0, p.stderr
    return out, json.loads(p.stdout)


def test_every_claim_has_a_verdict_for_every_model(quick):
    _, items = quick
    assert [i["id"] for i in items] == list(IDS)
    for item in items:
        for m in ("lumped", "fem", "fem_one_pulse", *MODELS):
            assert item[m] in VERDICTS, (item["id"], m)
            assert item["evidence"][m]["parts"], (item["id"], m)


def test_the_csv_holds_each_verdicts_evidence(quick):
    out, items = quick
    prov, rows = read_csv(out / "claims.csv")
    assert prov["what"] == "claims"
    for item in items:
        for m in MODELS:
            mine = {r["item"]: r for r in rows if r["claim"] == item["id"] and r["model"] == m}
            assert {r["verdict"] for r in mine.values()} == {item[m]}
            ev = item["evidence"][m]
            for k, v in ev.items():
                if k in ("holds_for", "tolerance", "parts"):
                    continue
                assert k in mine, (item["id"], m, k)
                if isinstance(v, float):
                    assert float(mine[k]["value"]) == pytest.approx(v, rel=1e-12)
            for p in ev["parts"]:
                assert mine[f"part: {p['label']}"]["note"] == p["why"]


def test_each_fe_point_from_two_meshes_and_the_report_states_the_change(quick):
    out, _ = quick
    _, rows = read_csv(out / "points.csv")
    fem = [r for r in rows if r["model"] == "fem" and r["y"] and math.isfinite(float(r["y"]))]
    assert fem
    for r in fem:
        coarse, fine = json.loads(r["elements"])
        assert fine == 2 * coarse
        search = float(r["y"]) * THRESHOLD_RTOL if r["quantity"] == "p_m0" else 0.0  # the bisection's
        assert float(r["err"]) == pytest.approx(abs(float(r["y"]) - float(r["y_cruder"])) + search, rel=1e-9)
    rel = np.array([float(r["err"]) / float(r["y"]) for r in fem])
    report = (out / "report.md").read_text()
    assert f"median {percent(float(np.median(rel)))}, largest {percent(float(rel.max()))}" in report
    for n in (1, 3, 4, 5, 6):
        assert (out / f"claims_fig{n}.png").stat().st_size > 10_000


def test_a_second_run_takes_the_fe_from_the_store(quick):
    out, items = quick
    p = claims("--quick", "--json", "--out", str(out), "--workers", "2")
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout) == items
    assert "ran 0 sweep cases" in (out / "report.md").read_text()


@pytest.mark.parametrize("args, msg", [(("--elements", "2"), "--elements"),
                                       (("--workers", "0"), "--workers")])
def test_bad_options_are_refused(tmp_path, args, msg):
    p = claims("--quick", "--out", str(tmp_path), *args)
    assert p.returncode == 2 and p.stderr.startswith("error:") and msg in p.stderr


def test_a_damped_train_in_place_of_the_endless_one(tmp_path, capsys):
    """``--decrement D``: every curve's scene under the damped train (its one pulse its first hump);
    1 leaves the paper's endless train; outside ``(0, 1]`` refused, naming the option."""
    from comparisons.claims.cases import paper_curves
    from comparisons.cli import main

    endless, damped = paper_curves("quick"), paper_curves("quick", 0.5)
    assert [c.values for c in endless] == [c.values for c in damped]
    assert all("decrement" not in c.raw["pulse"] for c in endless)
    for a, b in zip(endless, damped, strict=True):
        assert b.raw["pulse"] == {**a.raw["pulse"], "decrement": 0.5}
        assert b.raw["geometry"] == a.raw["geometry"]
    for bad in ("0", "1.5"):
        with pytest.raises(SystemExit) as e:
            main(["claims", "--quick", "--out", str(tmp_path / "c"), "--decrement", bad])
        assert e.value.code == 2 and "--decrement" in capsys.readouterr().err
    assert not (tmp_path / "c").exists()


def test_the_face_refuses_bad_input_before_it_runs():
    from base.errors import InputError
    from comparisons.claims import claims
    from comparisons.claims.study import DECREMENT
    from lumped.sections import DECREMENT_MIN

    assert DECREMENT.lo == DECREMENT_MIN  # the one range of pulse.decrement, written twice for a light start
    for kwargs, msg in (({"grid": "medium"}, "grid 'medium'"), ({"decrement": 0.0}, "decrement"),
                        ({"decrement": 1.5}, "decrement"), ({"elements": 2}, "elements")):
        with pytest.raises(InputError, match=msg):
            claims(**kwargs)
