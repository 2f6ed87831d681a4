"""The sweep tests' fake model (:mod:`sweep_fake`): deterministic, JSON-able, fails on demand."""
import json

import pytest

from fem.settings import load_scene
from helpers import ROOT
from sweep_fake import fake_model


def test_fake_model_is_deterministic_and_fails_on_demand(monkeypatch):
    scene = load_scene(ROOT / "scenes" / "default.toml")
    a, b = fake_model(scene), fake_model(scene)
    assert a == b and json.loads(json.dumps(a)) == a
    monkeypatch.setenv("SWEEP_FAKE_FAIL", repr(scene.pulse.amplitude))
    with pytest.raises(RuntimeError, match="fake failure"):
        fake_model(scene)
