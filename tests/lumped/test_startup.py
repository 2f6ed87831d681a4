"""A fast run's start-up (issue 27): ``python -m lumped run`` loads neither numba nor the FE nor the
plotting; the kernel's interpreted and compiled runs (base.compiled, lumped.kernel) agree to
rounding; a run longer than the interpreted budget, or one the interpreter cannot follow, goes on
compiled with the same result. (Its time is benchmarks/bench_startup.py's, not a test's.)"""
import subprocess
import sys

import pytest

from base.compiled import Kernel, interpreted, is_interpreted
from helpers import ROOT
from lumped import kernel
from lumped.scene import load_scene, with_overrides
from lumped.solver import Prepared

HEAVY = ("numba", "matplotlib", "fem", "comparisons", "tqdm", "skfem", "pyvista")

PROBE = """
import atexit, sys
def loaded():
    print("LOADED", ",".join(sorted({m.split(".")[0] for m in sys.modules} & set(%r))), file=sys.stderr)
atexit.register(loaded)
sys.argv = ["python -m lumped", "run", %r]
import runpy
runpy.run_module("lumped", run_name="__main__", alter_sys=True)
"""


def test_lumped_run_imports_no_numba_fem_or_plotting():
    p = subprocess.run([sys.executable, "-c", PROBE % (HEAVY, str(ROOT / "scenes" / "default.toml"))],
                       cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert "end density   2.9082 g/cm^3" in p.stdout and "validity" in p.stdout  # the run's full answer
    line = [x for x in p.stderr.splitlines() if x.startswith("LOADED")]
    assert line == ["LOADED "], p.stderr  # none of HEAVY


SCENES = {"default (rest)": {},
          "zero porosity": {"pulse.amplitude": 2e9},
          "step pulse": {"pulse.shape": "step"},
          "creep, 1 us train": {"pulse.amplitude": 0.1e9, "pulse.period": 1e-6},
          "no shell": {"geometry.shell_radius": 10e-3}}


@pytest.fixture(scope="module")
def base_scene():
    return load_scene(ROOT / "scenes" / "default.toml")


@pytest.mark.parametrize("name", SCENES)
def test_interpreted_and_compiled_runs_agree_to_rounding(name, base_scene, monkeypatch):
    prep = Prepared(with_overrides(base_scene, SCENES[name]))
    with interpreted():
        a = prep.run()
    monkeypatch.setattr(kernel.Interpreted, "left", 0)  # compiled from the first step
    b = prep.run()
    assert (a.code, a.stops, a.attempts) == (b.code, b.stops, b.attempts)
    for x, y in ((a.t_end, b.t_end), (a.R_end, b.R_end), (a.impact_speed, b.impact_speed)):
        assert x == pytest.approx(y, rel=1e-12, abs=1e-300)


def _fresh_entry(monkeypatch):
    """The kernel's entry as a process that has not imported numba sees it (numba loads it from the
    cache when asked)."""
    real = kernel.run_plain
    entry = Kernel(real.py_func, real.targetoptions)
    monkeypatch.setattr(kernel, "run_plain", entry)
    monkeypatch.setattr(kernel, "numba_loaded", lambda: False)
    return entry


def test_a_run_longer_than_the_interpreted_budget_goes_on_compiled(base_scene, monkeypatch):
    prep = Prepared(base_scene)
    monkeypatch.setattr(kernel.Interpreted, "left", 0)
    ref = prep.run()
    entry = _fresh_entry(monkeypatch)
    monkeypatch.setattr(kernel.Interpreted, "left", 5)  # the default scene takes 20 attempts
    e = prep.run()
    assert kernel.Interpreted.left == 0 and entry.compiled  # 5 interpreted, the rest compiled
    assert (e.code, e.stops, e.attempts) == (ref.code, ref.stops, ref.attempts)
    assert e.R_end == pytest.approx(ref.R_end, rel=1e-12) and e.t_end == pytest.approx(ref.t_end, rel=1e-12)


def test_a_short_run_in_a_fresh_process_is_interpreted_whole(base_scene, monkeypatch):
    entry = _fresh_entry(monkeypatch)
    monkeypatch.setattr(kernel.Interpreted, "left", kernel.INTERPRETED_STEPS)
    e = Prepared(base_scene).run()
    assert not entry.compiled  # nothing compiled was loaded
    assert kernel.Interpreted.left == kernel.INTERPRETED_STEPS - e.attempts


def test_where_the_interpreter_raises_the_run_is_made_again_compiled(base_scene, monkeypatch):
    """Python raises where numba's error_model="numpy" gives inf or nan (1/0, sqrt(-1)): the call is
    run again compiled from its start, and the process stops interpreting."""
    prep = Prepared(base_scene)
    monkeypatch.setattr(kernel.Interpreted, "left", 0)
    ref = prep.run()
    real = kernel.run_plain

    class Strict:  # interpreted, it meets a ZeroDivisionError; compiled, the real kernel
        compiled = False

        def __call__(self, *args):
            if is_interpreted():
                raise ZeroDivisionError("float division by zero")
            return real(*args)

    monkeypatch.setattr(kernel, "run_plain", Strict())
    monkeypatch.setattr(kernel, "numba_loaded", lambda: False)
    monkeypatch.setattr(kernel.Interpreted, "left", kernel.INTERPRETED_STEPS)
    e = prep.run()
    assert kernel.Interpreted.left == 0
    assert e == ref
