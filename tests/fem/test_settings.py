"""The FE's [fem] section, read by the FE-aware scene loader: every key validated, bad ones refused
naming the key, and kept through overrides."""
import pytest

from fem.settings import SECTION, FemSettings, load_scene, scene_from_dict
from helpers import ROOT, scene_dict
from lumped.scene import SceneError, with_overrides

BAD = [
    ({"fem.integrator": "rk4"}, "fem.integrator' must be one of"),
    ({"fem.elements_powder": 0}, "fem.elements_powder' must be > 0"),
    ({"fem.elements_powdr": 10}, "unknown scene key 'fem.elements_powdr' (did you mean 'elements_powder'?)"),
    ({"extra.key": 1}, "unknown scene key 'extra'"),
]


@pytest.mark.parametrize("override,message", BAD)
def test_bad_fem_input_is_refused_naming_the_key(override, message):
    with pytest.raises(SceneError) as err:
        load_scene(ROOT / "scenes/default.toml", override)
    assert message in str(err.value)


def test_fem_section_is_settings_with_defaults_and_survives_overrides():
    s = scene_from_dict(scene_dict())  # no [fem] table: the defaults
    assert s.fem == FemSettings() and s.sections == (SECTION,)
    s = load_scene(ROOT / "scenes/default.toml", {"fem.elements_powder": 12})
    t = with_overrides(s, {"pulse.cycles": 1})
    assert isinstance(t.fem, FemSettings) and t.fem.elements_powder == 12
    with pytest.raises(SceneError, match="fem.cfl' must lie in"):
        with_overrides(s, {"fem.cfl": 2.0})
    assert t.to_dict()["fem"]["elements_powder"] == 12
    assert scene_from_dict(t.to_dict()).hash() == t.hash()
