"""A fast run's start-up: ``python -m lumped run scenes/default.toml`` as a whole process against
``python -c "import numpy, scipy.integrate"`` (the floor any run of the tool pays), both timed as
whole processes, interleaved (so that the machine's load falls on both alike), over ``--runs``
rounds after one untimed round of each (the file cache warm, numba's cache made if a run needs
it). Prints each command's median and the ratio run / import (issue 27: at most 1.2).

    python benchmarks/bench_startup.py [--runs 15] [--json]

Python's bytecode cache is on, as by default (an environment's ``PYTHONDONTWRITEBYTECODE=1``
is dropped for the children: with it every process compiles the project's ~40 modules again,
about 0.1 s, where numpy's and scipy's come compiled with their install); ``--no-bytecode``
keeps it.

``--compare DIR`` times the same run of another checkout (e.g. ``git archive main | tar -x -C
DIR``) in the same rounds: before and after in one sitting. ``--also`` adds more commands (e.g.
``"-m lumped run scenes/default.toml --json"``) to the rounds.
"""
import argparse
import json
import os
import shlex
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BASELINE = ["-c", "import numpy, scipy.integrate"]
RUN = ["-m", "lumped", "run", str(ROOT / "scenes" / "default.toml")]


def wall(args, env, cwd=ROOT):
    """Wall time (s) of ``python ARGS`` as a whole process (start to exit); a failure stops the bench."""
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, *args], cwd=cwd, env=env, stdout=subprocess.DEVNULL,
                       stderr=subprocess.PIPE, text=True)
    dt = time.perf_counter() - t0
    if p.returncode != 0:
        raise SystemExit(f"error: python {' '.join(args)} failed (exit {p.returncode}): {p.stderr.strip()}")
    return dt


def bench(commands, runs):
    """{name: [wall times]} of the commands (``name: (args, env, cwd)``), interleaved, after one
    untimed round."""
    for args, env, cwd in commands.values():
        wall(args, env, cwd)
    times = {name: [] for name in commands}
    for _ in range(runs):
        for name, (args, env, cwd) in commands.items():
            times[name].append(wall(args, env, cwd))
    return times


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=15, help="timed rounds (default 15)")
    ap.add_argument("--compare", metavar="DIR", help="another checkout whose lumped run is timed too")
    ap.add_argument("--also", action="append", default=[], metavar="ARGS",
                    help="more python command lines to time alongside (repeatable)")
    ap.add_argument("--no-bytecode", action="store_true",
                    help="keep PYTHONDONTWRITEBYTECODE from the environment (no .pyc of the project)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    if not args.no_bytecode:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
    commands = {"import numpy, scipy.integrate": (BASELINE, env, ROOT),
                "lumped run default": (RUN, env, ROOT)}
    if args.compare:
        other = Path(args.compare).resolve()
        env2 = dict(env, PYTHONPATH=str(other) + os.pathsep + os.environ.get("PYTHONPATH", ""))
        commands[f"lumped run default, {other.name}"] = (
            ["-m", "lumped", "run", str(other / "scenes" / "default.toml")], env2, other)
    for extra in args.also:
        commands[extra] = (shlex.split(extra), env, ROOT)
    times = bench(commands, args.runs)
    med = {k: statistics.median(v) for k, v in times.items()}
    base = med["import numpy, scipy.integrate"]
    out = {"runs": args.runs, "bytecode": not args.no_bytecode, "median_s": med,
           "ratio": {k: v / base for k, v in med.items()}, "load": os.getloadavg()[0]}
    if args.json:
        print(json.dumps(out))
        return
    print(f"{args.runs} interleaved rounds, load {out['load']:.2f} (1 min), bytecode cache "
          f"{'on' if out['bytecode'] else 'off'}")
    for k, v in med.items():
        lo, hi = min(times[k]), max(times[k])
        print(f"  {k:32s} median {v:.3f} s  (min {lo:.3f}, max {hi:.3f})  ratio {v / base:.2f}")
    ratio = med["lumped run default"] / base
    print(f"start-up ratio (lumped run / import numpy, scipy.integrate): {ratio:.2f} (target <= 1.2)")


if __name__ == "__main__":
    main()
