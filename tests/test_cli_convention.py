"""One CLI convention for ``lumped``, ``fem`` and ``comparisons`` (base.cli): a test per
point, across the three CLIs."""
import argparse
import json
import re
import sys

import pytest

from base.summary import SUMMARY_KEYS
from helpers import ROOT

SMALL = ["--set", "fem.elements_powder=20", "--set", "fem.elements_shell=3", "--set", "fem.t_max=60e-6"]


def _main(cli):
    if cli == "lumped":
        from lumped.cli import main
    elif cli == "fem":
        from fem.cli import main
    else:
        from comparisons.cli import main
    return main


def call(capsys, cli, *args):
    """Run a CLI in-process; returns (exit code, stdout, stderr). argparse's exits count too."""
    try:
        code = _main(cli)(list(args))
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def one_error_line(err, *words):
    assert err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err, err
    for w in words:
        assert w in err, (w, err)


@pytest.fixture(autouse=True)
def _cwd(monkeypatch):
    monkeypatch.chdir(ROOT)


@pytest.mark.parametrize("cli,args,words", [
    ("lumped", ["run", "scenes/default.toml", "--set", "pulse.amplitude=-1"], ["pulse.amplitude", "1000 Pa"]),
    ("lumped", ["threshold", "scenes/default.toml", "--set", "pulse.shap=1"], ["pulse.shap", "shape"]),
    ("fem", ["run", "scenes/default.toml", "--set", "fem.cfl=2"], ["fem.cfl", "(0, 1]"]),
    ("fem", ["refine", "scenes/missing.toml"], ["missing.toml"]),
    ("comparisons", ["sweep", "scenes/missing.toml", "--store", "/tmp/x.sqlite", "--dry-run"],
     ["missing.toml"]),
])
def test_bad_input_exits_2_with_one_line_naming_the_key(capsys, cli, args, words):
    code, _, err = call(capsys, cli, *args)
    assert code == 2
    one_error_line(err, *words)


@pytest.mark.parametrize("cli,args,words", [
    ("lumped", ["threshold", "scenes/default.toml", "--rtol", "1e-16"], ["--rtol", "[1e-12, 1)"]),
    ("lumped", ["run"], ["scene"]),
    ("lumped", ["figure", "x", "--out", "/tmp"], ["number"]),
    ("fem", ["refine", "scenes/default.toml", "--levels", "0"], ["--levels", ">= 1"]),
    ("fem", ["run", "scenes/default.toml", "--max-steps", "-3"], ["--max-steps", "> 0"]),
    ("fem", ["nonsense"], ["nonsense"]),
    ("comparisons", ["sweep-export", "x.sqlite"], ["--csv"]),
])
def test_argument_errors_exit_2_with_one_line(capsys, cli, args, words):
    code, _, err = call(capsys, cli, *args)
    assert code == 2
    one_error_line(err, *words)


def test_output_path_errors_exit_2(capsys, tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    for out in (f, f / "sub"):
        code, _, err = call(capsys, "lumped", "figure", "2", "--out", str(out), "--quiet")
        assert code == 2
        one_error_line(err, "--out", str(out))
    code, _, err = call(capsys, "fem", "run", "scenes/default.toml", *SMALL, "--out", str(f / "sub"))
    assert code == 2
    one_error_line(err, "--out")


def test_a_result_is_not_bad_input_a_failed_run_exits_1(capsys, monkeypatch):
    """A threshold search whose runs end by the time cap has no answer: exit 1 naming the case
    (it used to be exit 2 with every ValueError). A failed FE run: exit 1 naming time and element."""
    import lumped.threshold as th
    from lumped.solver import Prepared

    monkeypatch.setattr(th, "Prepared", lambda scene: Prepared(scene, max_steps=5))
    code, out, err = call(capsys, "lumped", "threshold", "scenes/default.toml")
    assert code == 1 and out == ""
    one_error_line(err, "time cap", "p_m = ", "T = ")
    for sub in (["run"], ["refine", "--levels", "1"]):  # refine let it escape as a traceback
        code, _, err = call(capsys, "fem", *sub, "scenes/default.toml", "--set", "fem.elastic_scale=1e-6",
                           "--set", "pulse.cycles=1")  # endless: refused (the soft shell echoes)
        assert code == 1
        one_error_line(err.splitlines()[0] + "\n", "FE run failed at t = ", "element")
        assert "Traceback" not in err


@pytest.mark.parametrize("cli,sub,options", [
    ("lumped", "run", ["--set", "--json"]),
    ("lumped", "threshold", ["--set", "--json"]),
    ("lumped", "figure", ["--out", "--quiet"]),
    ("lumped", "figures", ["--out", "--quiet"]),
    ("fem", "run", ["--set", "--json", "--out", "--quiet"]),
    ("fem", "refine", ["--set", "--json", "--quiet"]),
    ("fem", "render", ["--out", "--quiet"]),
    ("comparisons", "sweep", ["--set"]),
])
def test_same_option_names_for_the_same_things(capsys, cli, sub, options):
    code, out, _ = call(capsys, cli, sub, "--help")
    assert code == 0
    for opt in options:
        assert f"{opt} " in out or f"{opt}\n" in out or f"{opt}," in out, (opt, out)


def test_both_models_report_the_common_json_core(capsys):
    code, out, _ = call(capsys, "lumped", "run", "scenes/default.toml", "--json")
    assert code == 0
    lumped = json.loads(out)
    code, out, _ = call(capsys, "fem", "run", "scenes/default.toml", *SMALL, "--json")
    assert code == 0
    fe = json.loads(out)
    # the shared core is what both summaries have in common, and what docs/guarantees.md names
    assert set(lumped) & set(fe) == set(SUMMARY_KEYS)
    doc = (ROOT / "docs" / "guarantees.md").read_text()
    shared = doc[doc.index("summaries\nshare "):doc.index("(`base.summary.SUMMARY_KEYS`")]
    assert tuple(re.findall(r"`(\w+)`", shared)) == SUMMARY_KEYS
    for d in (lumped, fe):
        assert set(SUMMARY_KEYS) <= set(d)
        assert isinstance(d["reached_zero"], bool) and isinstance(d["ended_by"], str)
        assert 0.0 <= d["theta_end"] < 1.0 and d["t_end"] > 0.0 and 0.0 < d["t_compacted"] <= d["t_end"]
    # the same physics: the FE's unloaded end density within 10 % of the lumped model's
    assert fe["rho_end"] == pytest.approx(lumped["rho_end"], rel=0.1)


def test_interrupted_exit_code(capsys, monkeypatch):
    """Ctrl-C is exit 130 with one line (real signals: tests/lumped/test_robust.py
    test_ctrl_c_and_sigterm_stop_a_long_run_promptly, tests/fem/test_robust.py
    test_ctrl_c_and_sigterm_leave_a_readable_interrupted_result)."""
    import lumped.cli as lc

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(lc, "cmd_run", interrupted)
    code, _, err = call(capsys, "lumped", "run", "scenes/default.toml")
    assert code == 130 and err == "interrupted\n"


def test_progress_bars_on_a_terminal_only_never_with_quiet_or_json(monkeypatch, capsys):
    from base.progress import progress_bar, show_progress

    args = argparse.Namespace(quiet=False, json=False)
    monkeypatch.setattr(sys.stderr, "isatty", lambda: False)
    assert not show_progress(args)  # a pipe or a file: no bar
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    assert show_progress(args)
    assert not show_progress(argparse.Namespace(quiet=True, json=False))
    assert not show_progress(argparse.Namespace(quiet=False, json=True))
    assert list(progress_bar(range(3), desc="x", enabled=False)) == [0, 1, 2]
    with progress_bar(total=2, desc="drawn", enabled=True) as bar:
        bar.update(2)
    out, err = capsys.readouterr()
    assert out == "" and "drawn" in err and "x:" not in err  # to stderr, and only when enabled


def test_no_progress_bar_off_a_terminal_and_none_after_the_last_line(monkeypatch, capsys):
    """One factory (progress_bar): a caller's progress=True into a pipe draws nothing; a bar an
    interruption or an error left open is cleared before the command's last line."""
    from base.cli import run_command
    from base.errors import InputError, RunFailed
    from base.progress import progress_bar

    monkeypatch.setattr(sys.stderr, "isatty", lambda: False)
    with progress_bar(total=3, desc="piped", enabled=True) as bar:
        bar.update(3)
    assert capsys.readouterr().err == ""
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    for exc, code, last in ((KeyboardInterrupt, 130, "interrupted\n"),
                            (RunFailed("went wrong"), 1, "error: went wrong\n"),
                            (InputError("bad key"), 2, "error: bad key\n")):
        def work(args, exc=exc):
            bar = progress_bar(range(10), desc="stray", enabled=True)
            next(iter(bar))  # an open bar, left behind by the exception
            raise exc
        assert run_command(work, None) == code
        err = capsys.readouterr().err
        assert err.endswith(last) and "stray" not in err.rpartition(last.strip())[2], err


def test_every_json_output_is_strict_and_a_non_finite_result_is_a_failed_run(monkeypatch, capsys):
    """dumps (every --json, summary.json, the stores, the CSVs' provenance): no NaN or
    Infinity ever; a non-finite model result is exit 1 naming the key."""
    import math

    import fem.scene_run
    import lumped.solver
    from base.errors import RunFailed
    from base.strict_json import dumps
    from comparisons.sweeps import registry
    from helpers import make_scene

    assert dumps({"a": [1.0, {"b": 2}]}) == '{"a": [1.0, {"b": 2}]}'
    for bad in ({"x": math.inf}, {"x": [0.0, {"y": math.nan}]}, [math.inf]):
        with pytest.raises(RunFailed, match="non-finite"):
            dumps(bad)
    assert dumps({"x": math.nan, "y": [math.nan]}, nulls="nan") == '{"x": null, "y": [null]}'
    with pytest.raises(RunFailed, match=r"\['x'\] = inf"):
        dumps({"x": math.inf}, nulls="nan")  # a study's missing value may be NaN, never an infinity
    assert dumps({"x": -math.inf}, nulls="all") == '{"x": null}'

    class Inf:  # a result whose summary holds an infinity (and whose validity is fine)
        validity = argparse.Namespace(to_dict=dict)

        def summary(self):
            return {"rho_end": 3000.0, "impact_speed": math.inf}
    monkeypatch.setattr(lumped.solver, "solve", lambda scene, **kw: Inf())
    code, out, err = call(capsys, "lumped", "run", "scenes/default.toml", "--json")
    assert code == 1 and out == "" and "impact_speed" in err and "non-finite" in err
    monkeypatch.setattr(fem.scene_run, "run", lambda *a, **k: Inf())
    code, out, err = call(capsys, "fem", "run", "scenes/default.toml", "--json")
    assert code == 1 and out == "" and "impact_speed" in err
    outcome = registry.run_case("x:y", json.loads(json.dumps(
        {"geometry": {"powder_radius": 0.01}, "powder": {"name": "AM"},
         "pulse": {"amplitude": 1e9, "period": 2e-5}})), lambda scene: {"rho_end": math.inf})
    assert outcome["status"] == "failed" and "non-finite" in outcome["error"]  # a case, not a stored inf

    # the lumped model itself never returns a non-finite end state (exit 1 at the CLI)
    real = lumped.solver.Prepared._run

    def infinite_impact(self, pulse, record):
        end, trajectory = real(self, pulse, record)
        return end._replace(impact_speed=math.inf), trajectory
    monkeypatch.setattr(lumped.solver.Prepared, "_run", infinite_impact)
    with pytest.raises(FloatingPointError, match="impact_speed = inf"):
        P = lumped.solver.Prepared(make_scene())
        P.summary(P.at(1e9, 29e-6))


def test_a_numerical_warning_in_the_projects_code_is_a_failed_run_never_a_leak(capsys):
    """run_command: a RuntimeWarning (overflow, invalid value) raised by a line of lumped, fem or
    comparisons is exit 1 with one line naming the line; another package's warning is its own."""
    from base.cli import run_command

    def compile_in(module, path):
        code = compile("def f(args):\n    import numpy as np\n    np.float64(1e308) * np.array([10.0])\n",
                       path, "exec")
        ns = {"__name__": module}
        exec(code, ns)
        return ns["f"]
    for module, path in (("lumped.hardening", "/x/lumped/hardening.py"), ("fem.solver", "/x/fem/solver.py"),
                         ("comparisons.sweeps.plot", "/x/comparisons/sweeps/plot.py")):
        assert run_command(compile_in(module, path), None) == 1
        err = capsys.readouterr().err
        one_error_line(err, "numerical trouble", "overflow", path.split("/x/")[1].split("/")[-1])
    with pytest.warns(RuntimeWarning):
        assert run_command(compile_in("matplotlib.x", "/x/matplotlib/x.py"), None) == 0


def test_did_you_mean_ignores_case_and_units_match_in_any_case(tmp_path, capsys):
    """Names are matched exactly with a hint that ignores case (models, powders, scene choices,
    studies' options); units are matched ignoring case (the table has no two units differing only
    in case)."""
    from base import units
    from base.checks import did_you_mean
    from comparisons.sweeps.registry import ModelError, resolve
    from lumped.scene import SceneError, scene_from_dict

    assert did_you_mean("lumpd", ["lumped", "fem"]) == " (did you mean 'lumped'?)"
    assert did_you_mean("FEM", ["lumped", "fem"]) == " (did you mean 'fem'?)"
    assert did_you_mean("gpa", ["Pa", "kPa", "MPa", "GPa"]) == " (did you mean 'GPa'?)"
    for name in ("lumpd", "Lumped"):
        with pytest.raises(ModelError, match="did you mean 'lumped'"):
            resolve(name)
    for dim, table in units.UNITS.items():
        names = [*table, *(a for a, u in units.ALIASES.items() if u in table)]
        assert len({n.lower() for n in table}) == len(table), dim  # unambiguous ignoring case
        for n in names:
            si = table[units.ALIASES.get(n, n)]
            assert units.factor(n.upper(), dim) == units.factor(n.lower(), dim) == si
    assert units.parse("3.2 G/CM3", "density", "d") == pytest.approx(3200.0)
    assert units.parse("29US", "time", "T") == pytest.approx(29e-6)
    with pytest.raises(ValueError, match="did you mean 'GPa'"):
        units.factor("gpaa", "pressure")
    raw = {"geometry": {"powder_radius": 0.01}, "powder": {"name": "am"},
           "pulse": {"amplitude": 1e9, "period": 2e-5, "shape": "Sin2"}}
    with pytest.raises(SceneError, match="did you mean 'sin2'"):
        scene_from_dict(raw)
    raw["pulse"]["shape"] = "sin2"
    with pytest.raises(SceneError, match="did you mean 'AM'"):
        scene_from_dict(raw)
    spec = tmp_path / "spec.toml"
    spec.write_text(f'base = "{ROOT / "scenes" / "default.toml"}"\nmodel = "lumpd"\n[axes]\n'
                    '"pulse.amplitude" = {values = [0.5, 0.6], unit = "gpa"}\n')
    code, _, err = call(capsys, "comparisons", "sweep", str(spec), "--store", str(tmp_path / "s.sqlite"),
                        "--dry-run")
    one_error_line(err, "unknown model 'lumpd'", "did you mean 'lumped'")  # the unit was read as GPa
    spec.write_text(spec.read_text().replace('model = "lumpd"\n', ""))
    code, out, err = call(capsys, "comparisons", "sweep", str(spec), "--store", str(tmp_path / "s.sqlite"),
                          "--dry-run")
    assert code == 0 and out.startswith("2 cases"), err
    for study in ("uniformity", "stability"):
        code, _, err = call(capsys, "comparisons", study, "--powders", "am", "--out", str(tmp_path / study))
        assert code == 2
        one_error_line(err, "unknown powder 'am'", "did you mean 'AM'")


@pytest.mark.parametrize("blocked, argv, extra", [
    ("skfem", ["fem", "run", "scenes/default.toml", "--json"], "fem"),
    ("h5py", ["fem", "refine", "scenes/default.toml", "--levels", "2"], "fem"),
    ("meshio", ["comparisons", "crosscheck", "--quick"], "fem"),
    ("pyvista", ["fem.render", "RESULT", "--out", "x.png"], "render")])
def test_a_missing_extra_is_one_line_naming_what_to_install(tmp_path, blocked, argv, extra):
    """A lumped-only install (no [fem], [render]): the FE commands say which extra to install, exit
    2, no traceback (the package is made unimportable with ``sys.modules[name] = None``)."""
    import subprocess

    if "RESULT" in argv:  # a result to draw (the reader needs meshio and h5py, not pyvista)
        res = tmp_path / "res"
        subprocess.run([sys.executable, "-m", "fem", "run", "scenes/default.toml", "--set",
                        "fem.elements_powder=8", "--out", str(res)], cwd=ROOT, check=True,
                       capture_output=True, timeout=120)
        argv = [str(res) if a == "RESULT" else str(tmp_path / a) if a == "x.png" else a for a in argv]
    code = (f"import runpy, sys; sys.modules[{blocked!r}] = None; sys.argv = {argv!r}; "
            f"runpy.run_module(sys.argv[0], run_name='__main__', alter_sys=True)")
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 2, res.stderr
    one_error_line(res.stderr, f"'{blocked}'", f".[{extra}]")
    assert res.stdout == ""


def test_a_reader_that_stops_early_ends_the_command_quietly():
    """``python -m lumped run d.toml | true`` (the reader gone before the first line): no 'Broken
    pipe' error, no message at exit, the shell's 141 for the writer."""
    import subprocess

    res = subprocess.run(f"{sys.executable} -m lumped run scenes/default.toml --json | true; "
                         "echo ${PIPESTATUS[0]}", shell=True, executable="/bin/bash", cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert res.stdout.split() == ["141"] and res.stderr == "", res


@pytest.mark.parametrize("study, target", [
    ("crosscheck", "comparisons.crosscheck.cli.crosscheck"),
    ("work-precision", "comparisons.work_precision.cli.work_precision")])
def test_a_failed_fe_run_in_a_study_exits_1_with_one_line(capsys, monkeypatch, tmp_path, study, target):
    import importlib

    from fem.solver import FemRunError

    def fail(*args, **kw):
        raise FemRunError("NaN at t = 12.5 us in powder element 3")

    module, name = target.rsplit(".", 1)
    monkeypatch.setattr(importlib.import_module(module), name, fail)
    code, out, err = call(capsys, "comparisons", study, "--out", str(tmp_path / "o"), "--quick")
    assert code == 1, err
    one_error_line(err, "NaN at t = 12.5 us", "element 3")


def test_every_error_class_of_the_packages_is_in_the_one_tree():
    """Every exception class the packages define is a bad input (``InputError``, exit 2) or a failed
    run (``RunFailed``, exit 1) under the one root, and keeps its old base (``except ValueError`` /
    ``except RuntimeError`` callers): found by importing every module, so that a new one is held too."""
    import importlib
    import inspect
    import pkgutil

    from base.errors import InputError, PulsecompactError, RunFailed

    found = {}
    for top in ("base", "lumped", "fem", "comparisons"):
        pkg = importlib.import_module(top)
        for m in pkgutil.walk_packages(pkg.__path__, top + "."):
            if m.name.endswith("__main__"):
                continue
            mod = importlib.import_module(m.name)
            for name, obj in vars(mod).items():
                if inspect.isclass(obj) and issubclass(obj, BaseException) and obj.__module__ == m.name:
                    found[f"{m.name}.{name}"] = obj
    assert len(found) >= 15, sorted(found)  # the project's ~15 error classes, and the roots
    outside = [n for n, c in found.items() if not issubclass(c, PulsecompactError)]
    assert not outside, outside
    both = [n for n, c in found.items() if issubclass(c, InputError) and issubclass(c, RunFailed)]
    assert not both, both
    for name, cls in found.items():
        if cls not in (PulsecompactError,):
            assert issubclass(cls, ValueError if issubclass(cls, InputError) else RuntimeError), name
    assert {"lumped.keys.SceneError", "fem.solver.FemRunError", "comparisons.sweeps.axes.SpecError",
            "comparisons.sweeps.backends.SweepAborted"} <= set(found)
