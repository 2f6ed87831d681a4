"""Cost of the split by cause and of the lumped model's validity, in the same process:

1. the cross-check of the default scene with the split (train, one pulse, stiff limit) against the
   train alone (the cross-check without the split): FE runs, steps, run time and their ratio;
2. ``lumped.solver.solve`` with its ``validity`` against the same run without it (the best of
   repeated timings): the overhead in per cent;
3. the validity atlas's cost, estimated from a sample of its points (point model run, CPU time per
   point) and scaled to the whole grid: points, FE runs, minutes on 2 cores.

Wall times on a shared machine are noisy: the CPU times (``time.process_time``) and the step counts
are the measure; say so where you quote them. Run: python benchmarks/bench_causes.py [--sample N]
"""
import argparse
import random
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from comparisons.atlas import study as atlas  # noqa: E402
from comparisons.crosscheck import causes, warm_lumped  # noqa: E402
from fem.settings import load_scene, scene_from_dict  # noqa: E402
from lumped.solver import Prepared  # noqa: E402
from lumped.validity import load, validity  # noqa: E402

DEFAULT = ROOT / "scenes" / "default.toml"


def split_cost():
    scene = load_scene(DEFAULT)
    warm_lumped(scene)
    causes.split(scene, levels=2, finest=16)  # warm the FE kernels
    t0, c0 = time.perf_counter(), time.process_time()
    sp = causes.split(scene, levels=3)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    runs = [sp.train, sp.one, sp.stiff]
    fe_s = {lad.label: sum(r["runtime_s"] for r in lad.rows) for lad in runs}
    steps = {lad.label: sum(r["steps"] for r in lad.rows) for lad in runs}
    n = {lad.label: len(lad.rows) for lad in runs}
    n["stiff limit search"] = sp.stiff_limit.search_runs - 1
    print("1. cross-check of the default scene, 3 levels (the scene's mesh the finest)")
    for k in fe_s:
        print(f"   {k:12s}: {n[k]} FE runs, {steps[k]:8d} steps, {fe_s[k]:6.2f} s")
    print(f"   stiff-limit search: {n['stiff limit search']} more run(s) on the coarsest mesh "
          f"(scale {sp.stiff_limit.scale:g} against {sp.stiff_limit.compared[1]:g})")
    total_steps = sum(r["steps"] for lad in runs for r in lad.rows)
    ratio = sum(fe_s.values()) / fe_s["train"]
    print(f"   the split: {sum(n.values())} FE runs, {total_steps} steps "
          f"(x{total_steps / steps['train']:.2f} the train's), {wall:.2f} s wall, {cpu:.2f} s CPU "
          f"(x{ratio:.2f} the train's FE time, {fe_s['train']:.2f} s)")
    parts = sp.parts()
    print("   parts: " + ", ".join(f"{c} {100 * v:+.3f} % +- {100 * e:.3f} %" for c, (v, e) in parts.items())
          + f"; dominant: {sp.dominant_cause}")


def validity_cost(repeats=200):
    scene = load_scene(DEFAULT)
    prep = Prepared(scene)
    load()  # the atlas is read once per process
    p_m, T = scene.pulse.amplitude, scene.pulse.period

    def best(f):
        out = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            f()
            out.append(time.perf_counter() - t0)
        return min(out)

    assert prep.result(prep.at(p_m, T)).validity.in_domain  # warm: the atlas read, the kernels loaded
    t_result = best(lambda: prep.result(prep.at(p_m, T)))  # validity not read: only its recipe is made
    t_read = best(lambda: prep.result(prep.at(p_m, T)).validity)
    t_recipe = best(lambda: prep.validity(prep.at(p_m, T), "rest"))
    t_val = best(lambda: validity(scene, p_m, T))
    print("2. lumped.solver.solve with validity (default scene: 19 steps; best of", repeats, "timings)")
    print(f"   a result {1e3 * t_result:.3f} ms, of which the validity's recipe {1e3 * t_recipe:.4f} ms "
          f"({100 * t_recipe / (t_result - t_recipe):.2f} %: what a run that does not read it pays); reading "
          f"r.validity {1e3 * (t_read - t_result):.3f} ms more (validity alone {1e3 * t_val:.3f} ms, "
          f"{100 * t_val / (t_result - t_recipe):.0f} % of this 19-step run)")
    print(f"   validity: {validity(scene).to_dict()}")


def atlas_cost(sample):
    amps = {"AM": atlas.threshold_minimum("AM")[1], "alpha-AM": atlas.threshold_minimum("alpha-AM")[1]}
    pts = atlas.points(("AM", "alpha-AM"))
    random.seed(1)
    picks = random.sample(pts, min(sample, len(pts)))
    cpu, runs = 0.0, 0
    for p, T, x, rc, f, _ in picks:
        s = scene_from_dict(atlas.raw_scene(p, T * 1e-6, x, rc, f * amps[p]))
        c0 = time.process_time()
        out = atlas.point_model(s)
        cpu += time.process_time() - c0
        runs += out["fem_runs"]
    per = cpu / len(picks)
    print(f"3. the atlas: {len(pts)} points; a sample of {len(picks)}: {runs / len(picks):.1f} FE runs and "
          f"{per:.2f} s CPU per point ({cpu / runs:.3f} s per FE run)")
    print(f"   estimate: {len(pts)} points x {runs / len(picks):.1f} runs x {cpu / runs:.3f} s = "
          f"{len(pts) * per / 60:.1f} CPU min, {len(pts) * per / 120:.1f} min on 2 cores")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sample", type=int, default=24, help="atlas points sampled for its estimate")
    ap.add_argument("--skip", default="", help="parts to skip, e.g. 1,3")
    args = ap.parse_args(argv)
    skip = set(args.skip.split(","))
    if "1" not in skip:
        split_cost()
    if "2" not in skip:
        validity_cost()
    if "3" not in skip:
        atlas_cost(args.sample)


if __name__ == "__main__":
    main()
