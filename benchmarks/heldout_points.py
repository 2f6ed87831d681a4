"""The atlas's point model at the held-out scenes off its grid (issue 28): the seeded sample of
:func:`comparisons.atlas.heldout.sample`, each scene run as an atlas point
(:func:`comparisons.atlas.study.point_model`: the split by cause on the atlas's two meshes, explicit),
so that the interpolation between the grid's points is measured like with like; the parts go to
``--csv`` (default benchmarks/data/heldout_points.csv), which ``benchmarks/bench_surrogate.py``
reads as its third test.

The cost is estimated first from the atlas's own (``comparisons.atlas.study.check_cost``: the
element-steps of the ladders, the stiff search not counted) and the run refused above
``--max-element-steps``.

With ``--decrement`` each scene also draws its train's decrement (uniformly in [0, 1] off the
grid (0, 0.3, 0.6, 0.9, 1): a damped train; below the atlas's lowest decrement, 0.3 less its margin,
the validity says the scene lies outside its range; :func:`comparisons.atlas.heldout.sample`,
its own random stream: the same periods and panel values as without), into
benchmarks/data/heldout_damped.csv: what the validity of a damped train would be measured on.

Run: nice python benchmarks/heldout_points.py [--n 120] [--seed 28] [--decrement]
"""
import argparse
import csv
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from comparisons.atlas import heldout  # noqa: E402
from comparisons.atlas import study as at  # noqa: E402
from fem.settings import scene_from_dict  # noqa: E402
from lumped.validity import CAUSES, load  # noqa: E402

COLUMNS = ("index", "powder", "panel", "T", "r_m_R0", "R_c0_R0", "fraction", "decrement", "p_m", "status",
           "error",
           *(f"rel_diff_{c}" for c in CAUSES), *(f"rel_diff_{c}_err" for c in CAUSES), "rel_diff",
           "fem_ended_by", "fem_runs", "fem_steps", "cpu_s")


def scenes(n, seed, decrement=False):
    star = load().criterion["p_m0_star"]
    out = []
    for h in heldout.sample(n, seed, decrement=decrement):
        raw = heldout.raw_scene(h, star, fem={"elements_powder": at.elements_powder(h.r_m_R0),
                                              "integrator": "explicit"})
        out.append((h, raw, scene_from_dict(raw, source="held-out")))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=120)
    ap.add_argument("--seed", type=int, default=28)
    ap.add_argument("--decrement", action="store_true",
                    help="the damped trains: each scene also draws its train's decrement (heldout.sample's "
                         "own stream); default --csv benchmarks/data/heldout_damped.csv")
    ap.add_argument("--csv", default=None, help="default benchmarks/data/heldout_points.csv")
    ap.add_argument("--max-element-steps", type=float, default=at.MAX_ELEMENT_STEPS)
    ap.add_argument("--estimate-only", action="store_true")
    args = ap.parse_args(argv)
    if args.csv is None:
        args.csv = str(ROOT / "benchmarks" / "data" / ("heldout_damped.csv" if args.decrement else
                                                       "heldout_points.csv"))
    todo = scenes(args.n, args.seed, args.decrement)
    from comparisons.sweeps.spec import Case

    cases = [Case(k, {"fem.elements_powder": raw["fem"]["elements_powder"],
                      "pulse.period": raw["pulse"]["period"],
                      "geometry.shell_radius": raw["geometry"]["shell_radius"]}, str(k), raw, s, None)
             for k, (_, raw, s) in enumerate(todo)]
    est = at.check_cost(cases, args.max_element_steps)
    print(f"{len(todo)} held-out scenes: the ladders estimated at {est:.3g} element-steps (the 2026-12 "
          "atlas's 720 points: 1.22e10)")
    if args.estimate_only:
        return 0
    rows = []
    for k, (h, raw, s) in enumerate(todo):
        c0 = time.process_time()
        row = {"index": h.index, "powder": h.powder, "panel": h.panel, "T": h.T, "r_m_R0": h.r_m_R0,
               "R_c0_R0": h.R_c0_R0, "fraction": h.fraction, "p_m": raw["pulse"]["amplitude"],
               "decrement": "" if h.decrement is None else h.decrement}
        try:
            out = at.point_model(s)
            row.update(status="ok", error="", **{x: out[x] for x in COLUMNS if x in out})
        except Exception as err:  # noqa: BLE001 - a failed point is recorded, as the sweep runner does
            row.update(status="failed", error=f"{type(err).__name__}: {err}")
        row["cpu_s"] = time.process_time() - c0
        rows.append(row)
        print(f"{k + 1}/{len(todo)} {h.powder}, {h.panel}, T = {h.T * 1e6:.4g} us: {row['status']}"
              + (f", uniformity {100 * row['rel_diff_uniformity']:+.2f} %, total "
                 f"{100 * row['rel_diff']:+.2f} %" if row["status"] == "ok" else f" ({row['error'][:120]})")
              + f", {row['cpu_s']:.1f} s",
              flush=True)
    with open(args.csv, "w", newline="") as f:
        w = csv.DictWriter(f, COLUMNS)
        w.writeheader()
        w.writerows(rows)
    print(f"written: {args.csv}; {sum(r['status'] == 'ok' for r in rows)} of {len(rows)} ok, "
          f"{sum(r['cpu_s'] for r in rows) / 60:.1f} CPU min")
    return 0


if __name__ == "__main__":
    sys.exit(main())
