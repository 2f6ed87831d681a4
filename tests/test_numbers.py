"""Numbers that are not numbers, by class: every number key of every section (the lumped model's,
custom powders' hardening laws, the FE's [fem]), every axis of a sweep spec, every number argument
of the three CLIs and every option of the public functions goes through one checked number reader
(base.checks.Number). TOML dates and times, booleans, strings, lists, integers beyond double
precision, NaN, infinities and values out of the key's range are refused naming the key (a
SceneError, InputError or exit 2 with one line), never a TypeError, OverflowError, math domain
error or a run that goes on."""
import datetime
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from base.checks import Number
from base.errors import InputError
from fem.settings import RANGES as FEM_RANGES
from fem.settings import scene_from_dict
from helpers import ROOT, scene_dict
from lumped.hardening import RANGES as HARDENING_RANGES
from lumped.keys import SceneError

#: every number key of a scene: (dotted key, the scene it is set in)
CUSTOM = {"name": "x", "rho_max": 3660.0, "theta0": 0.5}
TABLES = {
    "saturating": {"kind": "saturating", "tau0_max": 1e9, "Gamma_s": 0.3, "n": 0.87},
    "table": {"kind": "table", "Gamma0": [0.0, 0.5, 1.0], "tau0": [0.0, 5e8, 1e9]},
    "compaction_curve": {"kind": "compaction_curve", "rho": [2000.0, 2500.0], "p": [1e8, 3e8]},
}
#: the pulse shapes a trace's keys are set in (an inline trace)
TRACES = {
    "trace_table": {"shape": "table", "time": [0.0, 1e-5, 2e-5, 3e-5], "pressure": [0.0, 5e8, 1e8, 0.0]},
    "trace_current": {"shape": "current", "time": [0.0, 1e-5, 2e-5, 3e-5], "current": [0.0, 5e5, 2e5, 0.0],
                      "field_per_ampere": 2000.0},
}
KEYS = ([("geometry", k) for k in ("rod_radius", "powder_radius", "shell_radius")]
        + [("powder", k) for k in ("theta0", "E_s", "nu_s")]
        + [("pulse", k) for k in ("amplitude", "period", "cycles", "decrement")]
        + [(shape, k) for shape, t in TRACES.items() for k in (*t, "scale") if k != "shape"]
        + [("fem", k) for k in FEM_RANGES]
        + [("custom", k) for k in ("rho_max",)]
        + [(kind, k) for kind, t in TABLES.items() for k in t if k != "kind"])


def with_value(section, key, value):
    raw = scene_dict()
    if section in ("geometry", "powder", "pulse"):
        raw[section][key] = value
    elif section == "fem":
        raw["fem"] = {key: value}
    elif section == "custom":
        raw["powder"] = {**CUSTOM, key: value, "hardening": dict(TABLES["saturating"])}
    elif section in TRACES:  # a trace's key; a list's element (the second point's: the first time is 0)
        p = dict(TRACES[section])
        p[key] = [p[key][0], value, *p[key][2:]] if isinstance(p.get(key), list) else value
        raw["pulse"] = p
    else:  # a hardening law's key; a list's element
        h = dict(TABLES[section])
        if isinstance(h[key], list):
            first = key in ("Gamma0", "tau0") and value != 0.0
            h[key] = [value, *h[key][1:]] if first else [*h[key][:-1], value]
        else:
            h[key] = value
        raw["powder"] = {**CUSTOM, "hardening": h}
    return raw


NOT_NUMBERS = st.one_of(
    st.dates(), st.times(), st.datetimes(), st.booleans(), st.text(max_size=5), st.just([1.0]), st.just({}),
    st.integers(min_value=10 ** 309, max_value=10 ** 400),
    st.integers(max_value=-(10 ** 309), min_value=-(10 ** 400)),
    st.sampled_from([math.nan, math.inf, -math.inf]),
)
#: numbers that no key takes: beyond every key's range (the largest is 1e15), below every positive
#: key's least value (subnormals), or negative (every key but nu_s and hht_alpha is >= 0; below -1)
OUT_OF_RANGE = st.one_of(st.floats(min_value=1e16, max_value=1e308),
                         st.floats(min_value=-1e308, max_value=-1.01),
                         st.floats(min_value=5e-324, max_value=1e-300))


def refused_naming(section, key, value):
    name = key if section not in ("geometry", "powder", "pulse", "fem") else f"{section}.{key}"
    with pytest.raises(SceneError) as err:
        scene_from_dict(with_value(section, key, value))
    assert name in str(err.value), (section, key, value, str(err.value))
    assert str(err.value).count("\n") == 0


@pytest.mark.parametrize("section,key", KEYS, ids=[f"{s}.{k}" for s, k in KEYS])
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(value=NOT_NUMBERS)
def test_what_is_not_a_number_is_refused_naming_the_key(section, key, value):
    refused_naming(section, key, value)


#: keys whose range reaches down to 0 (a subnormal may be read as given, or refused by a rule that
#: joins keys, naming the key)
ALLOWED_AT_EXTREMES = {("fem", "dt"), ("fem", "t_max"), ("fem", "viscosity_linear"),
                       ("fem", "viscosity_quadratic"), ("geometry", "rod_radius"), ("fem", "rest_tol"),
                       ("powder", "nu_s"), ("table", "Gamma0"), ("table", "tau0"), ("fem", "cfl"),
                       ("compaction_curve", "rho"), ("compaction_curve", "p"),
                       ("trace_table", "time"), ("trace_current", "time"), ("trace_table", "pressure"),
                       ("trace_current", "current")}


@pytest.mark.parametrize("section,key", KEYS, ids=[f"{s}.{k}" for s, k in KEYS])
@settings(max_examples=25, deadline=None)
@given(value=OUT_OF_RANGE)
def test_numbers_out_of_every_range_are_refused_or_read_as_given(section, key, value):
    """A number outside every range is refused naming the key; the few keys whose range reaches a
    subnormal (a step, a cap, a tolerance, a viscosity, no rod) take it as given, and the scene is
    valid (its estimate, not its reader, bounds the run)."""
    if value < 1e-299 and (section, key) in ALLOWED_AT_EXTREMES:
        try:
            scene_from_dict(with_value(section, key, value))
        except SceneError as err:
            assert key in str(err)
        return
    refused_naming(section, key, value)


def test_every_number_key_is_in_the_property_tests():
    from fem.settings import SCENE_KEYS
    from lumped.sections import HARDENING_KEYS

    numbers = {f"{s}.{k}" for s, ks in SCENE_KEYS.items() for k in ks
               if k not in ("name", "hardening", "shape", "integrator", "file", "sha256")}
    tested = {f"{s}.{k}" for s, k in KEYS if s in ("geometry", "powder", "pulse", "fem")}
    tested |= {f"pulse.{k}" for s, k in KEYS if s in TRACES}
    assert numbers - tested == {"powder.rho_max"}  # tested with a custom powder ("custom")
    assert set(HARDENING_RANGES) == {k for ks in HARDENING_KEYS.values() for k in ks} - {"kind"}


@pytest.mark.parametrize("text", ["pulse.amplitude=1979-05-27", "pulse.period=2024-01-01T00:00:00",
                                  "pulse.period=07:32:00", "pulse.amplitude=1" + "0" * 400,
                                  "pulse.amplitude=1e-320", "pulse.period=5e-324", "fem.t_max=1e300",
                                  "powder.hardening.tau0_max=1e300",
                                  "geometry.rod_radius=0.009999999999999998",
                                  "pulse.amplitude=nan", "pulse.cycles=inf", ".amplitude=1e9", "pulse.=1",
                                  "pulse..amplitude=1"])
@pytest.mark.parametrize("cli", ["lumped", "fem"])
def test_set_values_are_read_by_the_same_reader(cli, text, capsys):
    import importlib

    if cli == "lumped" and text.startswith("fem."):
        return  # the lumped CLI passes the sections it does not read through (docs/scenes.md)
    main = importlib.import_module(f"{cli}.cli").main
    command = "run" if cli == "lumped" else "refine"
    code = main([command, str(ROOT / "scenes" / "default.toml"), "--set", text])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and err.startswith("error: "), err
    assert text.split("=")[0].strip(".") in err or "empty name" in err, err


def test_a_sweep_axis_of_dates_or_nan_is_refused_before_anything_is_written(tmp_path, capsys):
    from comparisons.cli import main

    for axis in ("[nan, 5e8]", "[2024-01-01, 1979-05-27]", "{values = [inf], unit = \"GPa\"}",
                 "[" + "1" * 400 + ", 5e8]", "[[1.0, nan]]"):
        spec = tmp_path / "s.toml"
        spec.write_text(f'base = "{ROOT / "scenes" / "default.toml"}"\n[axes]\n"pulse.amplitude" = {axis}\n')
        assert main(["sweep", str(spec), "--store", str(tmp_path / "s.sqlite")]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "pulse.amplitude" in err, (axis, err)
        assert not (tmp_path / "s.sqlite").exists()


def _subcommands():
    import argparse

    import comparisons.cli
    import fem.cli
    import lumped.cli

    for cli, parser in (("lumped", lumped.cli.build_parser()), ("fem", fem.cli.build_parser()),
                        ("comparisons", comparisons.cli.build_parser())):
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        for name, p in sub.choices.items():
            yield cli, name, p


SUBCOMMANDS = list(_subcommands())


@pytest.mark.parametrize("cli,name,parser", SUBCOMMANDS, ids=[f"{c} {n}" for c, n, _ in SUBCOMMANDS])
def test_every_subcommand_takes_quiet_and_its_number_arguments_are_checked(cli, name, parser):
    """docs: every subcommand takes --quiet (lumped run and threshold refused it); every argument
    that takes a number refuses NaN, infinity, 1e400 and a date with one line naming it."""
    options = {s for a in parser._actions for s in a.option_strings}
    assert "--quiet" in options
    for action in parser._actions:
        check = getattr(action.type, "__self__", None)
        if not isinstance(check, Number) or not action.option_strings:
            continue  # not a number, or a positional one (FIGURE: tests/lumped/test_cli.py)
        for text in ("nan", "-inf", "1e400", "2024-01-01"):
            if check.inf_ok and text == "1e400":
                continue  # a limit: inf lifts it
            with pytest.raises(SystemExit) as exit_:
                parser.parse_args([*_required(parser), action.option_strings[0], text])
            assert exit_.value.code == 2


def _required(parser):
    """Placeholders for the positional and required arguments of ``parser``."""
    out = []
    for a in parser._actions:
        if not a.option_strings and a.dest not in ("help",) and a.nargs != "?":
            out.append("1")
        elif a.required:
            out += [a.option_strings[0], "1"]
    return out


def test_no_number_argument_is_read_by_a_bare_int_or_float():
    bare = [(c, n, a.dest) for c, n, p in SUBCOMMANDS for a in p._actions if a.type in (int, float)]
    assert bare == [("fem", "render", "fps")] or bare == [], bare  # render's own checker: fem.render


@pytest.mark.parametrize("call", [
    "solve(s, rtol=math.inf)", "solve(s, rtol=0)", "solve(s, rtol=math.nan)", "solve(s, rtol=-1e-6)",
    "solve(s, rtol=10)", "solve(s, max_steps=0)", "solve(s, creep_fraction=2)", "solve(s, theta_switch=0.5)",
    "solve(s, max_periods=-1)", "solve(s, rtl=1e-6)", "Prepared(s).summary(s.pulse.load(math.nan, T))",
    "Prepared(s).summary(s.pulse.load(p, math.inf))", "Prepared(s).summary(s.pulse.load(5e13, T))",
    "Prepared(s).result(s.pulse.load(p, 1e-300))", "Prepared(s).run(s.pulse.load()._replace(p_m=-1.0))",
    "Prepared(s).validity(s.pulse.load(p, datetime.date(2024, 1, 1)))",
    "p_m0(s, rtol=math.nan)", "p_m0(s, T=-1)", "p_m0(s, guess=math.inf)", "p_m0(s, p_max=1e300)",
    "p_m0(s, step=1.0)", "amplitude_for(s, 3000.0, rtol=0)", "amplitude_for(s, 3000.0, period=math.nan)",
    "amplitude_for(s, 10 ** 400)", "amplitude_for(s, 3000.0, p_max=-1)",
    "optimal_pulse(s, 3000.0, period_rtol=1e-300)", "optimal_pulse(s, 3000.0, n_scan=math.inf)",
    "optimal_pulse(s, 3000.0, period_range=(1e-6, math.nan))", "optimal_pulse(s, 3000.0, max_runs=0)",
    "chart_data(s, [3000.0], [1e-6, math.nan])", "chart_data(s, [datetime.date(2024, 1, 1)], [1e-6, 1e-5])",
    "check_cost(61, 1, 1e-6, max_runs=math.nan)", "figure_data(7)", "figure_data(math.nan)",
    "fem.prepare(s, max_steps=math.nan)", "fem.run(s, max_memory=-1)", "fem.run(s, max_output=0)",
    "refinement_study(s, levels=0)", "refinement_study(s, levels=math.inf)",
    "crosscheck(s, levels=1)", "crosscheck(s, finest=math.nan)",
    "fe_design(s, 3000.0, tol=math.nan)", "fe_design(s, 3000.0, max_runs=2)",
    "fe_design(s, 3000.0, workers=0)",
    "fe_design(s, math.inf)",
])
def test_the_python_api_refuses_what_the_cli_refuses(call):
    """The Python API is as strict as the CLI: each option read by the same Number, an InputError
    naming the argument (solve(rtol=inf) returned a density)."""
    import comparisons.crosscheck.study as crosscheck_study
    import comparisons.design.study as design_study
    import fem
    import fem.refine
    import lumped.design
    import lumped.design_chart
    import lumped.figures
    import lumped.solver
    import lumped.threshold
    from helpers import make_fem_scene

    s = make_fem_scene()
    names = {"math": math, "datetime": datetime, "fem": fem, "s": s, "p": s.pulse.amplitude,
             "T": s.pulse.period,
             "solve": lumped.solver.solve, "Prepared": lumped.solver.Prepared, "p_m0": lumped.threshold.p_m0,
             "amplitude_for": lumped.design.amplitude_for, "optimal_pulse": lumped.design.optimal_pulse,
             "chart_data": lumped.design_chart.chart_data, "check_cost": lumped.design_chart.check_cost,
             "figure_data": lumped.figures.figure_data, "refinement_study": fem.refine.refinement_study,
             "crosscheck": crosscheck_study.crosscheck, "fe_design": design_study.fe_design}
    with pytest.raises(InputError) as err:
        eval(call, names)
    assert str(err.value).count("\n") == 0
