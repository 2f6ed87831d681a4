"""``python -m comparisons atlas --out DIR`` (also spelled ``uniformity --atlas``) and ``python -m
comparisons uniformity --out DIR``: where the lumped model holds, by cause.

The steps: the points (:mod:`comparisons.atlas.study`: panels over ``(T, r_m/R0)`` without a shell
and with the paper's, ``(T, R_c0/R0)`` and ``(T, p_m/p_m0*)``; ``--figures`` adds points on the
paper's curves, :mod:`comparisons.atlas.paper_points`) -> the split by cause at each (the sweep
runner: a resumable store in ``DIR/store.sqlite``, ``--workers``, ``--scheduler``) -> the table
(``atlas.csv``) -> the criterion (:mod:`comparisons.atlas.criterion`, ``criterion.json``) -> the
maps and the collapse plots (:mod:`comparisons.atlas.plots`) -> ``report.md``
(:mod:`comparisons.atlas.report`, prose from the numbers).

``atlas`` (``uniformity --atlas``) runs the atlas's own grid and writes its table and criterion into
``--data-dir`` (default ``lumped/data``, the data the package ships and :mod:`lumped.validity`
reads): regenerating the atlas refreshes the data, the criterion and the report in one command.
Without it the grid is
``--periods``, ``--rods``, ``--shells``, ``--fractions`` (``uniformity``: a smaller map).
"""
from pathlib import Path

from base import outputs
from base.argtypes import positive_float
from base.checks import Number, did_you_mean
from base.cli import add_common
from base.progress import show_progress
from base.strict_json import dumps
from lumped.atlas_data import write_checksums

from .. import report as rep
from ..errors import BadInput
from ..sweeps.cli import add_runner_options
from ..sweeps.store import store_arg
from . import plots as ap
from . import report as ar
from . import study as at

#: ``--refine``: rounds of refinement (each a level deeper; the shipped atlas: 2, 5803 points on
#: the grid's 2128; a third round would about double it again).
REFINE = Number("--refine", 0, 3, integer=True)
#: ``--refine-damped``: rounds of refinement of the damped trains' layers (:data:`study.DECREMENTS`),
#: each a level deeper, as ``--refine`` refines the endless train's.
REFINE_DAMPED = Number("--refine-damped", 0, 2, integer=True)
MAP_PERIODS_US = (5.0, 15.0, 50.0, 150.0)
MAP_RODS = (0.0, 0.3, 0.6, 0.9)
MAP_SHELLS = (1.0, 1.1, 1.5, 3.0)
MAP_FRACTIONS = (0.2, 0.45, 0.75)
DATA_DIR = Path(__file__).resolve().parents[2] / "lumped" / "data"


def _floats(text, what, positive=True):
    """``--periods``, ``--rods``, ...: numbers separated by commas, each read by the one number
    reader (finite; ``positive``: > 0)."""
    each = Number(f"{what}: each value", lo=0.0 if positive else None, lo_open=positive)
    out = []
    for x in text.split(","):
        try:
            v = float(x)
        except ValueError:
            raise BadInput(f"{what} must be numbers separated by commas (got '{text}')") from None
        out.append(each.read(v, error=BadInput))
    return tuple(out)


#: ``--elements``: powder elements of the finer FE mesh.
ELEMENTS = Number("--elements", 4, 1e6, integer=True)


def add_parser(sub):
    """``uniformity`` (a map over ``--periods``, ``--rods``, ``--shells``, ``--fractions``; with
    ``--atlas`` the atlas's own grid) and ``atlas`` (the same as ``uniformity --atlas``)."""
    p = sub.add_parser("uniformity", help="where the lumped model holds: the split by cause over (T, r_m), "
                                          "(T, R_c0), (T, p_m); --atlas: the shipped validity atlas")
    p.add_argument("--atlas", action="store_true",
                   help="the atlas's own grid; writes atlas.csv and criterion.json into --data-dir too")
    _options(p, "--atlas writes", "out/uniformity, out/atlas", grid_options=True)
    a = sub.add_parser("atlas", help="the shipped validity atlas of the lumped model (the atlas's own grid; "
                                     "writes atlas.csv and criterion.json into --data-dir too)")
    _options(a, "it writes", "out/atlas", grid_options=False)
    a.set_defaults(atlas=True, periods=None, rods=None, shells=None, fractions=None)
    return p


def _options(p, writes, default_out, grid_options):
    p.add_argument("--data-dir", default=str(DATA_DIR), help=f"where {writes} the shipped data "
                                                             "(default the package's lumped/data)")
    p.add_argument("--out", default=None, help=f"output directory (default {default_out})")
    p.add_argument("--store", default=None, type=store_arg,
                    help="SQLite store (default OUT/store.sqlite; resumable)")
    if grid_options:
        p.add_argument("--periods", default=None, help="pulse periods T in us (default "
                                                       + ",".join(f"{v:g}" for v in MAP_PERIODS_US) + ")")
        p.add_argument("--rods", default=None, help="r_m/R0 of the (T, r_m) panels (default "
                                                    + ",".join(f"{v:g}" for v in MAP_RODS) + ")")
        p.add_argument("--shells", default=None, help="R_c0/R0 of the (T, R_c0) panel (default "
                                                      + ",".join(f"{v:g}" for v in MAP_SHELLS) + ")")
        p.add_argument("--fractions", default=None, help="p_m/p_m0* of the (T, p_m) panel (default "
                                                         + ",".join(f"{v:g}" for v in MAP_FRACTIONS) + ")")
    p.add_argument("--powders", default="AM,alpha-AM", help="powders (default %(default)s)")
    p.add_argument("--elements", type=ELEMENTS.arg, default=at.ELEMENTS_POWDER,
                   help=f"powder elements of the finer mesh across a thick layer (the coarser has half; "
                        f"default {at.ELEMENTS_POWDER})")
    p.add_argument("--figures", action="store_true", help="also points on the paper's curves (Figs. 2-6)")
    p.add_argument("--report-only", action="store_true",
                   help="(the atlas) run nothing: draw the maps (each cause with its 1 %% and 5 %% contours, "
                        "the dominant cause, the held-out points marked) and the collapse from the shipped "
                        "data in --data-dir (checked against its checksums) into --out")
    p.add_argument("--refine", type=REFINE.arg, default=0, metavar="ROUNDS",
                   help="(the atlas) then, ROUNDS times, add the centre of every cell a corner of which its "
                        "neighbours do not predict within 0.3 %% (leave-one-out), a level deeper each round: "
                        "where the atlas does not resolve itself (default 0; the shipped atlas: 2)")
    p.add_argument("--refine-damped", type=REFINE_DAMPED.arg, default=0, metavar="ROUNDS",
                   help="(the atlas) the same for the damped trains' layers, at each of their decrements "
                        "(default 0)")
    p.add_argument("--max-element-steps", type=positive_float, default=at.MAX_ELEMENT_STEPS, metavar="N",
                   help=f"refuse a map whose FE ladders are estimated above N element-steps (steps x "
                        f"elements, summed; default {at.MAX_ELEMENT_STEPS:.3g})")
    add_runner_options(p)
    add_common(p, set_=False, quiet=False)  # --json
    p.set_defaults(func=main)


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


def _powders(args, known, what="built-in"):
    """``--powders``, each one of ``known`` (``what`` they are, for the message)."""
    powders = tuple(x.strip() for x in args.powders.split(","))
    for p in powders:
        if p not in known:
            raise BadInput(f"--powders: unknown powder '{p}'{did_you_mean(p, known)}; {what}: "
                           f"{', '.join(known)}")
    return powders


def main(args):
    from lumped.powders import POWDERS

    if args.report_only:
        if not args.atlas:
            raise BadInput("--report-only draws the shipped atlas: give --atlas too (or: atlas "
                           "--report-only)")
        grid(args)  # the grid options are refused with it as with --atlas
        return report_only(args)
    periods, rods, shells, fractions = grid(args)
    for opt, given in (("--refine", args.refine), ("--refine-damped", args.refine_damped)):
        if given and not args.atlas:
            raise BadInput(f"{opt} refines the atlas's own grid: give --atlas too (or: atlas {opt})")
    powders = _powders(args, POWDERS)
    out = args.out if args.out is not None else ("out/atlas" if args.atlas else "out/uniformity")
    check_outputs(args, out)  # the cheap checks first: the outputs, before the points are computed
    progress = show_progress(args)
    amplitudes = {p: at.threshold_minimum(p)[1] for p in powders}
    pts = at.points(powders, None if args.atlas else periods, rods, shells, fractions)
    if args.figures:
        from . import paper_points

        pts += [x for x in paper_points.points(amplitudes) if x[0] in powders]
    # the atlas's damped trains: its grid again at each of study.DECREMENTS (not mapped; refined by
    # --refine-damped)
    damped = at.damped_points(powders) if args.atlas else []
    cases = at.cases(pts + damped, amplitudes, args.elements)
    at.check_cost(cases, args.max_element_steps)  # before anything is written
    directory = rep.out_dir(out, "comparisons uniformity")
    data_dir = (rep.out_dir(args.data_dir, "comparisons uniformity --atlas", "--data-dir") if args.atlas
                else None)
    store_path = Path(args.store) if args.store else directory / "store.sqlite"
    # a scheduler that cannot be reached (exit 2), a sweep aborted (1): comparisons.cli.run_command
    sweep, stored = at.run(cases, store_path, args.workers, args.scheduler, progress,
                           args.allow_mixed_versions)
    rows = at.table(pts + damped, stored, amplitudes)
    endless = [r for r in rows if r["decrement"] == 1.0]  # what --refine refines
    refined = (_refine(args, endless, powders, amplitudes, store_path, progress, args.refine)
               if args.refine else None)
    if refined is not None:
        rows += refined["rows"]
    # the damped layers' cells, judged on every row: a damped scene's estimate draws on all of them
    refined_damped = (_refine(args, rows, powders, amplitudes, store_path, progress, args.refine_damped,
                              at.DECREMENTS, "atlas-refined-damped") if args.refine_damped else None)
    if refined_damped is not None:
        rows += refined_damped["rows"]
    prov = rep.provenance("atlas" if args.atlas else "uniformity", "comparisons.atlas (built-in grid)",
                          periods_us=periods, rods=rods,
                          panel_periods_us={n: at.panel_periods(n) for n, *_ in at.PANELS} if args.atlas
                          else None, damped_panel_periods_us={
                              n: at.panel_periods(n, at.DECREMENTS[0]) for n, *_ in at.PANELS} if args.atlas
                          else None, shells=shells, fractions=fractions,
                          fraction=at.FRACTION, decrements=list(at.DECREMENTS) if args.atlas else None,
                          powders={p: POWDERS[p].to_dict() for p in powders},
                          p_m0_star=amplitudes, R0=at.R0, elements=args.elements, store=str(store_path),
                          sweep=sweep.lines(), rows=len(rows), refined=None if refined is None else {
                              k: refined[k] for k in ("rounds", "points", "threshold", "sweep")},
                          refined_damped=None if refined_damped is None else {
                              k: refined_damped[k] for k in ("rounds", "points", "threshold", "sweep")})
    cols = list(at.COORDS)
    for r in rows:
        cols += [k for k in r if k not in cols]
    rep.write_csv(directory / "atlas.csv", rows, prov, cols)
    from . import criterion

    panel_rows = [r for r in at.ok_rows(rows) if any(not n.startswith("fig") for n in r["panels"].split(";"))]
    crit = criterion.fit(panel_rows, amplitudes) if panel_rows else None
    if crit is not None:
        crit["metric"] = criterion.metric(panel_rows, prov, crit)  # before the interval is calibrated on it
        crit["interpolation"] = criterion.interpolation(panel_rows, prov, crit)
        crit["provenance"] = {k: prov[k] for k in ("commit", "date", "versions")}
        text = dumps(crit, indent=1, sort_keys=True, nulls="nan")
        outputs.write_text(directory / "criterion.json", text)
        if data_dir is not None:
            rep.write_csv(data_dir / "atlas.csv", [{k: r.get(k) for k in SHIPPED} for r in rows], prov,
                          SHIPPED)
            outputs.write_text(data_dir / "criterion.json", text)
            write_checksums(data_dir)  # what lumped.atlas_data checks the shipped data against
    panels = {n for *_, names in pts for n in names}
    maps = ap.plot_maps(ap.store_source(store_path, amplitudes,
                                        {c.key for c in cases if "pulse.decrement" not in c.axes}),
                        powders, directory, panels, ap.marks_of(rows, powders, amplitudes))
    extra = [ap.plot_collapse(panel_rows, crit, directory)] if crit is not None else []
    if crit is not None and crit.get("envelopes"):
        extra.append(ap.plot_bounds(ap.held_out_bounds(panel_rows, crit), crit, directory))
    if args.figures:
        from . import paper_points

        extra.append(paper_points.plot(rows, directory))
    ar.write_report(directory, prov, rows, panel_rows, crit, powders, maps, extra, sweep, args)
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


#: The held-out scenes the report-only maps mark (:func:`comparisons.atlas.heldout.sample`).
HELD_OUT_SCENES = 120
#: The report-only maps' resolution (they are shipped in docs/figures/atlas: some 150 kB each).
MAP_DPI = 80


def _refine(args, rows, powders, amplitudes, store_path, progress, rounds, decrements=(1.0,),
            name="atlas-refined"):
    """``--refine ROUNDS`` (``decrements`` 1: the endless train's cells) or ``--refine-damped``
    (the damped layers' at ``decrements``): each round, the centres of the cells the atlas so far
    does not resolve (:mod:`.refine`; its leave-one-out on ``rows`` and the points added), run into
    the same store; ``{"rows", "points", "rounds", "threshold", "sweep"}``."""
    from lumped.powders import POWDERS

    from . import refine

    base = {"R0": at.R0, "powders": {p: POWDERS[p].to_dict() for p in powders}}
    new_rows, points, lines = [], [], []
    for k in range(rounds):
        loo = refine.loo_by_point(base, at.ok_rows(rows + new_rows), {"p_m0_star": amplitudes})
        fine = [pt for d in decrements for pt in refine.cell_centres(powders, loo, decrement=d)]
        cases = at.cases(fine, amplitudes, args.elements)
        at.check_cost(cases, args.max_element_steps)
        sweep, stored = at.run(cases, store_path, args.workers, args.scheduler, progress,
                               args.allow_mixed_versions, name=f"{name}-{k + 1}")
        new_rows += at.table(fine, stored, amplitudes)
        points.append(len(fine))
        lines += sweep.lines()
    return {"rows": new_rows, "points": points, "rounds": rounds, "threshold": refine.RESOLVED,
            "sweep": lines}


def report_only(args):
    """``atlas --report-only``: nothing runs; the shipped data in ``--data-dir`` are read and checked
    (:func:`lumped.atlas_data.read`: checksums, schema, ranges; damaged data are exit 2 naming what
    is damaged) and drawn into ``--out``: per powder and panel the maps of :func:`plots.plot_maps`
    (each cause with its 1 % and 5 % contours, the FE porosity spread, the dominant cause; the
    atlas's held-out points and the held-out scenes off the grid marked), the collapse of each
    cause on its groups (:func:`plots.plot_collapse`) and each cause's bound against the measured
    part on the held-out quarter (:func:`plots.plot_bounds`)."""
    from lumped.atlas_data import read

    from . import heldout

    given = [o for o, v in (("--store", args.store), ("--figures", args.figures), ("--refine", args.refine),
                                 ("--refine-damped", args.refine_damped)) if v]
    if given:
        raise BadInput(f"--report-only runs nothing: drop {', '.join(given)}")
    out = args.out if args.out is not None else "out/atlas"
    rep.check_out_dir(out, "comparisons atlas --report-only")
    data = read(args.data_dir)  # AtlasDamaged (exit 2) names the file and what is wrong
    if data is None:
        raise BadInput(f"--data-dir '{args.data_dir}' holds no atlas (atlas.csv, criterion.json)")
    known = tuple(sorted(data.provenance["powders"]))
    powders = _powders(args, known, "the atlas holds")
    amplitudes = {p: float(data.criterion["p_m0_star"][p]) for p in powders}
    R0 = float(data.provenance.get("R0", at.R0))
    directory = rep.out_dir(out, "comparisons atlas --report-only")
    rows = [r for r in data.rows if r["powder"] in powders]
    panels = {n for r in rows for n in str(r.get("panels", "")).split(";")}
    sample = heldout.sample(HELD_OUT_SCENES)
    files = ap.plot_maps(ap.table_source(rows, R0), powders, directory, panels,
                         ap.marks_of(rows, powders, amplitudes, R0, sample), dpi=MAP_DPI)
    crit = data.criterion
    panel_rows = [r for r in rows if any(not n.startswith("fig") for n in r["panels"].split(";"))]
    if crit.get("causes") and panel_rows:
        files.append(ap.plot_collapse(panel_rows, crit, directory))
    if crit.get("envelopes") and panel_rows:
        files.append(ap.plot_bounds(ap.held_out_bounds(panel_rows, crit), crit, directory))
    summary = {"points": len(rows), "files": files, "data_dir": str(args.data_dir), "out": str(directory)}
    if args.json:
        print(dumps(summary))
    else:
        print(f"{len(rows)} points of the shipped atlas ({', '.join(powders)}) drawn; written: {directory}/"
              + ", ".join(files))
    return 0


def check_outputs(args, out):
    """Check every output before any is created: ``--out`` and, for the atlas, ``--data-dir`` (and
    that they are two directories: the report's ``atlas.csv`` and the shipped one differ)."""
    checks = [(out, "comparisons uniformity", "--out")]
    if args.atlas:
        if outputs.resolve(out, "--out") == outputs.resolve(args.data_dir, "--data-dir"):
            raise BadInput(f"--out '{out}' and --data-dir '{args.data_dir}' are one directory: the report's "
                           f"atlas.csv and the shipped one differ; give two directories")
        checks.append((args.data_dir, "comparisons uniformity --atlas", "--data-dir"))
    for path, command, name in checks:
        rep.check_out_dir(path, command, name)


#: The columns of the shipped atlas (lumped/data/atlas.csv): coordinates, the parts and what
#: qualifies them.
SHIPPED = (list(at.COORDS) + ["rel_diff", "rel_err", "rel_diff_uniformity", "rel_diff_uniformity_err",
                              "rel_diff_elastic", "rel_diff_elastic_err", "rel_diff_recompaction",
                              "rel_diff_recompaction_err", "dominant_cause", "lumped_rho_end",
                              "lumped_ended_by", "fem_rho_end", "theta_spread", "stiff_scale",
                              "stiff_converged", "conv_train", "conv_one", "conv_stiff", "fem_ended_by",
                              "train_gain_per_period", "cycles", "elements_powder"])
