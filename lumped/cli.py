"""Command line: ``python -m lumped run | threshold | figure N | figures``.

Scripts depend on the JSON keys (SI units): ``run --json`` gives ``rho_end`` (kg/m^3),
``theta_end``, ``reached_zero``, ``impact_speed`` (m/s), ``t_end`` (s), ``t_compacted`` (s),
``stops``, ``ended_by``, ``validity`` (``expected_rel_error``, ``by_cause``, ``in_domain``,
``basis``: :mod:`lumped.validity`; ``design --json`` has it too); ``threshold --json`` gives
``p_m0`` (Pa). Without ``--json`` a short summary in g/cm^3, us, GPa.
Exit codes (:mod:`base.cli`, shared with ``fem`` and ``comparisons``): 0 done, 1 a run or
search that failed (``threshold``: no amplitude reaches zero porosity), 2 bad input, 130 Ctrl-C.
"""
from base.checks import Number
from base.cli import ArgumentParser, add_common, run_command
from base.errors import InputError
from base.progress import show_progress
from base.strict_json import dumps

from .scene import load_scene, parse_overrides


def _scene(args):
    return load_scene(args.scene, parse_overrides(args.set or []))


def cmd_run(args):
    from .solver import solve

    scene = _scene(args)
    r = solve(scene)
    if args.json:
        print(dumps({**r.summary(), "validity": r.validity.to_dict()}))
        return
    print(scene.title)
    print(f"  end density   {r.rho_end / 1e3:.4f} g/cm^3  (porosity {r.theta_end:.4f}, "
          f"from {scene.powder.rho0 / 1e3:.4f} g/cm^3, full {scene.powder.rho_max / 1e3:.4f} g/cm^3)")
    if r.ended_by == "creep":
        print("  ended by      creep: the quasi-static state p_el + p_c,el = p_m, limit of the endless "
              f"train (last computed stop {r.stops} at t = {r.t_end * 1e6:.3f} us)")
    else:
        print(f"  ended by      {r.ended_by} after {r.stops} stop(s), at t = {r.t_end * 1e6:.3f} us")
    if r.reached_zero:
        print(f"  zero porosity reached: elastic impact at {r.impact_speed:.2f} m/s (can crack the compact)")
    print(validity_line(r.validity))


def validity_line(v):
    """The validity of an end density in one line (:mod:`lumped.validity`)."""
    if not v.in_domain:
        return f"  validity      unknown: {v.basis}"
    parts = ", ".join(f"{c} {100 * x:+.2f} %" for c, x in v.by_cause.items())
    if v.spread_level is None:  # an atlas without a calibrated interval: the bare roughness
        return (f"  validity      the field model is expected {100 * v.expected_rel_error:+.2f} % off this "
                f"density ({parts}; from the validity atlas, whose nearest points differ from it by up "
                f"to {100 * v.spread:.2f} %)")
    return (f"  validity      the field model is expected {100 * v.expected_rel_error:+.2f} % "
            f"+- {100 * v.spread:.2f} % off this density ({100 * v.spread_level:.0f} % interval; {parts}; "
            f"from the validity atlas" + ("" if v.resolved else "; the atlas is not resolved here") + ")"
            + bounds_line(v))


def bounds_line(v):
    """The validity's bound per cause as a second line ("" where it has none)."""
    bounds = v.bound_by_cause or {}
    if not any(b is not None for b in bounds.values()):
        return ""
    text = ", ".join(f"{c} {'unbounded' if b is None else f'<= {100 * b:.2g} %'}" for c, b in bounds.items())
    return (f"\n  bounds        {text} (the largest the atlas measured where each cause's governing "
            f"groups are as favourable)")


def _many_runs():
    """A command of many runs (a search, a chart, the figures) runs the compiled kernel from its
    first run: its interpreted start (lumped.kernel.INTERPRETED_STEPS) would only add to the loading."""
    from .kernel import load_compiled

    load_compiled()


def cmd_threshold(args):
    from .threshold import p_m0

    _many_runs()
    scene = _scene(args)
    p = p_m0(scene, rtol=args.rtol)
    if args.json:
        print(dumps({"p_m0": p}))
        return
    where = "step limit (T -> 0)" if scene.pulse.shape == "step" else f"T = {scene.pulse.period * 1e6:g} us"
    print(f"{scene.title}\n  threshold amplitude p_m0 = {p / 1e9:.4f} GPa at {where}")


def _figure_number(text):
    """``figure N``'s argument (:data:`lumped.figures.FIGURE`; the figures' module, with its plotting
    and result files, imported only when a figure is asked for)."""
    from .figures import FIGURE

    return FIGURE.arg(text)


def cmd_figure(args):
    from .figures import FIGURES, make_figure

    _many_runs()
    numbers = sorted(FIGURES) if args.command == "figures" else [args.number]
    for n in numbers:
        if n not in FIGURES:
            raise InputError(f"figure must be one of {', '.join(map(str, sorted(FIGURES)))} "
                             f"(got {n})")
    from base import outputs  # (what writes files: not imported by a run's start-up)

    outputs.result_dir(args.out, "lumped figures")
    for n in numbers:
        csv, png = make_figure(n, args.out, progress=show_progress(args))
        print(f"figure {n}: {csv} {png}")


# --- design and design-chart: the pulse for a target end density (lumped.design) ------------
#: ``design-chart --points``: periods on the chart.
POINTS = Number("--points", 2, 100_000, integer=True)


def _design_common(p):
    p.add_argument("scene", help="scene file (TOML): geometry, powder, pulse shape and cycles")
    from .amplitude import RTOL
    from .design import MAX_RUNS, MAX_RUNS_OPTION

    p.add_argument("--rtol", type=RTOL.arg, default=1e-6,
                   help="relative tolerance in density, in [1e-12, 0.01) (default 1e-6)")
    p.add_argument("--max-runs", type=MAX_RUNS_OPTION.arg, default=MAX_RUNS, metavar="N",
                   help=f"refuse a search estimated above N lumped runs, each counted by its cost "
                        f"(default {MAX_RUNS:g})")
    p.add_argument("--below-threshold", action="store_true",
                   help="require p_m < p_m0(T): no zero porosity, no elastic impact")


def _periods(text):
    from .design import parse_period

    parts = text.split(",")
    if len(parts) != 2:
        raise InputError(f"a period range is T_MIN,T_MAX, e.g. 1us,1ms (got {text!r})")
    lo, hi = (parse_period(x) for x in parts)
    if not lo < hi:
        raise InputError(f"a period range needs T_MIN < T_MAX (got {text!r})")
    return lo, hi


def cmd_design(args):
    import math

    from .design import amplitude_for, optimal_pulse, parse_density, parse_period

    _many_runs()
    scene = _scene(args)
    rho = parse_density(args.density)
    if args.period == "auto":
        r = optimal_pulse(scene, rho, period_range=_periods(args.period_range), period_rtol=args.period_rtol,
                          rtol=args.rtol, below_threshold=args.below_threshold, max_runs=args.max_runs)
    else:
        T = None if args.period is None else parse_period(args.period)
        r = amplitude_for(scene, rho, period=T, rtol=args.rtol, below_threshold=args.below_threshold)
    from .validity import validity

    v = validity(scene, r.p_m, scene.pulse.period if r.period is None else r.period, ended_by=r.ended_by)
    if args.json:
        print(dumps({**r.summary(), "validity": v.to_dict()}))
        return
    digits = min(12, max(5, 2 - math.floor(math.log10(args.rtol))))  # enough to see the tolerance
    period = "step pulse" if r.period is None else f"T = {r.period * 1e6:.5g} us"
    print(scene.title)
    print(f"  target        {rho / 1e3:.{digits}g} g/cm^3 (relative tolerance {args.rtol:g})")
    print(f"  {'pulse' if r.reachable else 'UNREACHABLE':13s} p_m = {r.p_m / 1e9:.6g} GPa, {period}"
          + ("" if r.period_bracket is None else
             f" (optimum in {r.period_bracket[0] * 1e6:.5g} - {r.period_bracket[1] * 1e6:.5g} us)"))
    if r.scale is not None:  # a trace: p_m is its peak pressure
        print(f"  trace scale   {r.scale:.6g} (the factor on the trace as measured; p_m its peak pressure)")
    print(f"  end density   {r.rho_end / 1e3:.{digits}g} g/cm^3, ended by {r.ended_by}")
    if r.p_m0 is None:
        print("  threshold     none up to the search's largest amplitude (no zero porosity)")
    else:
        state = "below: no zero porosity, no impact" if r.margin > 0 else "at or above: zero porosity, impact"
        print(f"  threshold     p_m0 = {r.p_m0 / 1e9:.6g} GPa at that period, margin {100 * r.margin:.4g} % "
              f"({state})")
    print(f"  evaluations   {r.evaluations} lumped runs")
    print(validity_line(v))
    if not r.reachable or r.ended_by != "rest" or r.at_bound or not r.monotone:
        print(f"  note          {r.message}")


def cmd_design_chart(args):
    import numpy as np

    from .design import parse_density
    from .design_chart import check_cost, check_inputs, check_periods, make_chart

    _many_runs()
    scene = _scene(args)
    densities = [parse_density(x) for x in args.densities.split(",")]
    lo, hi = _periods(args.periods)
    periods = check_periods(scene, np.geomspace(lo, hi, args.points))  # all before anything is written
    check_inputs(scene, densities, args.rtol)
    check_cost(args.points, len(densities), args.rtol, args.max_runs, (lo, hi), scene)
    from base import outputs

    outputs.result_dir(args.out, "lumped design-chart")
    csv_path, png_path = make_chart(scene, densities, args.out, periods=periods,
                                    rtol=args.rtol, below_threshold=args.below_threshold,
                                    progress=show_progress(args), max_runs=args.max_runs)
    print(f"design chart: {csv_path} {png_path}")


def _add_design_commands(sub):
    p = sub.add_parser("design", help="the pulse (amplitude, optionally period) for a target end density")
    _design_common(p)
    p.add_argument("--density", required=True, help="target end density: kg/m^3, or with a unit (3.2g/cm3)")
    p.add_argument("--period", help="'auto' (least amplitude over T) or a period: s, or with a unit (29us); "
                                    "default the scene's")
    p.add_argument("--period-range", default="1us,1ms", help="T_MIN,T_MAX of --period auto (default 1us,1ms)")
    from .design import PERIOD_RTOL_OPTION

    p.add_argument("--period-rtol", type=PERIOD_RTOL_OPTION.arg, default=1e-3,
                   help="relative tolerance of the optimal T, in [1e-5, 0.5) (default 1e-3)")
    add_common(p)
    p.set_defaults(fn=cmd_design)
    p = sub.add_parser("design-chart", help="amplitude needed against the period, per density (CSV, PNG)")
    _design_common(p)
    p.add_argument("--densities", required=True, help="comma-separated densities (kg/m^3, or with units)")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--periods", default="1us,1ms", help="T_MIN,T_MAX of the chart (default 1us,1ms)")
    p.add_argument("--points", type=POINTS.arg, default=61,
                   help="periods on the chart, log-spaced, at least 2 (default 61)")
    add_common(p, json=False)
    p.set_defaults(fn=cmd_design_chart)


def main(argv=None):
    args = build_parser().parse_args(argv)
    return run_command(args.fn, args)


def build_parser():
    """The parser of ``python -m lumped`` and its subcommands."""
    ap = ArgumentParser(prog="python -m lumped", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True, parser_class=ArgumentParser)
    for name, fn, helptext in (("run", cmd_run, "run a scene to its end state"),
                               ("threshold", cmd_threshold,
                                "threshold amplitude p_m0 at the scene's period")):
        p = sub.add_parser(name, help=helptext)
        p.add_argument("scene", help="scene file (TOML)")
        add_common(p)  # --quiet too, as every subcommand (nothing of theirs draws a bar)
        p.set_defaults(fn=fn)
    from .threshold import RTOL, RTOL_MIN

    sub.choices["threshold"].add_argument("--rtol", type=RTOL.arg,
                                          default=1e-4, help=f"relative tolerance, in [{RTOL_MIN:g}, 1)")
    p = sub.add_parser("figure", help="data (CSV) and plot (PNG) of one of the paper's figures")
    p.add_argument("number", type=_figure_number)
    p = sub.add_parser("figures", help="all of the paper's figures")
    for name in ("figure", "figures"):
        sub.choices[name].add_argument("--out", required=True, help="output directory")
        add_common(sub.choices[name], set_=False, json=False)
        sub.choices[name].set_defaults(fn=cmd_figure)
    _add_design_commands(sub)
    return ap
