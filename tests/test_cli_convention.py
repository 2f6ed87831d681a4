"""One CLI convention for ``lumped``, ``fem`` and ``comparisons`` (lumped.cliutil): a test per
point, across the three CLIs."""
import argparse
import json
import sys

import pytest

from helpers import ROOT
from lumped.cliutil import SUMMARY_KEYS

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
    ("lumped", ["run", "scenes/default.toml", "--set", "pulse.amplitude=-1"], ["pulse.amplitude", "> 0"]),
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
    ("fem", "render", ["--out"]),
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
    assert SUMMARY_KEYS == ("rho_end", "theta_end", "reached_zero", "t_end", "t_compacted", "ended_by")
    for d in (lumped, fe):
        assert set(SUMMARY_KEYS) <= set(d)
        assert isinstance(d["reached_zero"], bool) and isinstance(d["ended_by"], str)
        assert 0.0 <= d["theta_end"] < 1.0 and d["t_end"] > 0.0 and 0.0 < d["t_compacted"] <= d["t_end"]
    # the same physics: the FE's unloaded end density within 10 % of the lumped model's
    assert fe["rho_end"] == pytest.approx(lumped["rho_end"], rel=0.1)


def test_interrupted_exit_code(capsys, monkeypatch):
    """Ctrl-C is exit 130 with one line (real signals: test_lumped_robust, test_fem_robust)."""
    import lumped.cli as lc

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(lc, "cmd_run", interrupted)
    code, _, err = call(capsys, "lumped", "run", "scenes/default.toml")
    assert code == 130 and err == "interrupted\n"


def test_progress_bars_on_a_terminal_only_never_with_quiet_or_json(monkeypatch, capsys):
    from lumped import cliutil

    args = argparse.Namespace(quiet=False, json=False)
    monkeypatch.setattr(sys.stderr, "isatty", lambda: False)
    assert not cliutil.show_progress(args)  # a pipe or a file: no bar
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    assert cliutil.show_progress(args)
    assert not cliutil.show_progress(argparse.Namespace(quiet=True, json=False))
    assert not cliutil.show_progress(argparse.Namespace(quiet=False, json=True))
    assert list(cliutil.progress_bar(range(3), desc="x", enabled=False)) == [0, 1, 2]
    with cliutil.progress_bar(total=2, desc="drawn", enabled=True) as bar:
        bar.update(2)
    out, err = capsys.readouterr()
    assert out == "" and "drawn" in err and "x:" not in err  # to stderr, and only when enabled
