"""The [pulse] section's new shapes as input (docs/scenes.md, "[pulse]"): trace files with units in
their header, relative to the scene file, pinned by their SHA-256; and every bad input refused with
one SceneError naming the key, the file, the row or the column; in every CLI exit 2, one error
line, nothing written."""
import math

import numpy as np
import pytest

from helpers import ROOT, scene_dict
from lumped.keys import SceneError
from lumped.scene import load_scene, scene_from_dict
from lumped.trace import MAX_POINTS


def pulse_scene(**pulse):
    d = scene_dict()
    d["pulse"] = pulse
    return scene_from_dict(d)


def write_scene(directory, pulse_toml):
    f = directory / "scene.toml"
    f.write_text('[geometry]\nrod_radius = 1e-3\npowder_radius = 10e-3\nshell_radius = 11e-3\n'
                 f'[powder]\nname = "AM"\n[pulse]\n{pulse_toml}\n')
    return f


def trace_file(directory, text, name="trace.csv"):
    f = directory / name
    f.write_bytes(text if isinstance(text, bytes) else text.encode())
    return f


GOOD = "# a scope trace\nt [us], p [MPa]\n0, 0\n5, 300\n10, 0\n"


def test_a_trace_file_with_units_relative_to_the_scene_file(tmp_path, monkeypatch):
    sub = tmp_path / "scenes"
    sub.mkdir()
    trace_file(sub, GOOD)
    scene = write_scene(sub, 'shape = "table"\nfile = "trace.csv"')
    monkeypatch.chdir(tmp_path)  # the file is found beside the scene, not in the current directory
    s = load_scene(scene)
    tr = s.pulse.trace
    assert np.allclose(tr.time, [0.0, 5e-6, 10e-6]) and np.allclose(tr.values, [0.0, 3e8, 0.0])
    assert s.pulse.amplitude == pytest.approx(3e8) and s.pulse.period == pytest.approx(10e-6)
    assert tr.file == str((sub / "trace.csv").resolve())
    # the resolved scene pins the file: the same scene again, refused once the file changed
    again = scene_from_dict(s.to_dict(), source=s.source)
    assert again == s and again.hash() == s.hash()
    trace_file(sub, GOOD.replace("300", "301"))
    with pytest.raises(SceneError, match="pulse.sha256"):
        scene_from_dict(s.to_dict())


@pytest.mark.parametrize("header,values,scale", [
    ("t [ms], p [GPa]", (1e-3, 1e9), 1.0), ("t [ns], p [kPa]", (1e-9, 1e3), 1.0),
    ("time [s], pressure [kPa]", (1.0, 1e3), 1.0), ("T [US], P [mpa]", (1e-6, 1e6), 1.0)])
def test_units_of_a_table(tmp_path, header, values, scale):
    trace_file(tmp_path, f"{header}\n0, 0\n2, 7\n4, 1\n")
    s = load_scene(write_scene(tmp_path, 'shape = "table"\nfile = "trace.csv"'))
    assert np.allclose(s.pulse.trace.time, np.array([0, 2, 4]) * values[0])
    assert s.pulse.amplitude == pytest.approx(7 * values[1] * scale)


def test_units_of_a_current_trace(tmp_path):
    from scipy.constants import mu_0

    trace_file(tmp_path, "t [us], I [kA]\n0, 0\n3, 50\n6, -20\n9, 0\n")
    s = load_scene(write_scene(tmp_path, 'shape = "current"\nfile = "trace.csv"\nfield_per_ampere = 2000.0\n'
                                         'scale = 1.5'))
    assert np.allclose(s.pulse.trace.values, [0.0, 5e4, -2e4, 0.0])
    assert s.pulse.amplitude == pytest.approx(0.5 * mu_0 * (2000.0 * 1.5 * 5e4) ** 2, rel=1e-12)


@pytest.mark.parametrize("text,words", [
    ("t [us], p [MPa]\n0, 0\n5, 3\n5, 4\n", ["row 4", "increase"]),
    ("t [us], p [MPa]\n0, 0\n5, 3\n4, 4\n", ["row 4", "increase"]),
    ("t [us], p [MPa]\n0, 0\n5, -3\n9, 4\n", ["row 3", "negative pressure"]),
    ("t [us], p [MPa]\n0, 0\n5, nan\n9, 4\n", ["row 3", "finite"]),
    ("t [us], p [MPa]\n0, 0\ninf, 3\n", ["row 3", "finite"]),
    ("t [us], p [MPa]\n0, 1\n", ["at least 2 points"]),
    ("t [us], p [MPa]\n", ["no points"]),
    ("t, p\n0, 0\n1, 1\n", ["column 1", "no unit"]),
    ("t [us], p\n0, 0\n1, 1\n", ["column 2", "no unit"]),
    ("t [us], p [bar]\n0, 0\n1, 1\n", ["column 2", "'bar'", "MPa"]),
    ("t [min], p [MPa]\n0, 0\n1, 1\n", ["column 1", "'min'", "us"]),
    ("t [us]; p [MPa]\n0; 0\n1; 1\n", ["two columns"]),
    ("t [us], p [MPa]\n0, 0\n1, 1, 2\n", ["row 3", "3 columns"]),
    ("t [us], p [MPa]\n0, 0\n1, x\n", ["row 3", "column 2", "'x'"]),
    ("t [us], p [MPa]\n0, 0\n1, 0\n", ["0 at every point"]),
    ("", ["empty"]),
    ("# only a comment\n\n", ["empty"]),
    (b"t [us], p [MPa]\n0, 0\n\x00\x01\x02", ["not a text file"]),
    (b"\xff\xfe\xfa binary", ["not a text file"]),
])
def test_a_bad_trace_file_is_refused_naming_the_file_and_the_row_or_column(tmp_path, text, words):
    trace_file(tmp_path, text)
    with pytest.raises(SceneError) as err:
        load_scene(write_scene(tmp_path, 'shape = "table"\nfile = "trace.csv"'))
    msg = str(err.value)
    for w in ["pulse.file", "trace.csv", *words]:
        assert w in msg, (w, msg)


def test_a_missing_file_is_refused(tmp_path):
    with pytest.raises(SceneError, match=r"pulse.file.*nope.csv.*cannot read"):
        load_scene(write_scene(tmp_path, 'shape = "table"\nfile = "nope.csv"'))


def test_a_trace_beyond_the_largest_is_refused_before_it_is_parsed(tmp_path):
    """10^7 points (40 MB): refused from its line count, at once, with the limit and what to do."""
    import time

    trace_file(tmp_path, b"t [ns], p [MPa]\n" + b"1,1\n" * 10_000_000)
    t0 = time.perf_counter()
    with pytest.raises(SceneError, match=r"10,000,001 lines, more than the 1,000,000 points.*resample"):
        load_scene(write_scene(tmp_path, 'shape = "table"\nfile = "trace.csv"'))
    assert time.perf_counter() - t0 < 5.0
    with pytest.raises(SceneError, match="more than the 1,000,000"):  # inline too
        pulse_scene(shape="table", time=list(range(MAX_POINTS + 1)), pressure=[1.0] * (MAX_POINTS + 1))


def test_the_largest_trace_is_read(tmp_path):
    """10^6 points, 1 ns apart: read (and its bundle built) within a few seconds."""
    import time

    ns = np.arange(MAX_POINTS)
    kpa = np.rint(1e6 * np.sin(np.pi * ns / 20_000) ** 2).astype(np.int64)  # 1 GPa, 20 us humps
    lines = "\n".join(map(",".join, zip(map(str, ns), map(str, kpa), strict=True)))
    trace_file(tmp_path, "t [ns], p [kPa]\n" + lines + "\n")
    t0 = time.perf_counter()
    s = load_scene(write_scene(tmp_path, 'shape = "table"\nfile = "trace.csv"'))
    b = s.pulse.load()
    assert time.perf_counter() - t0 < 10.0
    assert b.tau.size == MAX_POINTS and s.pulse.period == pytest.approx(20e-6, rel=1e-3)  # kPa: 0 for +-4 ns


@pytest.mark.parametrize("pulse,words", [
    ({"amplitude": 1e9, "period": 1e-5, "decrement": 0.0}, ["pulse.decrement", "[1e-06, 1]"]),
    ({"amplitude": 1e9, "period": 1e-5, "decrement": 1.5}, ["pulse.decrement", "[1e-06, 1]"]),
    ({"amplitude": 1e9, "period": 1e-5, "decrement": -0.1}, ["pulse.decrement", "[1e-06, 1]"]),
    ({"amplitude": 1e9, "period": 1e-5, "decrement": math.nan}, ["pulse.decrement", "finite"]),
    ({"amplitude": 1e9, "shape": "step", "decrement": 0.5}, ["pulse.decrement", "'step'"]),
    ({"amplitude": 1e9, "shape": "step", "cycles": 2}, ["pulse.cycles", "never ends"]),
    ({"shape": "table", "time": [0, 1e-6], "pressure": [0, 1e9], "cycles": 2}, ["pulse.cycles", "'table'"]),
    ({"shape": "table", "time": [0, 1e-6], "pressure": [0, 1e9], "decrement": 0.5}, ["pulse.decrement"]),
    ({"shape": "table", "time": [0, 1e-6], "current": [0, 1e3]}, ["pulse.current", "'table'"]),
    ({"shape": "table", "time": [0, 1e-6], "pressure": [0, 1e9], "field_per_ampere": 10.0},
     ["pulse.field_per_ampere"]),
    ({"shape": "table", "time": [0, 1e-6]}, ["pulse.file", "pulse.pressure"]),
    ({"shape": "table", "time": [0, 1e-6], "pressure": [0, 1e9, 2e9]}, ["as many points", "2 and 3"]),
    ({"shape": "table", "time": [0, 1e-6], "pressure": [0, "x"]}, ["pulse.pressure[1]", "must be a number"]),
    ({"shape": "table", "time": [0, 2e-6, 1e-6], "pressure": [0, 1, 2]}, ["point 3", "increase"]),
    ({"shape": "table", "time": [0, 1e-6], "pressure": [0, -1]}, ["point 2", "negative"]),
    ({"shape": "table", "time": [0, math.inf], "pressure": [0, 1]}, ["pulse.time[1]", "finite"]),
    ({"shape": "table", "time": [0, 1e-6], "pressure": [0, 1e9], "amplitude": 1e9, "scale": 2.0},
     ["pulse.amplitude", "pulse.scale", "give one"]),
    ({"shape": "table", "time": [0, 1e-6], "pressure": [0, 1e9], "scale": 0.0}, ["pulse.scale", "> 0"]),
    ({"shape": "table", "time": [0, 1e-6], "pressure": [0, 1e9], "scale": 2e3}, ["peak pressure", "1e+12"]),
    ({"shape": "table", "time": [0, 1e-6], "pressure": [0, 1e9], "file": "x.csv"}, ["pulse.file", "one way"]),
    ({"shape": "table", "time": [0, 1e-6], "pressure": [0, 1e9], "sha256": "ab"}, ["pulse.sha256"]),
    ({"shape": "current", "time": [0, 1e-6], "current": [0, 1e3]}, ["pulse.field_per_ampere"]),
    ({"shape": "current", "time": [0, 1e-6], "current": [0, 1e3], "field_per_ampere": -1.0},
     ["pulse.field_per_ampere", "> 0"]),
    ({"shape": "current", "time": [0, 1e-6], "pressure": [0, 1e9], "field_per_ampere": 1.0},
     ["pulse.pressure", "'current'"]),
    ({"shape": "sin2", "amplitude": 1e9, "period": 1e-5, "file": "x.csv"}, ["pulse.file", "'sin2'"]),
    ({"shape": "tabel", "time": [0, 1e-6], "pressure": [0, 1e9]}, ["pulse.shape", "did you mean 'table'"]),
])
def test_bad_pulse_keys_are_refused_naming_the_key(pulse, words):
    with pytest.raises(SceneError) as err:
        pulse_scene(**pulse)
    for w in words:
        assert w in str(err.value), (w, str(err.value))


@pytest.mark.parametrize("cli,argv", [
    ("lumped", ["design-chart", "{scene}", "--densities", "3.0g/cm3", "--out", "{out}", "--quiet"]),
    ("fem", ["run", "{scene}", "--out", "{out}"]),
    ("comparisons", ["crosscheck", "{scene}", "--out", "{out}", "--quiet"]),
])
@pytest.mark.parametrize("text", ["t [us], p [MPa]\n0, 0\n5, -3\n9, 4\n", "t [us], p\n0, 0\n1, 1\n"])
def test_every_cli_refuses_a_bad_trace_with_exit_2_and_writes_nothing(tmp_path, capsys, monkeypatch, cli,
                                                                       argv, text):
    from test_cli_convention import call, one_error_line

    monkeypatch.chdir(ROOT)
    trace_file(tmp_path, text)
    scene = write_scene(tmp_path, 'shape = "table"\nfile = "trace.csv"')
    out = tmp_path / "out"
    code, _, err = call(capsys, cli, *[a.format(scene=scene, out=out) for a in argv])
    assert code == 2
    one_error_line(err, "pulse.file", "trace.csv")
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.toml", "trace.csv"]
