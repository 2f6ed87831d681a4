"""Throughput of the sweep runner: cases per second against the lumped kernel alone, and the
speed-up of 2 local worker processes over 1.

    python benchmarks/bench_sweep.py [--repeat 3] [--fe-cases 8] [--fe-elements 100] [--skip-fe]

- lumped: the (powder, T, p_m) map of scenes/sweeps/fig1_period_amplitude.toml (504 cases of
  ~0.1-1 ms each), run by the sweep runner with 1 and 2 workers into fresh stores (wall time from
  the call to the last commit: pool start, claims, IPC, store included), against, in this process
  on the same cases, (a) the kernel alone (one ``Prepared`` per powder, ``Prepared.run`` per case)
  and (b) what a worker does per case (scene validation, ``Prepared.summary(...)`` with
  the ``Prepared`` shared as in the runner's chunks, the JSON of the results);
- reference: 40 cases of a synthetic CPU-bound model (~50 ms of pure Python each), no physics:
  the ceiling this machine gives two workers at the moment of the run;
- fem: a small FE sweep (pulse amplitudes on a coarse mesh).

Prints the best (minimum) times and their ratios. The minimum is the least disturbed by other
load; the machine's 2 cores are shared, so expect noise.
"""
import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from comparisons.sweeps import registry, runner  # noqa: E402
from comparisons.sweeps.spec import load_spec, spec_from_dict  # noqa: E402
from comparisons.sweeps.store import Store  # noqa: E402


def busy_model(scene):
    """~50 ms of CPU, result depending on the scene (a stand-in for an expensive model)."""
    x, n = 0.0, 0
    t0 = time.process_time()
    while time.process_time() - t0 < 0.05:
        for i in range(2000):
            x += (i * scene.pulse.amplitude) % 7.0
        n += 1
    return {"x": x, "n": n}


def time_sweep(spec, model, workers, tmp):
    path = Path(tmp) / f"bench-{model.replace(':', '_')}-{workers}-{time.monotonic_ns()}.sqlite"
    with Store(path) as st:
        t0 = time.perf_counter()
        report = runner.run_sweep(spec, st, model, workers=workers, progress=False)
        wall = time.perf_counter() - t0
        busy = sum(r["runtime_s"] or 0.0 for r in st.rows(model))
    path.unlink()
    if report.failed:
        print(f"  note: {report.failed} of {report.ran} cases failed: {report.errors.most_common(1)}")
    return wall, busy


def kernel_alone(cases):
    """Seconds for the kernel alone on ``cases``: one Prepared per group, Prepared.run per case."""
    from lumped.solver import Prepared

    groups = {}
    for c in cases:
        groups.setdefault(registry.pulse_free_key(c.scene), []).append(c)
    t0 = time.perf_counter()
    for group in groups.values():
        prep = Prepared(group[0].scene)
        for c in group:
            prep.run(c.scene.pulse.load())
    return time.perf_counter() - t0


def worker_work(cases, chunk):
    """Seconds for a worker's work on ``cases`` in chunks of ``chunk`` (the runner's grouping), here."""
    chunks, key = [], None
    for c in cases:  # as the runner cuts them: within a group (here: a powder), at most `chunk`
        k = c.axes["powder.name"]
        if not chunks or k != key or len(chunks[-1]) >= chunk:
            chunks.append([])
        chunks[-1].append(c.raw)
        key = k
    t0 = time.perf_counter()
    for raws in chunks:
        registry.run_chunk(registry.MODELS["lumped"], raws)
    return time.perf_counter() - t0


def bench_lumped(spec, repeat, tmp):
    n = spec.n_cases
    print(f"lumped: {n} cases ({spec.shape}), model lumped")
    cases = list(spec.iter_cases(inner=runner.PULSE_AXES))
    registry.warmup(registry.MODELS["lumped"], cases[0].scene)
    kernel, work = [], []
    times = {1: [], 2: []}
    for _ in range(repeat):
        kernel.append(kernel_alone(cases))
        work.append(worker_work(cases, runner.chunk_size(n, 1, True)))
        for w in (1, 2):
            wall, _ = time_sweep(spec, "lumped", w, tmp)
            times[w].append(wall)
        print(f"  kernel alone {kernel[-1]:.3f} s, worker's work {work[-1]:.3f} s, "
              f"runner 1 worker {times[1][-1]:.3f} s, 2 workers {times[2][-1]:.3f} s")
    k, wk, t1, t2 = min(kernel), min(work), min(times[1]), min(times[2])
    print(f"  best, cases per second: kernel alone {n / k:,.0f}, worker's work in one process {n / wk:,.0f}, "
          f"runner with 1 worker {n / t1:,.0f}, with 2 workers {n / t2:,.0f}")
    print(f"  runner / kernel: {t1 / k:.1f}x (1 worker), {t2 / k:.1f}x (2 workers); worker's work / kernel "
          f"{wk / k:.1f}x; speed-up 2 workers over 1: {t1 / t2:.2f}x")
    return t1 / t2


def bench(name, spec, model, repeat, tmp):
    print(f"{name}: {spec.n_cases} cases, model {model}")
    times = {1: [], 2: []}
    busy = {1: [], 2: []}
    for _ in range(repeat):
        for w in (1, 2):
            wall, b = time_sweep(spec, model, w, tmp)
            times[w].append(wall)
            busy[w].append(b)
            print(f"  workers {w}: {wall:7.2f} s wall, {b:7.2f} s in the model")
    t1, t2 = min(times[1]), min(times[2])
    print(f"  best: 1 worker {t1:.2f} s, 2 workers {t2:.2f} s, speed-up {t1 / t2:.2f}x "
          f"(per case: {1e3 * t1 / spec.n_cases:.1f} ms and {1e3 * t2 / spec.n_cases:.1f} ms)")
    return t1 / t2


def fe_spec(n_cases, elements):
    return spec_from_dict({
        "base": str(ROOT / "scenes" / "default.toml"),
        "scene": {"fem": {"elements_powder": elements, "elements_shell": max(2, elements // 10)},
                  "pulse": {"cycles": 1}},
        "axes": {"pulse.amplitude": {"linspace": [0.3, 0.9, n_cases], "unit": "GPa"}},
    }, path="<bench fe>")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--fe-cases", type=int, default=8)
    ap.add_argument("--fe-elements", type=int, default=100)
    ap.add_argument("--skip-fe", action="store_true")
    args = ap.parse_args(argv)
    print(f"{os.cpu_count()} CPUs; load average {os.getloadavg()[0]:.2f} (other users' work counts too)")
    ratios = {}
    with tempfile.TemporaryDirectory() as tmp:
        ratios["lumped"] = bench_lumped(load_spec(ROOT / "scenes" / "sweeps" / "fig1_period_amplitude.toml"),
                                        args.repeat, tmp)
        ref = spec_from_dict({"base": str(ROOT / "scenes" / "default.toml"),
                              "axes": {"pulse.amplitude": {"linspace": [0.1, 4.0, 40], "unit": "GPa"}}},
                             path="<bench reference>")
        ratios["reference"] = bench("reference (synthetic CPU-bound)", ref, "bench_sweep:busy_model",
                                    args.repeat, tmp)
        if args.skip_fe:
            print("fem: skipped (--skip-fe)")
        else:
            ratios["fem"] = bench("fem", fe_spec(args.fe_cases, args.fe_elements), "fem",
                                  max(1, args.repeat - 1), tmp)
        print(f"load average after: {os.getloadavg()[0]:.2f}")
    print("speed-up t(1 worker) / t(2 workers): "
          + ", ".join(f"{k} {v:.2f}x" for k, v in ratios.items()))


if __name__ == "__main__":
    main()
