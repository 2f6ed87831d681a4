"""A sweep on a Dask cluster: rho_end against the pulse amplitude (the paper's Fig. 2), stored in
SQLite and read back.

Shows a ``distributed.LocalCluster`` of 2 worker processes started here (on a real cluster: its
scheduler's address, ``tcp://host:8786``), a sweep spec (a base scene and axes) written as TOML,
``comparisons.sweeps.run_sweep`` sending the cases to the scheduler, and
``comparisons.sweeps.store.Store`` holding one row per case (inputs, results, status); the same
sweep again finds every case stored and runs none. Explained in docs/sweeps.md ("Spec format",
"Execution", "The store"); the command line: ``python -m comparisons sweep SPEC --store FILE
--scheduler ADDRESS``.

    python examples/ex05_dask_sweep.py [OUT]   # writes OUT/sweep.toml, OUT/sweep.sqlite

``main(OUT)`` returns both runs' reports and the stored rows (the tests import it and assert on them).
"""
import sys
from pathlib import Path

from distributed import LocalCluster

from comparisons.sweeps import load_spec, run_sweep
from comparisons.sweeps.store import Store

SPEC = """\
description = "rho_end(p_m) of the default scene"
base = "{base}"
model = "lumped"

[axes]
"pulse.amplitude" = {{linspace = [0.2, 1.0, 9], unit = "GPa"}}
"""


def main(out):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "sweep.toml").write_text(SPEC.format(base=Path("scenes/default.toml").resolve()))
    spec = load_spec(out / "sweep.toml")
    # processes: the numba kernels release no GIL worth sharing; no dashboard (no port to collide)
    with (LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
          Store(out / "sweep.sqlite") as store):
        reports = []
        for attempt in ("first run", "again"):
            report = run_sweep(spec, store, "lumped", scheduler=cluster.scheduler_address, progress=False)
            reports.append(report)
            print(f"{attempt} on {cluster.scheduler_address}: " + "\n  ".join(report.lines()))
        rows = store.rows("lumped")
    print(f"{len(rows)} rows in {out / 'sweep.sqlite'}:")
    for row in sorted(rows, key=lambda r: r["inputs"]["axes"]["pulse.amplitude"]):
        p_m, res = row["inputs"]["axes"]["pulse.amplitude"], row["results"]
        print(f"  p_m = {p_m / 1e9:.2f} GPa: {row['status']}, rho_end = {res['rho_end'] / 1e3:.4f} g/cm^3, "
              f"ended_by = {res['ended_by']}")
    return reports, rows


if __name__ == "__main__":  # the worker processes import this file: the cluster starts only here
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "out/examples"))
