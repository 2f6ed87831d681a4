import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("MPLBACKEND", "Agg")


def scene_dict(powder="AM", p_m=0.5e9, T=29e-6, r_m=1e-3, R0=10e-3, R_c0=11e-3, **pulse):
    return {"geometry": {"rod_radius": r_m, "powder_radius": R0, "shell_radius": R_c0},
            "powder": {"name": powder}, "pulse": {"amplitude": p_m, "period": T, **pulse}}


def make_scene(**kw):
    from lumped.scene import scene_from_dict

    return scene_from_dict(scene_dict(**kw))


@pytest.fixture
def root():
    return ROOT

# CI runs the property tests on a fixed sequence of examples (reproducible), developers on new ones
from hypothesis import settings as _settings  # noqa: E402

_settings.register_profile("ci", derandomize=True)
if os.environ.get("CI"):
    _settings.load_profile("ci")
