"""How FE runs end and what they cost, against a baseline commit: run
``python benchmarks/bench_ends.py [--baseline COMMIT] [--cases NAME,...] [--json FILE]``.

The cases are the ones the end rule, the rest window and the automatic integrator were made for
(the implicit default scene, a fine mesh, thin layers and thick shells under one pulse and the
endless train, the stiff and extreme cases of ``comparisons stability``), each with the default
settings. Each case runs twice from this one process, each time in a fresh child process: once
with the code of ``--baseline`` (a clean ``git archive`` of that commit, extracted once into the
temporary directory as ``pulsecompact-baseline-<commit>/``, with its own numba cache) and once
with this checkout. Printed per
case: how each ended, ``t_end``, steps, wall seconds, ``rho_end``, the energy residual, and the
ratios after/before of steps and seconds (step counts are the machine-independent measure; the
seconds of a shared machine are noisy). A run the baseline refused is shown as such.
``--refine LEVELS``: instead, the one-pulse thin layers and thick shells under refinement
(:func:`fem.refine.refinement_study`, this checkout): is their answer converged?
"""
import argparse
import json
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: main as this work found it (before the run plan, the recompaction rule and the cost-based auto rule)
BASELINE = "66e3dff"

#: (name, scene overrides over scenes/default.toml), AM
CASES = (
    ("default", {}),
    ("default, implicit", {"fem.integrator": "implicit"}),
    ("3000 elements", {"fem.elements_powder": 3000}),
    ("r_m/R0=0.99", {"geometry.rod_radius": 9.9e-3}),
    ("r_m/R0=0.99, 1 pulse", {"geometry.rod_radius": 9.9e-3, "pulse.cycles": 1}),
    ("r_m/R0=0.999", {"geometry.rod_radius": 9.99e-3}),
    ("r_m/R0=0.999, 1 pulse", {"geometry.rod_radius": 9.99e-3, "pulse.cycles": 1}),
    ("R_c0/R0=30", {"geometry.shell_radius": 0.3}),
    ("R_c0/R0=30, 1 pulse", {"geometry.shell_radius": 0.3, "pulse.cycles": 1}),
    ("R_c0/R0=100", {"geometry.shell_radius": 1.0}),
    ("R_c0/R0=100, 1 pulse", {"geometry.shell_radius": 1.0, "pulse.cycles": 1}),
    ("T=0.5us", {"pulse.period": 0.5e-6}),
    ("T=500us", {"pulse.period": 500e-6}),
    ("T=10ms", {"pulse.period": 10e-3}),
    ("p_m=10GPa", {"pulse.amplitude": 10e9}),
    ("step 1GPa", {"pulse.shape": "step", "pulse.amplitude": 2e9}),
    ("theta0=1e-3", {"powder.theta0": 1e-3}),
    ("no rod, no shell", {"geometry.rod_radius": 0.0, "geometry.shell_radius": 10e-3}),
    ("elastic_scale=10", {"fem.elastic_scale": 10.0}),
    ("elastic_scale=100", {"fem.elastic_scale": 100.0}),
)

#: What a child runs: one case with the code of its working directory (old or new scene loader).
CHILD = r"""
import json, sys, time
sys.path.insert(0, ".")
try:
    from fem.settings import load_scene
except ImportError:
    from lumped.scene import load_scene
import fem
over = json.loads(sys.argv[1])
from lumped.solver import solve
small = {"fem.elements_powder": 10, "fem.elements_shell": 2, "fem.t_max": 1e-6}
solve(load_scene("scenes/default.toml"))  # the compiled kernels loaded (or compiled) first
for integ in ("explicit", "implicit"):
    fem.run(load_scene("scenes/default.toml", {**small, "fem.integrator": integ}))
sc = load_scene("scenes/default.toml", {"fem.output_every": 10 ** 7, **over})
t0 = time.perf_counter()
try:
    try:
        r = fem.run(sc, max_steps=1e12, max_work=1e15)
    except TypeError:  # a baseline without the work limit
        r = fem.run(sc, max_steps=1e12)
except Exception as err:
    print(json.dumps({"refused": f"{type(err).__name__}: {err}"[:200]}))
    sys.exit(0)
w = time.perf_counter() - t0
out = {k: getattr(r, k) for k in ("ended_by", "t_end", "steps", "rho_end", "theta_min", "energy_residual",
                                  "integrator")}
out["s"] = w
out["recompaction_rate"] = getattr(r, "recompaction_rate", None)
print(json.dumps(out))
"""


def baseline_dir(commit):
    """A clean checkout of ``commit`` (``git archive``), extracted once."""
    full = subprocess.run(["git", "rev-parse", "--short", commit], cwd=ROOT, capture_output=True, text=True,
                          check=True).stdout.strip()
    d = Path(tempfile.gettempdir()) / f"pulsecompact-baseline-{full}"
    if not (d / "fem").is_dir():
        d.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile() as f:
            subprocess.run(["git", "archive", full], cwd=ROOT, stdout=f, check=True)
            f.seek(0)
            with tarfile.open(fileobj=f) as tar:
                tar.extractall(d, filter="data")
    return d


def run_case(cwd, over, timeout):
    try:
        p = subprocess.run([sys.executable, "-c", CHILD, json.dumps(over)], cwd=cwd, capture_output=True,
                           text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"refused": f"not finished within {timeout:g} s (this benchmark's limit)"}
    if p.returncode != 0:
        last = p.stderr.strip().splitlines()[-1][:200] if p.stderr.strip() else p.returncode
        return {"refused": f"failed: {last}"}
    return json.loads(p.stdout.strip().splitlines()[-1])


def cell(r):
    if "refused" in r:
        return f"{r['refused'][:60]}"
    return (f"{r['ended_by']:>12s} {r['t_end'] * 1e6:7.0f} {r['steps']:8d} {r['s']:7.1f} {r['rho_end']:8.1f} "
            f"{r['energy_residual']:+8.1e} {r['integrator'][:4]}")


#: one-pulse cases whose convergence under refinement ``--refine`` measures (this checkout only)
REFINE = ("r_m/R0=0.99, 1 pulse", "r_m/R0=0.999, 1 pulse", "R_c0/R0=30, 1 pulse", "R_c0/R0=100, 1 pulse")


def refine(levels):
    """``fem refine`` (the scene's mesh and ``levels - 1`` refinements by 2) on :data:`REFINE`."""
    sys.path.insert(0, str(ROOT))
    from fem.refine import refinement_study
    from fem.settings import load_scene

    cases = dict(CASES)
    for name in REFINE:
        sc = load_scene(ROOT / "scenes" / "default.toml", {"fem.output_every": 10 ** 7, **cases[name]})
        out = refinement_study(sc, levels=levels, max_work=1e15, max_steps=1e15)
        rows = out["levels"]
        cells = "; ".join(f"{r['elements_powder']}+{r['elements_shell']}: {r['rho_end']:.2f} {r['ended_by']} "
                          f"{r['steps']} steps {r['runtime_s']:.1f} s resid {r['energy_residual']:+.1e}"
                          for r in rows)
        change = rows[-1]["rho_end"] / rows[-2]["rho_end"] - 1 if len(rows) > 1 else float("nan")
        print(f"{name:22s} | {cells} | last refinement changes rho_end by {change:+.2e}", flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--baseline", default=BASELINE, help=f"the commit to compare with (default {BASELINE})")
    ap.add_argument("--cases", default=None, help="only these cases (names separated by commas)")
    ap.add_argument("--timeout", type=float, default=1800.0, help="seconds per run (default 1800)")
    ap.add_argument("--json", default=None, help="write the measurements to this file")
    ap.add_argument("--refine", type=int, default=0, metavar="LEVELS",
                    help="instead: one-pulse thin layers and thick shells under refinement (this checkout)")
    args = ap.parse_args()
    if args.refine:
        return refine(args.refine)
    names = [c.strip() for c in args.cases.split(",")] if args.cases else [c[0] for c in CASES]
    base = baseline_dir(args.baseline)
    hdr = f"{'ended by':>12s} {'t_end us':>7s} {'steps':>8s} {'s':>7s} {'rho_end':>8s} {'resid.':>8s} int."
    print(f"{'case':22s} | before ({args.baseline}): {hdr} | after: {hdr} | steps, s after/before")
    rows = []
    for name, over in CASES:
        if name not in names:
            continue
        before, after = run_case(base, over, args.timeout), run_case(ROOT, over, args.timeout)
        ratio = ""
        if "refused" not in before and "refused" not in after:
            ratio = f"{after['steps'] / before['steps']:.3g}, {after['s'] / before['s']:.3g}"
        print(f"{name:22s} | {cell(before)} | {cell(after)} | {ratio}", flush=True)
        rows.append({"case": name, "overrides": over, "before": before, "after": after})
    if args.json:
        Path(args.json).write_text(json.dumps({"baseline": args.baseline, "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
