"""``python -m comparisons stability --out DIR``: the stiff and extreme cases, both models.

Each case (:data:`CASES`, for both powders) runs by both models on the sweep runner (a resumable
store, ``--workers``, ``--scheduler``), each model under a wall-clock limit (``--time-limit``,
default :data:`TIME_LIMIT_S` s per model and case; exceeding it is a failure the table shows): the
model runs in a forked child process that is killed at the limit, so nothing hangs. A case a
solver cannot do in reason is refused up front with the reason, not attempted
(:mod:`comparisons.stability_case`: one case; the steps here: cases, sweep, table, report).

The sweep's model is ``comparisons.stability:limit_<seconds>`` (the limit is part of the model's
name, so a store never mixes limits).
"""
import json
import math
from pathlib import Path

from base.checks import did_you_mean
from base.cli import add_common
from base.progress import show_progress
from base.strict_json import dumps

from . import report as rep
from .errors import BadInput
from .stability_case import MAX_ELEMENT_STEPS, TIME_LIMIT_S, both_models
from .sweeps.cli import add_runner_options

#: (name, what it probes, scene overrides over the default scene). ``"p_m0*0.99"``: 0.99 of the
#: lumped threshold (a near-zero final porosity).
CASES = (
    ("default", "the default scene", {}),
    ("T=0.5us", "shortest pulse: 0.5 us (the lumped model compacts over ~50 periods)",
     {"pulse.period": 0.5e-6}),
    ("T=10ms explicit", "longest pulse, explicit FE", {"pulse.period": 10e-3, "fem.integrator": "explicit"}),
    ("T=10ms implicit", "longest pulse, implicit FE", {"pulse.period": 10e-3, "fem.integrator": "implicit"}),
    ("p_m=10GPa", "hard impact at zero porosity", {"pulse.amplitude": 10e9}),
    ("step 1GPa", "step pulse p_m/2 = 1 GPa (never returns to zero)",
     {"pulse.shape": "step", "pulse.amplitude": 2e9}),
    ("near zero porosity", "0.99 p_m0: a near-zero final porosity", {"pulse.amplitude": "p_m0*0.99"}),
    ("r_m/R0=0.999", "a 10 um powder layer", {"geometry.rod_radius": 9.99e-3}),
    ("R_c0/R0=30", "thick shell, 300 mm", {"geometry.shell_radius": 0.3}),
    ("R_c0/R0=100", "thick shell, 1 m", {"geometry.shell_radius": 1.0}),
    ("R_c0/R0=30, 1 pulse", "thick shell, one pulse", {"geometry.shell_radius": 0.3, "pulse.cycles": 1}),
    ("R_c0/R0=100, 1 pulse", "thick shell, one pulse", {"geometry.shell_radius": 1.0, "pulse.cycles": 1}),
    ("no rod, no shell", "solid powder cylinder, pressure on the powder", {"geometry.rod_radius": 0.0,
                                                                           "geometry.shell_radius": 10e-3}),
    ("elastic_scale=10", "stiff limit", {"fem.elastic_scale": 10.0}),
    ("elastic_scale=100", "stiff limit", {"fem.elastic_scale": 100.0}),
)
POWDERS = ("AM", "alpha-AM")


def __getattr__(name):  # ``limit_60`` -> the model under a 60 s limit (a sweep's model target)
    if name.startswith("limit_"):
        try:
            limit = float(name[len("limit_"):].replace("p", "."))
        except ValueError:
            raise AttributeError(name) from None

        def model(scene):
            return both_models(scene, limit)

        model.__name__ = name
        return model
    raise AttributeError(name)


def model_target(limit):
    return f"comparisons.stability:limit_{f'{limit:g}'.replace('.', 'p')}"


# -- the sweep ---------------------------------------------------------------------------------
def build_cases(powders, names=None):
    from fem.settings import scene_from_dict
    from lumped.scene import SceneError, apply_overrides, read_toml
    from lumped.threshold import p_m0

    from .crosscheck import DEFAULT_SCENE
    from .sweeps.spec import Case, case_key

    base = read_toml(DEFAULT_SCENE)
    out, meta = [], []
    for p in powders:
        for name, what, over in CASES:
            if names and name not in names:
                continue
            over = dict(over, **{"powder.name": p})
            err = None
            if over.get("pulse.amplitude") == "p_m0*0.99":
                s0 = scene_from_dict(apply_overrides(base,
                                                     {k: v for k, v in over.items()
                                                      if k != "pulse.amplitude"}))
                try:
                    over["pulse.amplitude"] = 0.99 * p_m0(s0, rtol=1e-6)
                except ValueError as e:
                    over["pulse.amplitude"], err = s0.pulse.amplitude, f"refused: no threshold: {e}"
            raw = apply_overrides(base, over)
            try:
                scene = scene_from_dict(raw, source=f"stability:{name}")
            except SceneError as e:
                scene, err = None, f"refused: {e}"
            axes = {"case": name, "powder.name": p}
            out.append(Case(len(out), axes, case_key(axes), raw, scene if err is None else None, err))
            meta.append((name, what, p, over))
    return out, meta


def rows_of(cases, meta, stored):
    rows = []
    for c, (name, what, p, over), st in zip(cases, meta, stored, strict=True):
        res = (st or {}).get("results") or {}
        row = {"case": name, "powder": p, "probes": what, "overrides": json.dumps(over, sort_keys=True),
               "status": (st or {}).get("status", "not run"), "error": (st or {}).get("error") or c.error}
        row.update(res)
        if row["status"] != "ok":
            msg = row["error"] or "not run"
            for which in ("lumped", "fem"):
                row.setdefault(f"{which}_outcome",
                               "refused" if msg.startswith(("SceneError", "refused")) else "failed")
                row.setdefault(f"{which}_reason", msg)
        rows.append(row)
    return rows


def _outcome(row, which):
    o = row.get(f"{which}_outcome", "-")
    if o == "zero_porosity" and which == "lumped":
        return f"zero porosity, impact {row.get('lumped_impact_speed', 0):.3g} m/s"
    if o in ("refused", "failed", "time_limit"):
        return f"{o}: {row.get(f'{which}_reason', '')}"
    return o.replace("_", " ")


def write(directory, prov, rows, limit, sweep):
    cols = ["case", "powder", "probes", "overrides", "status", "error"]
    rep.write_csv(directory / "stability.csv", rows, prov,
                  cols + sorted({k for r in rows for k in r} - set(cols)))
    r = rep.Report("Stability: stiff and extreme cases, both models", prov)
    r.para(f"Each case by both models to its reported end, each model under a wall-clock limit of {limit:g} "
           f"s (a forked process killed at the limit); an explicit FE run predicted to need more than "
           f"{MAX_ELEMENT_STEPS:.0e} element-steps is refused up front. FE mesh and settings: the scene's "
           f"defaults. This run: " + "; ".join(sweep.lines()) + ".")
    hdr = ["case", "powder", "lumped outcome", "lumped steps", "lumped s", "lumped rho_end", "FE outcome",
           "FE steps", "FE s", "FE energy resid.", "FE rho_end", "NaN-free"]
    body = []
    for x in rows:
        def num(k, f="{:.4g}", x=x):
            v = x.get(k)
            return "-" if v is None else f.format(v)

        nan_free = all(x.get(f"{w}_finite", True) is not False for w in ("lumped", "fem"))
        body.append([x["case"], x["powder"], _outcome(x, "lumped"), num("lumped_steps", "{}"),
                     num("lumped_runtime_s", "{:.3f}"), num("lumped_rho_end", "{:.1f}"), _outcome(x, "fem"),
                     num("fem_steps", "{}"), num("fem_runtime_s", "{:.2f}"),
                     num("fem_energy_residual", "{:.1e}"), num("fem_rho_end", "{:.1f}"),
                     "yes" if nan_free else "NO"])
    r.heading("Table")
    r.table(hdr, body)
    r.para("Steps: the lumped solver's accepted steps and events (the recorded trajectory points), the FE's "
           "time steps. rho_end in kg/m^3 (the FE's unloaded density). Energy residual: the FE's balance, as "
           "a fraction of the work of p_c.")
    bad = [x for x in rows
           if any(x.get(f"{w}_outcome") in ("failed", "time_limit") for w in ("lumped", "fem"))]
    capped = [x for x in rows if x.get("fem_outcome") == "time_cap"]
    r.heading("What it shows")
    r.para(f"{len(rows)} cases; {len(bad)} with a failure or a time limit exceeded"
           + (" (" + ", ".join(f"{x['case']} {x['powder']}" for x in bad) + ")" if bad else "")
           + f"; {len(capped)} FE runs ended by the time cap (the safety net, not a usual end)"
           + (" (" + ", ".join(f"{x['case']} {x['powder']}" for x in capped) + ")" if capped else "")
           + "; NaN in "
           + str(sum(any(x.get(f"{w}_finite") is False for w in ("lumped", "fem")) for x in rows))
           + " runs.")
    r.write(directory)


def add_parser(sub):
    p = sub.add_parser("stability", help="stiff and extreme cases by both models, each under a time limit")
    p.add_argument("--out", default="out/stability", help="output directory (default out/stability)")
    p.add_argument("--store", default=None, help="SQLite store (default OUT/store.sqlite; resumable)")
    p.add_argument("--time-limit", type=float, default=TIME_LIMIT_S,
                   help=f"wall-clock seconds per model and case (default {TIME_LIMIT_S:g})")
    p.add_argument("--powders", default=",".join(POWDERS), help="powders (default %(default)s)")
    p.add_argument("--cases", default=None,
                   help="only these cases (names separated by commas; see the report)")
    add_runner_options(p)
    add_common(p, set_=False, quiet=False)  # --json
    p.set_defaults(func=main)
    return p


def main(args):
    from lumped.powders import POWDERS as KNOWN

    from .sweeps.caselist import CaseList
    from .sweeps.runner import run_sweep
    from .sweeps.store import Store

    if not args.time_limit > 0 or not math.isfinite(args.time_limit):
        raise BadInput(f"--time-limit must be a positive number of seconds (got {args.time_limit})")
    if args.workers is not None and args.workers < 1:
        raise BadInput(f"--workers must be >= 1 (got {args.workers})")
    powders = tuple(x.strip() for x in args.powders.split(","))
    for p in powders:
        if p not in KNOWN:
            raise BadInput(f"--powders: unknown powder '{p}'{did_you_mean(p, KNOWN)}; built-in: "
                           f"{', '.join(KNOWN)}")
    names = None
    if args.cases:
        names = [x.strip() for x in args.cases.split(",")]
        known = [c[0] for c in CASES]
        for n in names:
            if n not in known:
                raise BadInput(f"--cases: unknown case '{n}'{did_you_mean(n, known)}; cases: "
                               f"{', '.join(known)}")
    directory = rep.out_dir(args.out, "comparisons stability")
    store_path = Path(args.store) if args.store else directory / "store.sqlite"
    cases, meta = build_cases(powders, names)
    target = model_target(args.time_limit)
    # a scheduler that cannot be reached (exit 2), a sweep aborted (1): comparisons.cli.run_command
    with Store(store_path) as st:
        sweep = run_sweep(CaseList("stability", tuple(cases)), st, target, workers=args.workers,
                          scheduler=args.scheduler, progress=show_progress(args),
                          allow_mixed_versions=args.allow_mixed_versions)
        stored = {(r["case_key"], r["scene_hash"]): r for r in st.rows(target)}
    rows = rows_of(cases, meta, [stored.get((c.key, c.scene_hash)) for c in cases])
    prov = rep.provenance("stability", "comparisons.stability.CASES over scenes/default.toml",
                          time_limit_s=args.time_limit, powders=powders, store=str(store_path))
    write(directory, prov, rows, args.time_limit, sweep)
    if args.json:
        print(dumps(rows, default=str, nulls="nan"))
    else:
        for x in rows:
            print(f"{x['case']:20s} {x['powder']:9s} lumped: {_outcome(x, 'lumped')[:60]:60s} FE: "
                  f"{_outcome(x, 'fem')[:70]}")
        print(f"written: {directory}/report.md, stability.csv")
    return 0
