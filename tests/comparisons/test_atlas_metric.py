"""The interpolation's metric (``criterion.json``, ``metric``; :func:`comparisons.atlas.criterion.metric`):
the weights of the groups in the validity's distance, chosen on the atlas's training points by their
leave-one-out miss. The shipped weights are what the function makes of the shipped rows, and they
carry over to points the choice never saw: the atlas's held-out quarter is estimated better with
them than without (an atlas of the other three quarters). Shipped data only, no FE run."""
import numpy as np
import pytest

from comparisons.atlas import criterion
from comparisons.atlas.study import row_scene
from lumped.atlas_data import read
from lumped.validity import CAUSES, DATA, build, metric_weights, validity


@pytest.fixture(scope="module")
def shipped():
    return read(DATA)


def test_the_shipped_metric_is_the_one_the_training_points_choose(shipped):
    got = criterion.metric(shipped.rows, shipped.provenance, shipped.criterion)
    assert got["weights"] == shipped.criterion["metric"]["weights"]
    # the period's two groups and the shell's transit count most, the amplitude least (on the shipped
    # atlas: 2.8, 2.0, 2.8, 1, 0.35, 1)
    w = got["weights"]
    assert min(w["period_wave"], w["period_elastic"], w["shell_transit"]) > 1.0 > w["amplitude"]
    lo = got["loo_p90_train"]
    assert lo["weighted"] < 0.85 * lo["unweighted"]


def _held_out_misses(rows, prov, crit):
    """|estimate - measured| of the total at the held-out quarter, from an atlas of the other three."""
    atlas = build(prov, [r for r in rows if not criterion.held_out(r)], crit)
    out = []
    for r in rows:
        if criterion.held_out(r) and r["status"] == "ok":
            v = validity(row_scene(r), atlas=atlas)
            if v.in_domain:
                out.append(abs(v.expected_rel_error - sum(float(r[f"rel_diff_{c}"]) for c in CAUSES)))
    return np.array(out)


def test_the_metric_estimates_the_held_out_quarter_better(shipped):
    rows, prov, crit = shipped.rows, shipped.provenance, shipped.criterion
    plain = {k: v for k, v in crit.items() if k != "metric"}
    assert np.all(metric_weights(plain) == 1.0)
    weighted, unweighted = _held_out_misses(rows, prov, crit), _held_out_misses(rows, prov, plain)
    assert len(weighted) == len(unweighted) > 1900
    # measured: median 0.33 -> 0.26 %, 90th percentile 1.82 -> 1.64 %
    assert np.median(weighted) < 0.9 * np.median(unweighted)
    assert np.percentile(weighted, 90) < 0.95 * np.percentile(unweighted, 90)


def test_a_small_atlas_gets_no_metric(shipped):
    few = [r for r in shipped.rows if r["powder"] == "AM"][:8] + [
        r for r in shipped.rows if r["powder"] == "alpha-AM"][:8]
    assert criterion.metric(few, shipped.provenance, shipped.criterion) is None
