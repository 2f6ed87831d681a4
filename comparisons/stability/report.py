"""What the stability study writes: ``stability.csv`` and ``report.md``, each case's outcome per model
(:func:`outcome`)."""


from .. import report as rep
from .runs import MAX_ELEMENT_STEPS


def outcome(row, which):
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
           "FE steps", "FE implicit step (ns)", "FE s", "FE energy resid.", "FE rho_end", "NaN-free"]
    body = []
    for x in rows:
        def num(k, f="{:.4g}", x=x):
            v = x.get(k)
            return "-" if v is None else f.format(v)

        nan_free = all(x.get(f"{w}_finite", True) is not False for w in ("lumped", "fem"))
        body.append([x["case"], x["powder"], outcome(x, "lumped"), num("lumped_steps", "{}"),
                     num("lumped_runtime_s", "{:.3f}"), num("lumped_rho_end", "{:.1f}"), outcome(x, "fem"),
                     num("fem_steps", "{}"), "-" if x.get("fem_dt") is None else f"{x['fem_dt'] * 1e9:.3g}",
                     num("fem_runtime_s", "{:.2f}"),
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
