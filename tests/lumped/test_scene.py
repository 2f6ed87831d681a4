"""Scenes: loading, overrides, validation (bad input refused with one clear message)."""
import dataclasses
import json
import subprocess
import sys

import pytest

from helpers import ROOT, scene_dict
from lumped.scene import SceneError, load_scene, parse_overrides, scene_from_dict, with_overrides


def test_default_scene_loads_with_builtin_powder():
    s = load_scene(ROOT / "scenes/default.toml")
    assert s.powder.name == "AM" and s.powder.rho_max == 3660.0
    assert s.geometry.has_rod and s.geometry.has_shell
    assert s.pulse.shape == "sin2" and s.pulse.cycles is None
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.pulse.amplitude = 1.0


def test_overrides_and_round_trip_and_hash():
    s = load_scene(ROOT / "scenes/default.toml",
                   parse_overrides(["pulse.amplitude=1.5e9", "powder.name=alpha-AM", "powder.theta0=0.6",
                                    "pulse.cycles=2"]))
    assert s.pulse.amplitude == 1.5e9 and s.powder.name == "alpha-AM" and s.powder.theta0 == 0.6
    assert s.powder.rho_max == 3986.0 and s.pulse.cycles == 2
    again = scene_from_dict(json.loads(json.dumps(s.to_dict())))
    assert again.to_dict() == s.to_dict() and again.hash() == s.hash()
    assert with_overrides(s, {"pulse.period": 1e-5}).hash() != s.hash()
    assert with_overrides(s, {"powder.name": "AM"}).powder.rho_max == 3660.0


def test_custom_powders_table_and_compaction_curve():
    d = scene_dict()
    d["powder"] = {"name": "mine", "rho_max": 4000.0, "theta0": 0.5,
                   "hardening": {"kind": "table", "Gamma0": [0, 0.5, 1.0], "tau0": [0, 0.8e9, 1e9]}}
    assert scene_from_dict(d).powder.hardening.tau0_max == 1e9
    d["powder"]["hardening"] = {"kind": "compaction_curve", "rho": [2200.0, 2600.0, 3000.0],
                                "p": [0.1e9, 0.3e9, 0.8e9]}
    s = scene_from_dict(d)
    assert s.powder.hardening.tau0(0.0) == 0.0 and s.powder.hardening.tau0_max > 0


BAD = [
    ({"pulse.perod": 1e-5}, "did you mean 'period'"),
    ({"geometry.radius": 1.0}, "unknown scene key 'geometry.radius'"),
    ({"powder.name": "AMX"}, "unknown powder 'AMX'"),
    ({"geometry.rod_radius": 0.01}, "rod_radius' must be < powder_radius"),
    ({"geometry.rod_radius": 1e-300}, "must be 0 (no rod) or at least 1e-6 powder_radius"),
    ({"geometry.shell_radius": 0.009}, "shell_radius' must be >= powder_radius"),
    ({"pulse.period": 0.0}, "pulse.period' must be > 0"),
    ({"pulse.period": -1e-6}, "pulse.period' must be > 0"),
    ({"geometry.powder_radius": -0.01}, "powder_radius' must be at least 1e-06 m"),
    ({"powder.theta0": 1.0}, "theta0' must be at most 0.99"),
    ({"powder.theta0": 0.0}, "theta0' must be at least 0.001"),
    ({"pulse.shape": "square"}, "pulse.shape' must be one of"),
    ({"pulse.cycles": 1.5}, "whole number"),
    ({"pulse.amplitude": "big"}, "must be a number"),
    ({"pulses.amplitude": 1e9}, "unknown scene key 'pulses' (did you mean 'pulse'?)"),
]


@pytest.mark.parametrize("override,message", BAD)
def test_bad_input_is_refused_naming_the_key(override, message):
    with pytest.raises(SceneError) as err:
        load_scene(ROOT / "scenes/default.toml", override)
    assert message in str(err.value)


def test_a_section_no_parser_owns_is_kept_as_plain_data():
    """The lumped loader does not validate the sections of the layers above (the FE's [fem]): it keeps
    them as given, in the scene's plain data and its hash; a given Section validates its own."""
    from lumped.scene import Section

    s = load_scene(ROOT / "scenes/default.toml", {"fem.not_checked_here": 3})
    assert s.fem["not_checked_here"] == 3 and s.to_dict()["fem"]["not_checked_here"] == 3
    assert with_overrides(s, {"fem.not_checked_here": 4}).hash() != s.hash()
    seen = []

    def parse(table, pulse):
        seen.append(pulse.period)
        if table.get("level", 1) < 1:
            raise SceneError("scene key 'extra.level' must be >= 1")
        return dict(table, parsed=True)

    extra = Section("extra", frozenset({"level"}), parse)
    s = scene_from_dict({**scene_dict(T=7e-6), "extra": {"level": 2}}, sections=[extra])
    assert s.extra == {"level": 2, "parsed": True} and seen == [7e-6]
    assert with_overrides(s, {"pulse.period": 8e-6}).extra["parsed"] and seen == [7e-6, 8e-6]
    with pytest.raises(SceneError, match="extra.level' must be >= 1"):
        with_overrides(s, {"extra.level": 0})
    with pytest.raises(SceneError, match=r"unknown scene key 'extra.levl' \(did you mean 'level'\?\)"):
        with_overrides(s, {"extra.levl": 0})
    with pytest.raises(SceneError, match="unknown scene key 'other'"):  # with sections: every one known
        scene_from_dict({**scene_dict(), "other": {}}, sections=[extra])
    assert scene_from_dict(scene_dict(), sections=[extra]).extra == {"parsed": True}  # absent: parsed from {}


def test_step_with_cycles_and_missing_sections_refused():
    with pytest.raises(SceneError, match="cycles"):
        scene_from_dict(scene_dict(shape="step", cycles=1))
    d = scene_dict()
    del d["pulse"]
    with pytest.raises(SceneError, match=r"missing scene section '\[pulse\]'"):
        scene_from_dict(d)


def test_cli_refuses_bad_input_with_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[geometry\nrod_radius = 1")
    for args in (["run", str(bad)], ["run", str(ROOT / "scenes/default.toml"), "--set", "pulse.perod=1"],
                 ["threshold", str(tmp_path / "missing.toml")]):
        p = subprocess.run([sys.executable, "-m", "lumped", *args], capture_output=True, text=True, cwd=ROOT)
        assert p.returncode == 2
        assert p.stderr.startswith("error: ") and "Traceback" not in p.stderr and p.stdout == ""
