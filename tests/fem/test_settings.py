"""The FE's [fem] section, read by the FE-aware scene loader: every key validated, bad ones refused
naming the key, and kept through overrides."""
import pytest

from fem.settings import SECTION, FemSettings, load_scene, scene_from_dict
from helpers import ROOT, scene_dict
from lumped.scene import SceneError, with_overrides

BAD = [
    ({"fem.integrator": "rk4"}, "fem.integrator' must be one of"),
    ({"fem.elements_powder": 0}, "fem.elements_powder' must be a whole number >= 1"),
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
    with pytest.raises(SceneError, match="fem.cfl' must be at most 1"):
        with_overrides(s, {"fem.cfl": 2.0})
    assert t.to_dict()["fem"]["elements_powder"] == 12
    assert scene_from_dict(t.to_dict()).hash() == t.hash()


def test_a_scene_read_by_the_lumped_loader_is_validated_by_the_fe_at_its_edge():
    """``lumped.scene.load_scene`` keeps ``[fem]`` as plain data (or none): the FE's entries
    (``fem.prepare``, ``fem.run``, ``fem.refine.refined_plans``) validate it once, the same as the
    FE loader does, and refuse a bad key naming it (it was an AttributeError deep in the model)."""
    import fem
    from fem.refine import refined_plans
    from lumped.scene import load_scene as lumped_load
    from lumped.scene import scene_from_dict as lumped_from_dict

    over = {"fem.elements_powder": 8}
    plain = lumped_load(ROOT / "scenes/default.toml", over)
    assert plain.fem == {"elements_powder": 8}  # plain data: not the FE's business yet
    plan = fem.prepare(plain)
    assert isinstance(plan.scene.fem, FemSettings) and plan.scene.fem.elements_powder == 8
    assert plan.scene == load_scene(ROOT / "scenes/default.toml", over)
    assert [p.elements_powder for p in refined_plans(plain, 2)] == [8, 16]
    no_fem = lumped_load(ROOT / "scenes/default.toml")
    no_fem = lumped_from_dict({k: v for k, v in no_fem.to_dict().items() if k != "fem"})
    with pytest.raises(AttributeError):
        no_fem.fem  # noqa: B018 (no [fem] at all)
    assert fem.prepare(no_fem).scene.fem == FemSettings()
    with pytest.raises(SceneError, match="fem.cfl' must be at most 1"):
        fem.prepare(lumped_load(ROOT / "scenes/default.toml", {"fem.cfl": 3}))


@pytest.mark.parametrize("over, changes", [
    ({}, {"refinement": 2.0}),
    ({"fem.elements_powder": 12, "fem.elements_shell": 5}, {"refinement": 0.5, "elements_powder": 6,
                                                           "elements_shell": 2}),
    ({"fem.refinement": 2}, {"refinement": 4.0, "integrator": "implicit", "dt": 1e-7}),
    ({"geometry.shell_radius": 10e-3, "pulse.cycles": 1}, {"integrator": "explicit", "cfl": 0.5}),
])
def test_with_settings_is_the_scene_with_overrides_gives(over, changes):
    """Replacing the parsed [fem] section (fem.settings.with_settings, what fem.refine.refined uses)
    gives the scene, the input and the hash that a round trip through the input does."""
    from fem.settings import with_settings

    s = load_scene(ROOT / "scenes/default.toml", over)
    new = with_settings(s, **changes)
    old = with_overrides(s, {f"fem.{k}": v for k, v in changes.items()})
    assert new == old and new.raw == old.raw and new.hash() == old.hash() and new.sections == old.sections
    assert all(getattr(new.fem, k) == v for k, v in changes.items()) and s.fem == load_scene(
        ROOT / "scenes/default.toml", over).fem  # the scene it started from is unchanged
    assert with_overrides(new, {"pulse.cycles": 2}) == with_overrides(old, {"pulse.cycles": 2})


def test_with_settings_validates_the_section_again():
    from fem.settings import with_settings

    s = load_scene(ROOT / "scenes/default.toml")
    with pytest.raises(SceneError, match="fem.cfl' must be at most 1"):
        with_settings(s, cfl=2.0)
    with pytest.raises(SceneError, match="fem.integrator' must be one of"):
        with_settings(s, integrator="rk4")
    with pytest.raises(TypeError):  # not a key of [fem]
        with_settings(s, elements=3)
