"""``python -m comparisons uniformity [--atlas] --out DIR``: where the lumped model holds, by cause.

The steps: the points (:mod:`comparisons.atlas`: panels over ``(T, r_m/R0)`` without a shell and
with the paper's, ``(T, R_c0/R0)`` and ``(T, p_m/p_m0*)``; ``--figures`` adds points on the paper's
curves, :mod:`comparisons.paper_points`) -> the split by cause at each (the sweep runner: a
resumable store in ``DIR/store.sqlite``, ``--workers``, ``--scheduler``) -> the table
(``atlas.csv``) -> the criterion (:mod:`comparisons.criterion`, ``criterion.json``) -> the maps and
the collapse plots -> ``report.md`` (:mod:`comparisons.atlas_report`, prose from the numbers).

``--atlas`` runs the atlas's own grid and writes its table and criterion into ``--data-dir``
(default ``lumped/data``, the data the package ships and :mod:`lumped.validity` reads): regenerating
the atlas refreshes the data, the criterion and the report in one command. Without it the grid is
``--periods``, ``--rods``, ``--shells``, ``--fractions`` (a smaller map).
"""
import math
from pathlib import Path

from base.argtypes import positive_float
from base.checks import did_you_mean
from base.cli import add_common
from base.progress import show_progress
from base.strict_json import dumps

from . import atlas as at
from . import atlas_report as ar
from . import report as rep
from .errors import BadInput
from .sweeps.cli import add_runner_options

MAP_PERIODS_US = (5.0, 15.0, 50.0, 150.0)
MAP_RODS = (0.0, 0.3, 0.6, 0.9)
MAP_SHELLS = (1.0, 1.1, 1.5, 3.0)
MAP_FRACTIONS = (0.2, 0.45, 0.75)
DATA_DIR = Path(__file__).resolve().parents[1] / "lumped" / "data"
#: Default limit of the map's estimated FE cost, in element-steps (:func:`check_cost`).
MAX_ELEMENT_STEPS = 3e10


def _floats(text, what, positive=True):
    try:
        v = tuple(float(x) for x in text.split(","))
    except ValueError:
        raise BadInput(f"{what} must be numbers separated by commas (got '{text}')") from None
    if positive and any(not x > 0 for x in v):
        raise BadInput(f"{what} must be > 0 (got '{text}')")
    return v


def add_parser(sub):
    p = sub.add_parser("uniformity", help="where the lumped model holds: the split by cause over (T, r_m), "
                                          "(T, R_c0), (T, p_m); --atlas: the shipped validity atlas")
    p.add_argument("--atlas", action="store_true",
                   help="the atlas's own grid; writes atlas.csv and criterion.json into --data-dir too")
    p.add_argument("--data-dir", default=str(DATA_DIR), help="where --atlas writes the shipped data "
                                                             "(default the package's lumped/data)")
    p.add_argument("--out", default=None, help="output directory (default out/uniformity, out/atlas)")
    p.add_argument("--store", default=None, help="SQLite store (default OUT/store.sqlite; resumable)")
    p.add_argument("--periods", default=None, help="pulse periods T in us (default "
                                                   + ",".join(f"{v:g}" for v in MAP_PERIODS_US) + ")")
    p.add_argument("--rods", default=None, help="r_m/R0 of the (T, r_m) panels (default "
                                                + ",".join(f"{v:g}" for v in MAP_RODS) + ")")
    p.add_argument("--shells", default=None, help="R_c0/R0 of the (T, R_c0) panel (default "
                                                  + ",".join(f"{v:g}" for v in MAP_SHELLS) + ")")
    p.add_argument("--fractions", default=None, help="p_m/p_m0* of the (T, p_m) panel (default "
                                                     + ",".join(f"{v:g}" for v in MAP_FRACTIONS) + ")")
    p.add_argument("--powders", default="AM,alpha-AM", help="powders (default %(default)s)")
    p.add_argument("--elements", type=int, default=at.FINE,
                   help=f"powder elements of the finer mesh across a thick layer (the coarser has half; "
                        f"default {at.FINE})")
    p.add_argument("--figures", action="store_true", help="also points on the paper's curves (Figs. 2-6)")
    p.add_argument("--max-element-steps", type=positive_float, default=MAX_ELEMENT_STEPS, metavar="N",
                   help=f"refuse a map whose FE ladders are estimated above N element-steps (steps x "
                        f"elements, summed; default {MAX_ELEMENT_STEPS:.3g})")
    add_runner_options(p)
    add_common(p, set_=False, quiet=False)  # --json
    p.set_defaults(func=main)
    return p


def grid(args):
    """(periods us, rods, shells, fractions) of the run."""
    if args.atlas:
        given = [k for k in ("periods", "rods", "shells", "fractions") if getattr(args, k) is not None]
        if given:
            raise BadInput(f"--atlas runs the atlas's own grid: drop --{', --'.join(given)}")
        return at.PERIODS_US, at.RODS, at.SHELLS, at.FRACTIONS
    periods = _floats(args.periods, "--periods") if args.periods else MAP_PERIODS_US
    rods = _floats(args.rods, "--rods", positive=False) if args.rods else MAP_RODS
    shells = _floats(args.shells, "--shells") if args.shells else MAP_SHELLS
    fractions = _floats(args.fractions, "--fractions") if args.fractions else MAP_FRACTIONS
    if any(not 0 <= x < 1 for x in rods):
        raise BadInput(f"--rods: r_m/R0 must lie in [0, 1) (got '{args.rods}')")
    if any(x < 1 for x in shells):
        raise BadInput(f"--shells: R_c0/R0 must be >= 1 (got '{args.shells}')")
    if any(not 0 < x < 1 for x in fractions):
        raise BadInput(f"--fractions: p_m/p_m0* must lie in (0, 1) (got '{args.fractions}')")
    return periods, rods, shells, fractions


def main(args):
    from lumped.powders import POWDERS

    periods, rods, shells, fractions = grid(args)
    powders = tuple(x.strip() for x in args.powders.split(","))
    for p in powders:
        if p not in POWDERS:
            raise BadInput(f"--powders: unknown powder '{p}'{did_you_mean(p, POWDERS)}; built-in: "
                           f"{', '.join(POWDERS)}")
    if args.elements < 4:
        raise BadInput(f"--elements must be >= 4 (got {args.elements})")
    if args.workers is not None and args.workers < 1:
        raise BadInput(f"--workers must be >= 1 (got {args.workers})")
    progress = show_progress(args)
    amplitudes = {p: at.threshold_minimum(p)[1] for p in powders}
    pts = at.points(powders, periods, rods, shells, fractions)
    if args.figures:
        from . import paper_points

        pts += [x for x in paper_points.points(amplitudes) if x[0] in powders]
    cases = at.cases(pts, amplitudes, args.elements)
    check_cost(cases, args.max_element_steps)  # before anything is written
    out = args.out if args.out is not None else ("out/atlas" if args.atlas else "out/uniformity")
    directory = rep.out_dir(out, "comparisons uniformity")
    data_dir = rep.out_dir(args.data_dir, "comparisons uniformity --atlas") if args.atlas else None
    store_path = Path(args.store) if args.store else directory / "store.sqlite"
    # a scheduler that cannot be reached (exit 2), a sweep aborted (1): comparisons.cli.run_command
    sweep, stored = at.run(cases, store_path, args.workers, args.scheduler, progress,
                           args.allow_mixed_versions)
    rows = at.table(pts, stored, amplitudes)
    prov = rep.provenance("atlas" if args.atlas else "uniformity", "comparisons.atlas (built-in grid)",
                          periods_us=periods, rods=rods, shells=shells, fractions=fractions,
                          fraction=at.FRACTION, powders={p: POWDERS[p].to_dict() for p in powders},
                          p_m0_star=amplitudes, R0=at.R0, elements=args.elements, store=str(store_path),
                          sweep=sweep.lines())
    cols = list(at.COORDS)
    for r in rows:
        cols += [k for k in r if k not in cols]
    rep.write_csv(directory / "atlas.csv", rows, prov, cols)
    from . import criterion

    panel_rows = [r for r in at.ok_rows(rows) if any(not n.startswith("fig") for n in r["panels"].split(";"))]
    crit = criterion.fit(panel_rows, amplitudes) if panel_rows else None
    if crit is not None:
        crit["interpolation"] = criterion.interpolation(panel_rows, prov, crit)
        crit["provenance"] = {k: prov[k] for k in ("commit", "date", "versions")}
        text = dumps(crit, indent=1, sort_keys=True, nulls="nan")
        (directory / "criterion.json").write_text(text)
        if data_dir is not None:
            rep.write_csv(data_dir / "atlas.csv", [{k: r.get(k) for k in SHIPPED} for r in rows], prov,
                          SHIPPED)
            (data_dir / "criterion.json").write_text(text)
    panels = {n for *_, names in pts for n in names}
    maps = ar.plot_maps(store_path, powders, amplitudes, {c.key for c in cases}, directory, panels)
    extra = [ar.plot_collapse(panel_rows, crit, directory)] if crit is not None else []
    if args.figures:
        from . import paper_points

        extra.append(paper_points.plot(rows, directory))
    write_report(directory, prov, rows, panel_rows, crit, powders, maps, extra, sweep, args)
    out = {"points": len(rows), "failed": sum(r["status"] != "ok" for r in rows),
           "within_1pct": sum(ar.trusted(r) for r in panel_rows), "fem_runs": sum(
               int(r.get("fem_runs") or 0) for r in rows),
           "misclassified_test": None if crit is None else crit["combined"]["misclassified_test"],
           "wall_s": sweep.wall_s}
    if args.json:
        print(dumps(out, nulls="nan"))
    else:
        print(f"{out['points']} points ({out['failed']} failed), {out['fem_runs']} FE runs; within 1 % at "
              f"{out['within_1pct']} of {len(panel_rows)}"
              + ("" if crit is None else f"; the criterion misclassifies "
                 f"{100 * out['misclassified_test']:.1f} % of the held-out points"))
        print(f"written: {directory}/report.md, atlas.csv, criterion.json, " + ", ".join(maps + extra)
              + (f"; the shipped data in {data_dir}" if data_dir is not None else ""))
    return 0


def check_cost(cases, max_element_steps=MAX_ELEMENT_STEPS):
    """Estimate the map's FE cost before anything runs and refuse (:class:`BadInput`) a map above
    ``max_element_steps``, naming the estimate and the largest point. Each point's split
    (:func:`comparisons.causes.split`) runs two ladders of two meshes, the scene's train and one
    pulse (:func:`fem.refine.refined_plans`: each level's step estimate, :mod:`fem.cost`, an
    upper estimate), and the stiff-limit search (not counted: the estimate is what the ladders alone
    need, so a map refused needs at least that). A point the FE refuses by its own limits is left to
    fail when run (at once). Returns the estimate (element-steps: steps x elements, summed)."""
    from base.errors import InputError
    from fem.refine import refined_plans
    from lumped.scene import with_overrides

    total, worst = 0.0, (0.0, None)
    for c in cases:
        if c.scene is None:
            continue
        cost = 0.0
        for scene in (c.scene, with_overrides(c.scene, {"pulse.cycles": 1})):
            try:
                plans = refined_plans(scene, 2, finest=True, max_steps=math.inf, command="uniformity")
            except InputError:
                continue
            cost += sum(p.estimate.steps * p.estimate.elements for p in plans)
        total += cost
        worst = max(worst, (cost, c), key=lambda w: w[0])
    if total > max_element_steps:
        c = worst[1]
        raise BadInput(f"the map's FE ladders are estimated at {total:.3g} element-steps (steps x elements, "
                       f"{len(cases)} points at --elements {c.axes['fem.elements_powder']} and half of it, "
                       f"the train and one pulse), more than --max-element-steps {max_element_steps:.3g}; "
                       f"the largest point, T = {c.axes['pulse.period'] * 1e6:g} us, R_c0 = "
                       f"{c.axes['geometry.shell_radius'] * 1e3:g} mm, {worst[0]:.3g}: use fewer or shorter "
                       f"periods, fewer points, fewer elements, or raise the limit")
    return total


#: The columns of the shipped atlas (lumped/data/atlas.csv): coordinates, the parts and what
#: qualifies them.
SHIPPED = (list(at.COORDS) + ["rel_diff", "rel_err", "rel_diff_uniformity", "rel_diff_uniformity_err",
                              "rel_diff_elastic", "rel_diff_elastic_err", "rel_diff_recompaction",
                              "rel_diff_recompaction_err", "dominant_cause", "lumped_rho_end",
                              "lumped_ended_by", "fem_rho_end", "theta_spread", "stiff_scale",
                              "stiff_converged", "conv_train", "conv_one", "conv_stiff", "fem_ended_by",
                              "train_gain_per_period", "cycles", "elements_powder"])


def write_report(directory, prov, rows, panel_rows, crit, powders, maps, extra, sweep, args):
    r = rep.Report("Validity atlas of the lumped model: the FE-lumped difference by cause", prov)
    amps = ", ".join(f"{p} {a / 1e9:.3f} GPa" for p, a in prov["p_m0_star"].items())
    r.para(f"Each point: the split of (FE - lumped) / lumped by cause (uniformity: stiff-limit FE against "
           "lumped, one pulse; elastic: the elastic FE on one pulse less that; recompaction: the endless "
           f"train less one pulse), the FE at {args.elements // 2} and {args.elements} powder elements "
           "across a thick layer (the same element size across thinner ones, at least 2 and 4), explicit, "
           f"extrapolated at first order; R0 = 10 mm; p_m0* (the powder's least threshold): {amps}; the "
           f"(T, r_m/R0) and (T, R_c0/R0) panels at p_m = {at.FRACTION:g} p_m0*, one more (T, r_m/R0) panel "
           f"with the shell at {at.LOW:g} p_m0*. {len(rows)} points, "
           f"{sum(x['status'] != 'ok' for x in rows)} failed; this run: " + "; ".join(sweep.lines()) + ".")
    if not panel_rows:
        r.para("No point finished: nothing to report.")
        r.write(directory)
        return
    r.heading("Where the lumped number may be trusted to 1 %")
    r.para(ar.engineer_text(panel_rows, crit))
    for p in powders:
        for name, ykey, _ in at.PANELS:
            t = ar.panel_text(panel_rows, p, name, ykey, {"r_m_R0": "r_m/R0", "R_c0_R0": "R_c0/R0",
                                                          "fraction": "p_m/p_m0*"}[ykey])
            if t:
                r.para(t)
    r.heading("The criterion")
    rows_c = [[c, ", ".join(b["groups"]), b["beyond_threshold"], f"{100 * b['cv_error']:.1f} %",
               f"{100 * b['misclassified_train']:.1f} %", f"{100 * b['misclassified_test']:.1f} %"]
              for c, b in crit["causes"].items()]
    cb = crit["combined"]
    rows_c.append(["all three within 1 %", "-", "-", "-", f"{100 * cb['misclassified_train']:.1f} %",
                   f"{100 * cb['misclassified_test']:.1f} %"])
    r.table(["cause", "groups that decide it", "points beyond 1 %", "cross-validation", "misclassified (fit)",
             "misclassified (held out)"], rows_c)
    r.para(f"Fitted on {crit['points']['train']} points, validated on {crit['points']['test']} held-out "
           "points (a fixed quarter of the atlas by a hash of the coordinates). Each boundary is a quadric "
           "in the coordinates of its two or three groups (log10; log10(1 + x) for shell_transit and "
           "mass_ratio), criterion.json holds its coefficients; lumped.groups defines the groups.")
    it = crit["interpolation"]
    r.para(f"The lumped model's validity (lumped.validity: the parts interpolated in the six groups) from "
           f"an atlas of the training points alone places {it['in_domain']} of the {it['held_out']} held-out "
           "points in its domain; there its estimate is off the measured part by (median / 90th percentile) "
           + "; ".join(f"{c} {100 * it[c]['median']:.2g} % / {100 * it[c]['p90']:.2g} %" for c in ar.CAUSES)
           + f", and puts {100 * it['misclassified']:.1f} % of them on the wrong side of 1 % (all three "
           f"within it or not; it would trust {it['false_trust']} wrongly): the lumped model's own "
           "statement of its validity is this interpolation, the boundaries above are its explanation.")
    r.figure("atlas_collapse.png", "Each cause in its first two groups with the fitted 1 % boundary (top), "
                                   "and against the criterion's score, the combination of its groups the "
                                   "boundary is (bottom)")
    r.heading("How converged the atlas is")
    r.para(ar.convergence_text(panel_rows))
    r.heading("Maps")
    for f in maps:
        r.figure(f, f"{f[:-4]}: the three causes (1 % and 5 % contours), the FE porosity spread, the "
                    "dominant cause")
    for f in extra[1:]:
        r.figure(f, "The paper's curves (lumped) with FE points (extrapolated)")
    r.write(directory)
