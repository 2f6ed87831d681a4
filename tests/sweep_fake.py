"""A fake model for the sweep engine's tests (``--model sweep_fake:fake_model``), and the fixtures
the sweep tests share. Behaviour on demand, through environment variables (inherited by
local worker processes and by the CLI run as a subprocess):

- ``SWEEP_FAKE_SLEEP``: seconds to sleep per case;
- ``SWEEP_FAKE_FAIL``: comma-separated pulse amplitudes (Pa) at which the model raises;
- ``SWEEP_FAKE_DIE`` / ``SWEEP_FAKE_INTERRUPT``: ``AMPLITUDE:MARKER_FILE``: at that amplitude, the
  first time (the marker file does not exist yet; it is written with the case's period), kill the
  worker process (``os._exit``) / raise KeyboardInterrupt;
- ``SWEEP_FAKE_DIE_ALWAYS``: a pulse amplitude (Pa) at which the worker process dies every time.
"""
import os
import subprocess
import sys
import time
from pathlib import Path

from helpers import ROOT

TESTS = Path(__file__).resolve().parent  # on sys.path through pytest's pythonpath; children get PYTHONPATH

FAKE = "sweep_fake:fake_model"


def _once(var, amplitude, period=None):
    """True the first time a case at ``amplitude`` comes (the marker file written, holding the
    case's ``period``, so that a test knows which of the cases at that amplitude it was)."""
    spec = os.environ.get(var)
    if not spec:
        return False
    amp, _, marker = spec.partition(":")
    if float(amp) != amplitude or os.path.exists(marker):
        return False
    Path(marker).write_text(repr(period))
    return True


def fake_model(scene):
    p_m, T = scene.pulse.amplitude, scene.pulse.period
    if os.environ.get("SWEEP_FAKE_DIE_ALWAYS") and float(os.environ["SWEEP_FAKE_DIE_ALWAYS"]) == p_m:
        os._exit(3)  # at once, while the cases beside it are still running
    time.sleep(float(os.environ.get("SWEEP_FAKE_SLEEP", "0")))
    fail = [float(x) for x in os.environ.get("SWEEP_FAKE_FAIL", "").split(",") if x]
    if p_m in fail:
        raise RuntimeError(f"fake failure at p_m = {p_m!r}")
    if _once("SWEEP_FAKE_DIE", p_m, T):
        os._exit(3)
    if _once("SWEEP_FAKE_INTERRUPT", p_m, T):
        raise KeyboardInterrupt
    return {"rho_end": 1000.0 + p_m / 1e6 + T * 1e6 / 3.0, "reached_zero": p_m > 1e9,
            "series": [p_m, T], "label": scene.powder.name}


def write_spec(path, amplitudes_gpa, periods_us=(20, 30), extra=""):
    path.write_text(f"""
base = "{ROOT / 'scenes' / 'default.toml'}"
[axes]
"pulse.amplitude" = {{values = {list(amplitudes_gpa)}, unit = "GPa"}}
"pulse.period" = {{values = {list(periods_us)}, unit = "us"}}
{extra}
""")
    return path


def cli(*args, env=None, popen=False):
    """Run ``python -m comparisons ARGS`` in a fresh process (own session, so it can be killed whole)."""
    full_env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), str(TESTS)]), **(env or {}))
    cmd = [sys.executable, "-m", "comparisons", *map(str, args)]
    if popen:
        return subprocess.Popen(cmd, cwd=ROOT, env=full_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, start_new_session=True)
    return subprocess.run(cmd, cwd=ROOT, env=full_env, capture_output=True, text=True, timeout=120)
