"""Where results go (base.outputs): every --out of every command refuses an empty path, the
current directory and those above it, a directory holding files it did not write, and never
deletes through a link; --force replaces only a result of the same command holding nothing else."""
import json

import pytest

from base.outputs import MARKER, marker_command
from helpers import ROOT, call, snapshot

SCENE = str(ROOT / "scenes" / "default.toml")
SMALL_FE = ["--set", "fem.elements_powder=20", "--set", "fem.elements_shell=3", "--set", "fem.t_max=5e-6"]
#: every command that writes a result directory, its --out given as OUT
DIR_COMMANDS = {
    "fem run": ["fem", "run", SCENE, *SMALL_FE, "--out", "OUT"],
    "fem run --force": ["fem", "run", SCENE, *SMALL_FE, "--out", "OUT", "--force"],
    "lumped figure": ["lumped", "figure", "2", "--out", "OUT"],
    "lumped figures": ["lumped", "figures", "--out", "OUT"],
    "lumped design-chart": ["lumped", "design-chart", SCENE, "--densities", "2500", "--points", "2",
                            "--out", "OUT"],
    "crosscheck": ["comparisons", "crosscheck", SCENE, "--out", "OUT", "--elements", "16", "--levels", "2"],
    "uniformity": ["comparisons", "uniformity", "--out", "OUT", "--periods", "10", "--rods", "0",
                   "--shells", "1.5", "--powders", "AM", "--elements", "8"],
    "claims": ["comparisons", "claims", "--quick", "--out", "OUT"],
    "design": ["comparisons", "design", SCENE, "--density", "2500", "--out", "OUT"],
    "work-precision": ["comparisons", "work-precision", "--quick", "--out", "OUT"],
    "stability": ["comparisons", "stability", "--cases", "default", "--powders", "AM", "--out", "OUT"],
}
#: every command that writes a file, the file given as OUT (RESULT, STORE, SPEC: the inputs fixture's)
FILE_COMMANDS = {
    "fem render": ["fem", "render", "RESULT", "--out", "OUT", "--no-reference"],
    "sweep-plot": ["comparisons", "sweep-plot", "STORE", "--x", "pulse.amplitude", "--z", "rho_end",
                   "--out", "OUT"],
    "sweep-export": ["comparisons", "sweep-export", "STORE", "--csv", "OUT"],
    "sweep --store": ["comparisons", "sweep", "SPEC", "--store", "OUT", "--model", "sweep_fake:fake_model"],
}


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    """``tmp/top/work`` as the current directory, holding the user's ``p.txt``; ``tmp/top/notmine``
    holds one file of the user's, ``tmp/top/work/link`` points to it."""
    work = tmp_path / "top" / "work"
    work.mkdir(parents=True)
    (work / "p.txt").write_text("precious")
    (tmp_path / "top" / "notmine").mkdir()
    (tmp_path / "top" / "notmine" / "q.txt").write_text("mine")
    (work / "link").symlink_to(tmp_path / "top" / "notmine")
    monkeypatch.chdir(work)
    return tmp_path


@pytest.mark.parametrize("command", DIR_COMMANDS)
@pytest.mark.parametrize("target, what", [("", "is empty"), (".", "current directory"),
                                          ("..", "above the current one"), ("./", "current directory"),
                                          ("../notmine", "not a result of this tool"),
                                          ("link", "not a result of this tool")])
def test_every_out_refuses_a_path_that_is_not_its_own_and_touches_nothing(workdir, capsys, command,
                                                                         target, what):
    if command.startswith("fem run") and target == "link":
        what = "symbolic link"  # replacing a directory is never done through a link
    before = snapshot(workdir)
    argv = [a.replace("OUT", target) for a in DIR_COMMANDS[command]]
    code, out, err = call(capsys, argv)
    assert code == 2, (command, target, out, err)
    assert err.startswith("error: ") and err.count("\n") == 1 and what in err, (command, target, err)
    assert snapshot(workdir) == before  # nothing deleted, nothing written, no marker left


def test_force_replaces_only_a_result_of_fem_run_holding_nothing_else(workdir, capsys):
    fem = DIR_COMMANDS["fem run"]
    res = workdir / "top" / "res"
    assert call(capsys, [a.replace("OUT", str(res)) for a in fem])[0] == 0
    assert marker_command(res) == "fem run" and json.loads((res / "summary.json").read_text())["t_end"] > 0
    code, _, err = call(capsys, [a.replace("OUT", str(res)) for a in fem])
    assert code == 2 and "--force" in err  # a result is replaced only when asked
    force = DIR_COMMANDS["fem run --force"]
    assert call(capsys, [a.replace("OUT", str(res)) for a in force])[0] == 0  # its own result: replaced
    (res / "notes.txt").write_text("mine")
    before = snapshot(workdir)
    code, _, err = call(capsys, [a.replace("OUT", str(res)) for a in force])
    assert code == 2 and "'notes.txt'" in err and "did not write" in err
    assert snapshot(workdir) == before
    # a result of another command is not fem run's to replace; nor is a link to fem run's result
    (res / "notes.txt").unlink()
    link = workdir / "top" / "res-link"
    link.symlink_to(res)
    code, _, err = call(capsys, [a.replace("OUT", str(link)) for a in force])
    assert code == 2 and "symbolic link" in err
    chart = workdir / "top" / "chart"
    assert call(capsys, [a.replace("OUT", str(chart)) for a in DIR_COMMANDS["lumped design-chart"]])[0] == 0
    before = snapshot(workdir)
    code, _, err = call(capsys, [a.replace("OUT", str(chart)) for a in force])
    assert code == 2 and "lumped design-chart" in err
    # where a failed run would go (RES.incomplete) is checked too, up front
    (workdir / "top" / "res.incomplete").mkdir()
    (workdir / "top" / "res.incomplete" / "x").write_text("mine")
    before = snapshot(workdir)
    code, _, err = call(capsys, [a.replace("OUT", str(res)) for a in force])
    assert code == 2 and "res.incomplete" in err and snapshot(workdir) == before


def test_a_study_reuses_its_own_directory_and_refuses_another_commands(workdir, capsys):
    chart = workdir / "top" / "chart"
    argv = [a.replace("OUT", str(chart)) for a in DIR_COMMANDS["lumped design-chart"]]
    assert call(capsys, argv)[0] == 0
    assert call(capsys, argv)[0] == 0  # the same command again: its files are overwritten
    assert sorted(p.name for p in chart.iterdir()) == sorted([MARKER, "design_chart.csv", "design_chart.png"])
    code, _, err = call(capsys, ["lumped", "figure", "2", "--out", str(chart)])
    assert code == 2 and "holds a result of 'lumped design-chart'" in err
    empty = workdir / "top" / "empty"
    empty.mkdir()
    assert call(capsys, [a.replace("OUT", str(empty)) for a in DIR_COMMANDS["lumped design-chart"]])[0] == 0


@pytest.fixture
def inputs(tmp_path):
    """An FE result, a sweep store and a spec for the file-writing commands."""
    from comparisons.sweeps import runner
    from comparisons.sweeps.spec import load_spec
    from comparisons.sweeps.store import Store
    from fem import run
    from fem.settings import load_scene
    from sweep_fake import FAKE, write_spec

    src = tmp_path / "in"
    src.mkdir()
    run(load_scene(SCENE, {"fem.elements_powder": 10, "fem.elements_shell": 2, "fem.t_max": 3e-6}),
        out=src / "result")
    spec = write_spec(src / "spec.toml", [0.1, 0.2], periods_us=[20])
    with Store(src / "s.sqlite") as st:
        runner.run_sweep(load_spec(spec), st, FAKE, workers=1, progress=False)
    return {"RESULT": str(src / "result"), "STORE": str(src / "s.sqlite"), "SPEC": str(spec)}


@pytest.mark.parametrize("command", FILE_COMMANDS)
@pytest.mark.parametrize("target, what", [("", "empty"), (".", "directory"), ("sub/", "directory")])
def test_every_output_file_refuses_an_empty_path_and_a_directory(workdir, inputs, capsys, command, target,
                                                                  what):
    (workdir / "top" / "work" / "sub").mkdir()
    before = snapshot(workdir)
    argv = [{"OUT": target, **inputs}.get(a, a) for a in FILE_COMMANDS[command]]
    code, _, err = call(capsys, argv)
    assert code == 2 and err.startswith("error: ") and err.count("\n") == 1, (command, target, err)
    assert what in err, (command, target, err)
    assert snapshot(workdir) == before


# -- an output is never what the command reads; a store persists; --force removes file by file ------
@pytest.fixture
def readable(inputs, tmp_path):
    """The inputs fixture's result and store, a spec whose base scene is a copy of the user's (so
    that a refusal that fails could only hurt the copy), and a study's result directory."""
    import shutil

    from sweep_fake import write_spec

    src = tmp_path / "in"
    shutil.copy(ROOT / "scenes" / "default.toml", src / "base.toml")
    spec = write_spec(src / "own.toml", [0.1, 0.2], periods_us=[20])
    spec.write_text(spec.read_text().replace(f'"{ROOT / "scenes" / "default.toml"}"', '"base.toml"'))
    png = src / "s.png"  # the store given a picture's name
    shutil.copy(inputs["STORE"], png)
    # a spec whose base scene (in another directory) reads a pressure trace beside it
    (src / "scenes").mkdir()
    (src / "scenes" / "trace.csv").write_text("t [us], p [MPa]\n0, 0\n10, 300\n20, 0\n")
    (src / "scenes" / "traced.toml").write_text((src / "base.toml").read_text().replace(
        'shape = "sin2"', 'shape = "table"\nfile = "trace.csv"', 1))
    traced = src / "traced_spec.toml"
    traced.write_text('base = "scenes/traced.toml"\n[axes]\n"pulse.scale" = {values = [1.0, 1.1]}\n')
    return {**inputs, "SPEC": str(spec), "BASE": str(src / "base.toml"), "PNGSTORE": str(png),
            "TRACESPEC": str(traced), "TRACE": str(src / "scenes" / "trace.csv")}


#: (argv, the output that is one of its inputs, words of the refusal)
AS_INPUT = {
    "sweep-plot over its store": (["comparisons", "sweep-plot", "PNGSTORE", "--x", "pulse.amplitude", "--z",
                                   "rho_end", "--out", "PNGSTORE"], "the store being plotted"),
    "sweep-export over its store": (["comparisons", "sweep-export", "STORE", "--csv", "STORE", "--force"],
                                    "the store being exported"),
    "sweep-export over its spec": (["comparisons", "sweep-export", "STORE", "--spec", "SPEC", "--csv",
                                    "SPEC"], "the spec"),
    "sweep-export over the spec's scene": (["comparisons", "sweep-export", "STORE", "--spec", "SPEC", "--csv",
                                            "BASE"], "the spec's base scene"),
    "sweep-export over the spec's scene's trace": (["comparisons", "sweep-export", "STORE", "--spec",
                                                    "TRACESPEC", "--csv", "TRACE"], "the spec's pulse trace"),
    "sweep-export over another store": (["comparisons", "sweep-export", "STORE", "--csv", "PNGSTORE"],
                                        "SQLite file"),
    "sweep-plot over another store": (["comparisons", "sweep-plot", "STORE", "--x", "pulse.amplitude", "--z",
                                       "rho_end", "--out", "PNGSTORE"], "SQLite file"),
    "sweep --store over its spec": (["comparisons", "sweep", "SPEC", "--store", "SPEC", "--model",
                                     "sweep_fake:fake_model"], "not an SQLite store"),
    "sweep --store over the spec's scene": (["comparisons", "sweep", "SPEC", "--store", "BASE", "--model",
                                             "sweep_fake:fake_model"], "not an SQLite store"),
    "a study's --store over a scene": (["comparisons", "uniformity", "--periods", "10", "--rods", "0",
                                        "--shells", "1.5", "--powders", "AM", "--out", "o", "--store",
                                        "BASE"], "not an SQLite store"),
    "fem render over its result": (["fem", "render", "RESULT", "--out", "RESULT/result.h5"], "result.h5"),
    "sweep-export over a result's file": (["comparisons", "sweep-export", "STORE", "--csv",
                                           "RESULT/summary.json"], "a result of 'fem run'"),
    "sweep-export over a result's marker": (["comparisons", "sweep-export", "STORE", "--csv",
                                             f"RESULT/{MARKER}"], "a result of 'fem run'"),
}


@pytest.mark.parametrize("case", AS_INPUT)
def test_an_output_is_never_what_the_command_reads_nor_a_store_or_result_file(workdir, readable, capsys,
                                                                                case):
    """Any output path (--out, --csv, --store) that is the command's own store, spec, scene or
    result, another store, or a file a result directory's marker records, is refused (exit 2)
    before anything is written."""
    argv, words = AS_INPUT[case]
    argv = [readable.get(a, a) for a in argv]
    argv = [a.replace("RESULT/", readable["RESULT"] + "/") for a in argv]
    before = snapshot(workdir)
    code, _, err = call(capsys, argv)
    assert code == 2, (case, err)
    assert err.startswith("error: ") and err.count("\n") == 1 and words in err, (case, err)
    assert snapshot(workdir) == before


def test_a_derived_name_replaces_only_what_the_tool_drew(workdir, inputs, capsys):
    """``fem render R --out pic.png`` derives ``pic_profiles.png``: a file of the user's of that name is
    refused (exit 2, nothing drawn); one the tool drew (its PNG metadata) is replaced."""
    pic = workdir / "top" / "pic.png"
    prof = workdir / "top" / "pic_profiles.png"
    prof.write_bytes(b"\x89PNG\r\n\x1a\n the user's own picture")
    argv = ["fem", "render", inputs["RESULT"], "--out", str(pic), "--no-reference"]
    before = snapshot(workdir)
    code, _, err = call(capsys, argv)
    assert code == 2 and "pic_profiles.png" in err and "not written by this tool" in err, err
    assert snapshot(workdir) == before
    prof.unlink()
    assert call(capsys, argv)[0] == 0
    drawn = prof.read_bytes()
    assert b"pulsecompact fem render" in drawn[:4096]
    assert call(capsys, argv)[0] == 0  # its own drawing: replaced
    assert prof.read_bytes() != b"" and b"pulsecompact fem render" in prof.read_bytes()[:4096]


@pytest.mark.parametrize("store", [":memory:", "file:u.sqlite?mode=memory", "file:u.sqlite", "FILE:x.db",
                                   "sub/"])
@pytest.mark.parametrize("command", ["sweep", "uniformity"])
def test_a_store_must_persist(workdir, capsys, store, command):
    """``--store :memory:`` and SQLite URIs would run and keep nothing: refused (exit 2) before
    anything is created, by the sweep and by the studies on the engine."""
    from sweep_fake import write_spec

    (workdir / "top" / "work" / "sub").mkdir()
    spec = write_spec(workdir / "top" / "spec.toml", [0.1], periods_us=[20])
    argv = {"sweep": ["comparisons", "sweep", str(spec), "--model", "sweep_fake:fake_model"],
            "uniformity": ["comparisons", "uniformity", "--periods", "10", "--rods", "0", "--shells", "1.5",
                           "--powders", "AM", "--elements", "8", "--out",
                           str(workdir / "top" / "o")]}[command]
    before = snapshot(workdir)
    code, _, err = call(capsys, argv + ["--store", store, "--workers", "1"])
    assert code == 2 and err.startswith("error: ") and err.count("\n") == 1, err
    assert "must persist" in err or "directory" in err, err
    assert snapshot(workdir) == before


def test_force_removes_only_what_the_tool_wrote_file_by_file(workdir, capsys):
    """A directory of the user's put where a result file was (``R/result.h5``) is refused by
    ``--force`` and survives; what a result is removed with is its marker's files, one by one."""
    from base.outputs import remove_result, write_marker

    res = workdir / "top" / "res"
    argv = [a.replace("OUT", str(res)) for a in DIR_COMMANDS["fem run --force"]]
    assert call(capsys, argv)[0] == 0
    recorded = json.loads((res / MARKER).read_text())["files"]
    assert set(recorded) == {"result.xdmf", "result.h5", "summary.json"}
    (res / "result.h5").unlink()
    (res / "result.h5").mkdir()
    (res / "result.h5" / "mine.txt").write_text("the user's")
    before = snapshot(workdir)
    code, _, err = call(capsys, argv)
    assert code == 2 and "'result.h5' is a directory" in err, err
    assert snapshot(workdir) == before
    # a file another command writes into the result (render's picture) is not recorded as fem run's
    from base.outputs import write_text

    write_text(res / "pic.csv", "the user's export\n")
    assert "pic.csv" not in json.loads((res / MARKER).read_text())["files"]
    # the removal itself: the recorded regular files and the marker go, the user's directory stays
    d = workdir / "top" / "made"
    d.mkdir()
    write_marker(d, "fem run", files=["result.h5", "summary.json"])
    (d / "summary.json").write_text("{}")
    (d / "result.h5").mkdir()
    (d / "result.h5" / "mine.txt").write_text("the user's")
    assert remove_result(d, ["result.xdmf"]) == ["result.h5"]
    assert (d / "result.h5" / "mine.txt").read_text() == "the user's" and not (d / "summary.json").exists()
    (d / "result.h5" / "mine.txt").unlink()
    (d / "result.h5").rmdir()
    write_marker(d, "fem run", files=["a.csv"])
    (d / "a.csv").write_text("x")
    assert remove_result(d, []) == [] and not d.exists()
