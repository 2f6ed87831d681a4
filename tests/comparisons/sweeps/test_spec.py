"""Sweep specs: axis forms and values, the product, and bad input refused with clear messages."""
import json

import pytest

from comparisons.cli import main
from comparisons.sweeps.spec import SpecError, load_spec, spec_from_dict
from sweep_fake import ROOT, cli

BASE = str(ROOT / "scenes" / "default.toml")


def spec(axes, **top):
    return spec_from_dict({"base": BASE, "axes": axes, **top}, path="t.toml")


def values(axes):
    return {a.key: a.values for a in spec(axes).axes}


def test_linspace_logspace_lists_and_units():
    v = values({
        "pulse.amplitude": {"linspace": [0.2, 1.0, 5], "unit": "GPa"},
        "pulse.period": {"logspace": [-6, -4, 3]},
        "geometry.rod_radius": [0.0, 1e-3],
        "geometry.shell_radius": {"values": [10, 11.5], "unit": "mm"},
        "fem.elements_powder": {"linspace": [100, 400, 4]},
        "powder.name": ["AM", "alpha-AM"],
    })
    assert v["pulse.amplitude"] == (0.2e9, 0.4e9, 0.6e9, 0.8e9, 1.0e9)
    assert v["pulse.period"] == (1e-6, 1e-5, 1e-4)  # exact decades, no 1.0000000000000002e-06
    assert v["geometry.rod_radius"] == (0.0, 1e-3)
    assert v["geometry.shell_radius"] == (10e-3, 11.5e-3)
    assert v["fem.elements_powder"] == (100.0, 200.0, 300.0, 400.0)
    assert v["powder.name"] == ("AM", "alpha-AM")
    # logspace exponents are of the value in the unit given
    assert values({"pulse.period": {"logspace": [1, 2, 2], "unit": "us"}})["pulse.period"] == (1e-5, 1e-4)
    assert values({"pulse.period": {"linspace": [5e-6, 5e-6, 1]}})["pulse.period"] == (5e-6,)


def test_nested_axes_tables_equal_dotted_keys():
    nested = spec({"pulse": {"period": [1e-5, 2e-5]}, "powder": {"hardening": {"n": [0.8, 0.9]}}})
    dotted = spec({"pulse.period": [1e-5, 2e-5], "powder.hardening.n": [0.8, 0.9]})
    assert nested.axes == dotted.axes


def test_product_count_order_and_case_keys():
    s = spec({"pulse.amplitude": {"linspace": [0.2, 0.6, 3], "unit": "GPa"},
              "pulse.period": {"values": [20, 30], "unit": "us"},
              "powder.name": ["AM", "alpha-AM"]})
    cases = s.cases()
    assert s.n_cases == len(cases) == 12
    assert len({c.key for c in cases}) == 12
    assert [c.index for c in cases] == list(range(12))
    assert cases[0].axes == {"pulse.amplitude": 0.2e9, "pulse.period": 20e-6, "powder.name": "AM"}
    assert cases[1].axes["powder.name"] == "alpha-AM"  # last axis fastest
    assert cases[2].axes["pulse.period"] == 30e-6
    # the key is canonical JSON of the axis values, the scene is the base with the axes set
    assert json.loads(cases[5].key) == cases[5].axes
    assert cases[5].scene.pulse.amplitude == cases[5].axes["pulse.amplitude"]
    assert cases[1].scene.powder.rho_max != cases[0].scene.powder.rho_max  # powder.name selects a powder
    assert len({c.scene_hash for c in cases}) == 12
    # the same spec read again gives the same keys and hashes (what resuming relies on)
    assert [(c.key, c.scene_hash) for c in cases] == [(c.key, c.scene_hash) for c in s.cases()]
    assert spec({}).n_cases == 1  # no axes: the base scene alone


def test_base_file_inline_scene_and_set_overrides(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "default.toml").write_text((ROOT / "scenes" / "default.toml").read_text())
    f = tmp_path / "sub" / "s.toml"
    f.write_text('base = "../default.toml"\n[scene.pulse]\nperiod = 21e-6\n[axes]\n"pulse.amplitude" = '
                 '[1e9]\n')
    s = load_spec(f)
    (case,) = s.cases()
    assert case.scene.pulse.period == 21e-6 and case.scene.geometry.rod_radius == 1e-3
    s2 = load_spec(f, {"geometry.rod_radius": 2e-3})
    assert s2.cases()[0].scene.geometry.rod_radius == 2e-3
    assert s2.cases()[0].scene_hash != case.scene_hash
    inline = spec_from_dict({"scene": {"geometry": {"powder_radius": 0.01}, "powder": {"name": "AM"},
                                       "pulse": {"amplitude": 1e9}}, "axes": {"pulse.period": [1e-5]}})
    assert inline.cases()[0].scene.pulse.period == 1e-5


def test_a_trace_is_read_relative_to_the_scene_file_that_names_it(tmp_path):
    """A base scene in another directory naming ``pulse.file = "trace.csv"`` reads the trace beside
    itself (it was looked for beside the spec); an inline ``[scene.pulse]`` file is the spec's own."""
    (tmp_path / "scenes").mkdir()
    (tmp_path / "specs").mkdir()
    (tmp_path / "scenes" / "trace.csv").write_text("t [us], p [MPa]\n0, 0\n10, 300\n20, 0\n")
    (tmp_path / "specs" / "own.csv").write_text("t [us], p [MPa]\n0, 0\n5, 300\n10, 0\n")
    (tmp_path / "scenes" / "s.toml").write_text((ROOT / "scenes" / "default.toml").read_text().replace(
        'shape = "sin2"', 'shape = "table"\nfile = "trace.csv"').replace("amplitude = 0.5e9\n", ""))
    f = tmp_path / "specs" / "spec.toml"
    f.write_text('base = "../scenes/s.toml"\n[axes]\n"pulse.scale" = [1.0, 1.1]\n')
    cases = load_spec(f).cases()
    assert [c.error for c in cases] == [None, None]
    trace = cases[0].scene.pulse.trace
    assert trace.file == str(tmp_path / "scenes" / "trace.csv") and trace.time[-1] == pytest.approx(20e-6)
    f.write_text('base = "../scenes/s.toml"\n[scene.pulse]\nfile = "own.csv"\n[axes]\n'
                 '"pulse.scale" = [1.0]\n')
    (case,) = load_spec(f).cases()
    assert case.error is None and case.scene.pulse.trace.time[-1] == pytest.approx(10e-6)


def test_invalid_combination_is_a_failed_case_not_a_spec_error():
    cases = spec({"geometry.rod_radius": {"values": [1, 10], "unit": "mm"}}).cases()
    assert cases[0].error is None
    assert "rod_radius" in cases[1].error and cases[1].scene is None
    assert cases[1].scene_hash.startswith("raw-")


@pytest.mark.parametrize("axes, message", [
    ({"pulse.perod": [1e-5]}, "unknown scene key 'pulse.perod' (did you mean 'pulse.period'?)"),
    ({"pulsee": {"period": [1]}}, "unknown scene key 'pulsee'"),
    ({"pulse.period": {"linspace": [1e-6, 1e-5]}},
     "axis 'pulse.period': linspace needs [start, stop, count]"),
    ({"pulse.period": {"logspace": [-6, -5, 0]}}, "count a whole number >= 1"),
    ({"pulse.period": {"logspace": [-6, -5, 2.5]}}, "count a whole number >= 1"),
    ({"pulse.period": {"linspace": ["a", 1, 3]}}, "'pulse.period' linspace start must be a number (got 'a')"),
    ({"pulse.period": {"linspace": [float("inf"), 1, 3]}}, "'pulse.period' linspace start must be finite"),
    ({"pulse.period": {"values": [1, 2, 1], "unit": "us"}}, "axis 'pulse.period' gives the value 1e-06 twice "
                                                            "(positions 1 and 3)"),
    ({"pulse.amplitude": {"values": [0.5, 0.5000000000000001], "unit": "GPa"}},
     "gives the value 500000000.0 twice"),  # equal once in SI (15 digits)
    ({"pulse.period": {"linspace": [1e-5, 1e-5, 3]}}, "gives the value 1e-05 twice"),
    ({"powder.name": ["AM", "alpha-AM", "AM"]}, "axis 'powder.name' gives the value 'AM' twice"),
    ({"pulse.period": {"linspce": [1, 2, 3]}},
     "axis 'pulse.period' needs exactly one of linspace, logspace, values"),
    ({"pulse.period": {"linspace": [1, 2, 3], "values": [1]}}, "needs exactly one of"),
    ({"pulse.period": []}, "axis 'pulse.period': values must be a non-empty list"),
    ({"pulse.period": 1e-5}, "axis 'pulse.period' must be a list or a table"),
    ({"pulse.period": {"values": [1], "unit": "mm"}}, "unit must be one of s, ms, us, ns (a time; got 'mm')"),
    ({"powder.rho_max": {"values": [1], "unit": "g/cm3"}}, None),  # the caret may be left out
    ({"powder.theta0": {"values": [0.5], "unit": "mm"}}, "axis 'powder.theta0' takes no unit"),
    ({"pulse.period": {"logspace": [-6, 400, 3]}}, "overflows"),
    # refused before the grid is allocated (8 TB)
    ({"pulse.period": {"linspace": [1, 2, 1e12]}},
     "linspace of 1,000,000,000,000 values, more than the limit"),
    ({"pulse.period": [1e-5], "pulse": {"period": [2e-5]}}, "axis 'pulse.period' is given twice"),
])
def test_bad_axes_are_refused_naming_the_key(axes, message):
    if message is None:
        assert spec(axes).axes[0].values == (1e3,)
        return
    with pytest.raises(SpecError) as err:
        spec(axes)
    assert message in str(err.value)
    assert str(err.value).startswith("spec 't.toml'")


@pytest.mark.parametrize("data, message", [
    ({"base": BASE, "axis": {}}, "unknown key 'axis' (did you mean 'axes'?)"),
    ({"axes": {}}, "no scene: give 'base'"),
    ({"base": "nowhere.toml", "axes": {}}, "base scene file 'nowhere.toml' not found"),
    ({"base": BASE, "scene": {"pulse": {"amplitud": 1}}}, "[scene]: unknown scene key 'pulse.amplitud'"),
    ({"base": BASE, "axes": [1]}, "'axes' must be a table"),
    ({"base": BASE, "model": 3}, "'model' must be a string"),
])
def test_bad_spec_files_are_refused(data, message):
    with pytest.raises(SpecError, match=None) as err:
        spec_from_dict(data, path="t.toml")
    assert message in str(err.value)


def test_unreadable_specs(tmp_path):
    with pytest.raises(SpecError, match="spec file '.*missing.toml' not found"):
        load_spec(tmp_path / "missing.toml")
    (tmp_path / "bad.toml").write_text("axes = [")
    with pytest.raises(SpecError, match="is not valid TOML"):
        load_spec(tmp_path / "bad.toml")
    with pytest.raises(SpecError, match="--set: unknown scene key 'pulse.x'"):
        load_spec(ROOT / "scenes" / "sweeps" / "fig2_am.toml", {"pulse.x": 1})


def test_set_on_an_axis_key_is_refused(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(f'base = "{BASE}"\n[axes]\n"pulse.amplitude" = [1e9, 2e9]\n'
                 f'"powder.hardening.n" = [0.8, 0.9]\n')
    for key in ("pulse.amplitude", "powder.hardening"):  # the axis itself, or a table holding one
        with pytest.raises(SpecError, match=f"--set {key}: '(pulse.amplitude|powder.hardening.n)' is an ax"):
            load_spec(f, {key: 1e9})
    assert load_spec(f, {"pulse.period": 1e-5}).base["pulse"]["period"] == 1e-5  # other keys: fine
    res = cli("sweep", f, "--store", tmp_path / "x.sqlite", "--set", "pulse.amplitude=3e9", "--dry-run")
    assert res.returncode == 2 and "is an axis" in res.stderr and not (tmp_path / "x.sqlite").exists()


def test_cases_are_counted_from_the_axes_and_streamed():
    big = spec({"pulse.amplitude": {"linspace": [1, 2, 1000]}, "pulse.period": {"linspace": [1, 2, 1000]},
                "geometry.rod_radius": {"linspace": [0, 0.99e-3, 100]}})
    assert big.n_cases == 10 ** 8  # nothing built
    with pytest.raises(SpecError, match="has 100,000,000 cases \\(1000 x 1000 x 100\\), more than the "
                                        "limit of 1,000,000; .* --max-cases"):
        big.check_size()
    big.check_size(10 ** 8)
    it = big.iter_cases()
    first = [next(it) for _ in range(3)]
    assert [c.index for c in first] == [0, 1, 2]
    assert [c.axes["geometry.rod_radius"] for c in first] == [0.0, 1e-5, 2e-5]  # last axis fastest


def test_grouped_order_has_the_same_cases_and_indices():
    s = spec({"pulse.amplitude": [1e9, 2e9], "powder.name": ["AM", "alpha-AM"],
              "pulse.period": [1e-5, 2e-5, 3e-5]})
    by_spec = {c.index: c.key for c in s.iter_cases()}
    grouped = list(s.iter_cases(inner=("pulse.amplitude", "pulse.period")))
    assert {c.index: c.key for c in grouped} == by_spec
    names = [c.axes["powder.name"] for c in grouped]
    assert names == ["AM"] * 6 + ["alpha-AM"] * 6  # the pulse axes vary fastest


def test_example_specs_load():
    for path in sorted((ROOT / "scenes" / "sweeps").glob("*.toml")):
        s = load_spec(path)
        cases = s.cases()
        assert len(cases) == s.n_cases > 1
        assert all(c.error is None for c in cases), path


@pytest.mark.parametrize("args, message", [
    (["sweep", "nowhere.toml"], "error: spec file 'nowhere.toml' not found"),
    (["sweep", "BAD_AXIS"], "unknown scene key 'pulse.perod'"),
    (["sweep", "BAD_FORM"], "axis 'pulse.period': logspace needs [start, stop, count]"),
    (["sweep", "GOOD", "--model", "lumpd"],
     "error: unknown model 'lumpd' (did you mean 'lumped'?); choose one of lumped, fem"),
    (["sweep", "GOOD", "--workers", "0"], "error: argument --workers: must be a whole number >= 1"),
    (["sweep", "GOOD", "--workers", "100000"], "error: --workers 100000 is more than 8 per CPU"),
    (["sweep", "GOOD", "--max-cases", "0"], "error: argument --max-cases: must be a whole number >= 1"),
    (["sweep", "GOOD", "--set", "pulse.x=1"], "unknown scene key 'pulse.x'"),
    (["sweep", "GOOD", "--store", "NOT_A_DB"], "is a file that is not an SQLite store"),
    (["sweep", "GOOD", "--store", "/nonexistent/dir/s.sqlite"],
     "directory '/nonexistent/dir' does not exist"),
    (["sweep-export", "missing.sqlite", "--csv", "o.csv"], "error: store 'missing.sqlite' not found"),
    (["sweep", "GOOD", "--set", "pulse.period=-1"],
     "every case is an invalid scene (first: {\"pulse.amplitude\": "
     "500000000.0}): scene key 'pulse.period' must be > 0"),
    (["sweep"], "error: the following arguments are required: spec"),
])
def test_cli_bad_input_one_message_exit_2(tmp_path, capsys, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "GOOD").write_text(f'base = "{BASE}"\n[axes]\n"pulse.amplitude" = [5e8]\n')
    (tmp_path / "BAD_AXIS").write_text(f'base = "{BASE}"\n[axes]\n"pulse.perod" = [1e-5]\n')
    (tmp_path / "BAD_FORM").write_text(f'base = "{BASE}"\n[axes]\n"pulse.period" = {{logspace = [-6, -5]}}\n')
    (tmp_path / "NOT_A_DB").write_text("this is not sqlite " * 100)
    if args[0] == "sweep" and "--store" not in args and len(args) > 1:
        args = args + ["--store", "s.sqlite"]
    with pytest.raises(SystemExit) as exit_:
        raise SystemExit(main(args))
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert message in err
    assert "Traceback" not in err


def test_cli_bad_input_in_a_real_process_has_no_traceback(tmp_path):
    (tmp_path / "s.toml").write_text(f'base = "{BASE}"\n[axes]\n"pulse.perod" = [1e-5]\n')
    res = cli("sweep", tmp_path / "s.toml", "--store", tmp_path / "s.sqlite")
    assert res.returncode == 2
    assert res.stderr.startswith("error: spec") and "Traceback" not in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "s.sqlite").exists()


TABLE = {"shape": "table", "time": [0.0, 5e-6, 15e-6, 29e-6], "pressure": [0.0, 0.4e9, 0.3e9, 0.0]}



def test_pulse_decrement_and_scale_axes():
    """``pulse.decrement`` (a damped train's) and ``pulse.scale`` (a trace's factor) are axes like
    any key: dimensionless (a unit refused), a value out of the key's range a failed case naming it
    (decrement 0 or above 1; a scale where the trace has an amplitude, or on sin2); the valid cases
    run by the lumped model, batched as one by one: the density falls with the decrement and rises
    with the scale, a scale of 2 on a current trace is the trace at 4 times its peak pressure; a
    trace file beside the base scene (not the spec) is found."""
    from comparisons.sweeps import registry

    cases = spec({"pulse.decrement": [1.0, 0.9, 0.5, 0.0, 1.5]}).cases()
    assert [c.error is None for c in cases] == [True, True, True, False, False]
    assert all("pulse.decrement" in c.error for c in cases[3:])
    with pytest.raises(SpecError, match="axis 'pulse.decrement' takes no unit"):
        spec({"pulse.decrement": {"values": [0.5], "unit": "GPa"}})
    with pytest.raises(SpecError, match="axis 'pulse.scale' takes no unit"):
        spec({"pulse.scale": {"values": [0.5], "unit": "MPa"}})
    batch = registry.lumped_model.batch()
    rho = [batch(c.scene)["rho_end"] for c in cases[:3]]
    assert rho == [registry.lumped_model(c.scene)["rho_end"] for c in cases[:3]]
    assert rho[0] > rho[1] > rho[2]
    rlc = str(ROOT / "scenes" / "rlc.toml")  # a current trace without an amplitude: its own peak
    table = spec({"pulse.scale": [0.5, 1.0, 2.0]}, base=rlc).cases()
    assert all(c.error is None for c in table)
    peak = table[1].scene.pulse.amplitude
    # a current trace's scale is on the current: its pressure by scale^2
    assert [c.scene.pulse.amplitude for c in table] == pytest.approx([0.25 * peak, peak, 4 * peak], rel=1e-12)
    rho = [batch(c.scene)["rho_end"] for c in table]
    assert rho[0] < rho[1] < rho[2]
    twice = spec({"pulse.amplitude": [4 * peak]}, base=rlc).cases()[0].scene
    assert registry.lumped_model(twice)["rho_end"] == pytest.approx(rho[2], rel=1e-12)
    # over the default scene's amplitude, a table's scale is the one of two given: a failed case
    bad = spec({"pulse.scale": [2.0]}, scene={"pulse": TABLE}).cases()[0]
    assert "'pulse.amplitude' and 'pulse.scale' both given" in bad.error
    assert "scale" in spec({"pulse.scale": [2.0]}).cases()[0].error  # sin2 has no scale
    assert "decrement" in spec({"pulse.decrement": [0.5]}, base=rlc).cases()[0].error  # a trace has none
