"""Does ``comparisons crosscheck`` run every in-domain scene with its defaults (issue 28)? The held-out
scenes of :func:`comparisons.atlas.heldout.sample` (inside the atlas's domain, off its grid), as the
cross-check plans them (nothing runs: the FE's estimates, :mod:`fem.cost`): the train's and the one
pulse's ladders at the scene's own mesh, three levels, and the stiff limit's ladder at every elastic
scale the search may try. Counted: the scenes whose needed ladders the former step limit (2e7 steps
to the time cap) refuses, and those the cross-check's limits (:func:`comparisons.crosscheck.runs.limits`:
the work to the expected end) refuse, with the largest work met.

Run: nice python benchmarks/crosscheck_limits.py [--n 120]
"""
import argparse
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from comparisons.atlas import heldout  # noqa: E402
from comparisons.crosscheck import causes, runs  # noqa: E402
from fem.cost import MAX_STEPS as FEM_MAX_STEPS  # noqa: E402
from fem.settings import scene_from_dict  # noqa: E402
from lumped.scene import with_overrides  # noqa: E402
from lumped.validity import load  # noqa: E402


def plans(scene, levels=3):
    """``(plans the split needs at least: the train, the one pulse, the stiff ladder at the first
    scale; {scale: the stiff ladder's plans at each further scale})``, unlimited."""
    finest = runs.ladder_finest(scene, levels)[0]
    lum, scene, _, _ = runs.lumped_train(scene)
    need = list(runs.plans_of(scene, levels, lum, finest, max_steps=math.inf, max_work=math.inf))
    one = runs.one_pulse(scene)
    lum1 = runs.lumped(one)
    one_plans = list(runs.plans_of(one, levels, lum1, finest, max_steps=math.inf, max_work=math.inf))
    need += one_plans
    top = one_plans[-1]
    stiff = {}
    for s in causes.STIFF_SCALES:
        st = with_overrides(top.scene, {"fem.elastic_scale": s, "fem.integrator": top.integrator})
        stiff[s] = runs.plans_of(st, levels, lum1, max_steps=math.inf, max_work=math.inf)
    first = causes.STIFF_SCALES[0]
    return need + list(stiff.pop(first)), stiff


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=120)
    args = ap.parse_args(argv)
    star = load().criterion["p_m0_star"]
    _, max_work = runs.limits()
    counts = {"old refused": 0, "old cut": 0, "new refused": 0, "new cut": 0}
    worst = (0.0, None)
    t0 = time.process_time()
    for h in heldout.sample(args.n):
        try:
            need, stiff = plans(scene_from_dict(heldout.raw_scene(h, star)))
        except runs.TrainRefused:
            print(f"  {h}: the FE refuses the endless train (the split compares a finite one)")
            continue
        counts["old refused"] += max(p.estimate.steps for p in need) > FEM_MAX_STEPS
        counts["new refused"] += max(p.estimate.work for p in need) > max_work
        counts["old cut"] += any(p.estimate.steps > FEM_MAX_STEPS for ps in stiff.values() for p in ps)
        counts["new cut"] += any(p.estimate.work > max_work for ps in stiff.values() for p in ps)
        worst = max(worst, (max(p.estimate.work for p in need), h), key=lambda w: w[0])
    print(f"{args.n} held-out scenes planned as the cross-check plans them (3 levels, the scene's own mesh; "
          f"{time.process_time() - t0:.0f} s CPU):")
    print(f"  a run the split needs (train, one pulse, the stiff ladder at scale {causes.STIFF_SCALES[0]:g}) "
          f"above {FEM_MAX_STEPS:.3g} steps to the cap (the former limit, a refusal): "
          f"{counts['old refused']}; "
          f"above --max-work {max_work:.3g} (now): {counts['new refused']}")
    print(f"  a stiffer scale's ladder beyond the limit (the search may stop there; before, it ended the "
          f"cross-check): former {counts['old cut']}, now {counts['new cut']}")
    print(f"  the largest work of a needed run: {worst[0]:.3g} element-steps ({worst[1]})")


if __name__ == "__main__":
    main()
