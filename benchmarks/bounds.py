"""The validity's bound per cause (``bound_by_cause``, :mod:`lumped.envelope`) on points it never
saw: the atlas's held-out quarter (the envelope of the other three quarters) and the 120 seeded
scenes off its grid (``benchmarks/data/heldout_points.csv``, their FE-lumped parts measured by
``benchmarks/heldout_points.py``; the shipped envelope, as a user reads it). Per cause: the groups
and directions, the shares above their bound, without one, certified within 1 %, the 1 %
classification (misclassified, trusted wrongly) beside the logistic criterion's, and each level's
widest corner in the groups' values. Draws the measured parts against their bounds
(``--figure``, default ``docs/figures/atlas/bounds_unseen.png``). Reads shipped data only.

Run: python benchmarks/bounds.py [--figure PATH]
"""
import argparse
import csv
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from comparisons.atlas.criterion import THRESHOLD  # noqa: E402
from comparisons.atlas.plots import held_out_bounds, plot_bounds  # noqa: E402
from comparisons.atlas.study import row_scene  # noqa: E402
from lumped.groups import VANISHING  # noqa: E402
from lumped.validity import CAUSES, load, validity  # noqa: E402

HELD_OUT = ROOT / "benchmarks" / "data" / "heldout_points.csv"
FIGURE = ROOT / "docs" / "figures" / "atlas" / "bounds_unseen.png"


def off_grid(path=HELD_OUT):
    """Per cause ``(bound, measured)`` at the scenes off the grid in the atlas's domain (nan: no
    bound), and how many of them were in the domain."""
    with open(path, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["status"] == "ok"]
    b, m = {c: [] for c in CAUSES}, {c: [] for c in CAUSES}
    for r in rows:
        s = row_scene(r)
        v = validity(s)
        if not v.in_domain:
            continue
        for c in CAUSES:
            x = v.bound_by_cause[c]
            b[c].append(np.nan if x is None else x)
            m[c].append(abs(float(r[f"rel_diff_{c}"])))
    return {c: (np.array(b[c]), np.array(m[c])) for c in CAUSES}, len(b[CAUSES[0]])


def shares(bound, measured):
    """``(above, unbounded, certified, misclassified, false trust)``: the shares above the bound
    (of the bounded), without one, bounded within 1 %; the 1 % classification by the bound against
    the measured part (share misclassified, count trusted wrongly)."""
    has = ~np.isnan(bound)
    said, truth = bound <= THRESHOLD, measured <= THRESHOLD
    return (float(np.mean(measured[has] > bound[has])), float(np.mean(~has)), float(np.mean(said)),
            float(np.mean(said != truth)), int(np.sum(said & ~truth)))


def group_value(g, x):
    """A group's value from its coordinate (:func:`lumped.groups.features`)."""
    v = 10.0 ** x
    return v - 1.0 if g in VANISHING else v


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--figure", default=str(FIGURE), help="where the plot goes (default %(default)s)")
    args = ap.parse_args(argv)
    atlas = load()
    crit = atlas.criterion
    from lumped.atlas_data import read

    rows = read(ROOT / "lumped" / "data").rows
    quarter = held_out_bounds(rows, crit)
    unseen, n = off_grid()
    print(f"{'cause':13s} {'groups (direction in which the cause weakens)':62s} set        above  unbounded  "
          f"certified  misclassified (logistic)  trusted wrongly")
    for c in CAUSES:
        e = crit["envelopes"][c]
        gs = ", ".join(f"{g} {'up' if d > 0 else 'down'}"
                       for g, d in zip(e["groups"], e["directions"], strict=True))
        for k, (label, data) in enumerate((("held-out", quarter), (f"off ({n})", unseen))):
            above, unb, cert, mis, wrong = shares(*data[c])
            logistic = crit["causes"][c]["misclassified_test"] if k == 0 else None
            lg = f"({100 * logistic:.1f} %)" if logistic is not None else ""
            print(f"{c if k == 0 else '':13s} {gs if k == 0 else '':62s} {label:10s} {100 * above:5.1f} %  "
                  f"{100 * unb:5.1f} %    {100 * cert:5.1f} %    {100 * mis:5.1f} % {lg:10s}     {wrong}")
    print("\nthe widest corner within each level (every group at least as favourable; the atlas's "
          "points in it):")
    for c in CAUSES:
        e = crit["envelopes"][c]
        for level, corner in e["corners"].items():
            if corner is None:
                print(f"  {c}: none within {100 * float(level):g} %")
                continue
            where = ", ".join(f"{g} {'>=' if d > 0 else '<='} {group_value(g, x):.3g}"
                              for g, d, x in zip(e["groups"], e["directions"], corner["at"], strict=True))
            print(f"  {c} within {100 * float(level):g} % where {where} ({corner['points']} points)")
    name = Path(args.figure)
    plot_bounds(quarter, crit, name.parent, unseen=unseen, name=name.name)
    print(f"written: {name}")


if __name__ == "__main__":
    main()
