"""The examples (``examples/*.py``) are documentation that runs: each defines ``main(out)`` (what
``python examples/NAME.py OUT`` runs from the repository root), which the tests import and call,
asserting on the values it returns and the files it writes: the physics it illustrates and the
numbers the docs state. Each example cites a docs page that exists and is listed in
examples/README.md."""
import importlib.util
import json
import math
import re

import numpy as np
import pytest
from scipy.constants import mu_0

from helpers import ROOT

EXAMPLES = ROOT / "examples"
PNG = b"\x89PNG\r\n\x1a\n"
#: The published AM threshold minimum (docs/model.md, "Figures of the paper and published numbers").
AM_P_M0_MIN = 1.11e9
AM_T_MIN = 29e-6
#: The default scene's lumped end density (kg/m^3), as the README's main job states it.
DEFAULT_RHO_END = 2908.2


def png(path):
    assert path.is_file(), f"{path} was not written"
    assert path.read_bytes()[:8] == PNG, f"{path} is not a PNG"


def check_lumped_run(values, tmp):
    scene, r, hard = values
    rho0, rho_max = scene.powder.rho0, scene.powder.rho_max
    assert (rho0, rho_max) == pytest.approx((1675.4, 3660.0))  # AM (docs/powders.md)
    assert rho0 < r.rho_end < rho_max
    assert r.rho_end == pytest.approx(DEFAULT_RHO_END, abs=0.05)
    assert r.ended_by == "rest"  # 0.5 GPa lies below the threshold: it comes to rest
    assert r.t_compacted <= r.t_end and r.stops >= 1
    assert r.theta_end == pytest.approx(1 - r.rho_end / rho_max, rel=1e-12)  # rho = rho_max (1 - theta)
    # 2 GPa lies above the threshold (about 1.11 GPa at 29 us): full density and an elastic impact
    assert hard.ended_by == "zero_porosity" and hard.reached_zero
    assert hard.rho_end == pytest.approx(rho_max, rel=1e-4)
    assert hard.impact_speed > 0
    summary = json.loads((tmp / "lumped_run.json").read_text())
    assert summary == r.summary()


def check_threshold_curve(values, tmp):
    periods, thresholds = values
    assert len(periods) == len(thresholds) == 5
    i = min(range(5), key=thresholds.__getitem__)
    assert periods[i] == pytest.approx(AM_T_MIN)  # the minimum is an inner point, at the published period
    assert thresholds[i] == pytest.approx(AM_P_M0_MIN, rel=0.01)
    assert all(a > b for a, b in zip(thresholds[:i], thresholds[1:i + 1], strict=True))  # falls to it
    assert all(a < b for a, b in zip(thresholds[i:-1], thresholds[i + 1:], strict=True))  # rises after
    png(tmp / "threshold_curve.png")


def check_fem_profile(values, tmp):
    plan, r, pictures = values
    assert abs(r.rho_end - plan.lumped.rho_end) / plan.lumped.rho_end < 0.01  # docs/results.md: ~0.2 %
    assert r.theta_min < plan.lumped.theta_end < r.theta_max  # a non-uniform field around the uniform value
    assert abs(r.energy_residual) < 1e-4  # energy balance
    assert r.ended_by == "rest"
    assert [t * 1e6 for t in pictures.times] == pytest.approx([5.0, 15.0, 30.0], abs=1.0)  # nearest frames
    summary = json.loads((tmp / "fem_run" / "summary.json").read_text())
    assert summary["rho_end"] == pytest.approx(r.rho_end, rel=1e-12)
    assert (tmp / "fem_run" / "result.xdmf").is_file()
    png(tmp / "fem_run.png")
    png(tmp / "fem_run_profiles.png")


def check_crosscheck(values, tmp):
    cc = values
    parts = cc.split.parts()
    assert set(parts) == {"uniformity", "elastic", "recompaction"}
    assert abs(cc.rel_diff) < 0.01  # the mean densities agree to well within 1 %
    assert cc.rel_err < abs(cc.rel_diff)  # even coarse meshes resolve the difference
    assert cc.rel_diff == pytest.approx((cc.extrapolation.value - cc.lumped.rho_end) / cc.lumped.rho_end)
    # the later humps of the endless train press the sprung-back compact denser (docs/fem.md)
    assert parts["recompaction"][0] > parts["recompaction"][1]
    # springback within one pulse leaves the elastic compact less dense than the stiff one
    assert parts["elastic"][0] < -parts["elastic"][1]
    assert cc.split.dominant_cause in {"uniformity", "elastic", "recompaction", "none"}
    d = tmp / "crosscheck"
    assert "## Split by cause" in (d / "report.md").read_text()
    assert (d / "crosscheck.csv").is_file()
    for name in ("crosscheck_causes.png", "crosscheck_history.png", "crosscheck_theta.png"):
        png(d / name)


def check_dask_sweep(values, tmp):
    from comparisons.sweeps.store import Store
    from lumped.scene import load_scene
    from lumped.solver import solve

    first, again = values[0]
    assert (first.n_cases, first.stored_before, first.ran, first.failed) == (9, 0, 9, 0)
    assert (again.n_cases, again.stored_before, again.ran) == (9, 9, 0)  # the sweep resumes
    rows = sorted(values[1], key=lambda r: r["inputs"]["axes"]["pulse.amplitude"])
    assert len(rows) == 9 and all(r["status"] == "ok" for r in rows)
    assert all(r["results"]["ended_by"] == "rest" for r in rows)
    rho = [r["results"]["rho_end"] for r in rows]
    assert all(a < b for a, b in zip(rho, rho[1:], strict=False))  # Fig. 2: denser with the amplitude
    # the case at the default scene's own pulse (0.5 GPa) is the plain lumped run of that scene
    at_default = next(r for r in rows if r["inputs"]["axes"]["pulse.amplitude"] == pytest.approx(0.5e9))
    assert at_default["results"]["rho_end"] == pytest.approx(
        solve(load_scene(ROOT / "scenes/default.toml")).rho_end, rel=1e-12)
    with Store(tmp / "sweep.sqlite", create=False) as st:
        assert len(st.rows("lumped")) == 9
    assert (tmp / "sweep.toml").is_file()


def check_design(values, tmp):
    lum, d = values
    target = 3000.0
    assert lum.rho_end == pytest.approx(target, abs=0.1)
    assert lum.p_m < lum.p_m0 and lum.margin > 0  # a density below full density: below the threshold
    assert d.converged and d.reachable
    assert abs(d.rho_fem - target) <= 1e-3 * target  # within the design's tolerance
    assert d.rho_fem_err < 1e-3 * target
    assert abs(d.p_m_fem / lum.p_m - 1) < 0.02  # the FE corrects the lumped pulse little (0.2 % in density)
    assert (tmp / "design.sqlite").is_file()


CHECKS = {"ex01_lumped_run": check_lumped_run, "ex02_threshold_curve": check_threshold_curve,
          "ex03_fem_profile": check_fem_profile, "ex04_crosscheck": check_crosscheck,
          "ex05_dask_sweep": check_dask_sweep, "ex06_design": check_design}


def check_rlc_trace(ns, tmp):
    """The synthetic discharge: its file is the shipped trace, labelled synthetic; read as a scene's
    current trace, its pressure's first hump lasts the circuit's half-period pi / omega and each
    hump's peak is the decrement exp(-2 beta T) times the previous one's (docs/model.md)."""
    from lumped.pulse import pressures
    from lumped.scene import load_scene

    written = (tmp / "rlc_trace.csv").read_text()
    assert written == (ROOT / "scenes" / "rlc_trace.csv").read_text()  # the shipped file is its output
    assert written.startswith("# SYNTHETIC") and "NOT a measurement" in written.splitlines()[0]
    T, beta, omega = ns["T"], ns["beta"], ns["omega"]
    assert omega ** 2 + beta ** 2 == pytest.approx(1 / (ns["L"] * ns["C"]), rel=1e-12)
    assert ns["decrement"] == pytest.approx(math.exp(-2 * beta * math.pi / omega), rel=1e-12)
    scene = load_scene(ROOT / "scenes" / "rlc.toml")
    assert scene.pulse.period == pytest.approx(T, abs=ns["dt"])  # the first zero of the current
    t = np.arange(0.0, 7 * T, T / 2000)
    p = pressures(t, scene.pulse.load())
    peaks = np.array([p[(t >= k * T) & (t < (k + 1) * T)].max() for k in range(6)])
    np.testing.assert_allclose(peaks[1:] / peaks[:-1], ns["decrement"], rtol=2e-3)  # sampled at 25 ns
    k = ns["turns_per_metre"]
    peak = 0.5 * mu_0 * (k * np.abs(ns["current"]).max()) ** 2  # the trace's peak pressure (kA to 1e-6)
    assert scene.pulse.amplitude == pytest.approx(peak, rel=1e-6)


def check_rlc_pulse(ns, tmp):
    """The synthetic discharge cross-checked and designed for: the split adds up, its one pulse is
    the trace cut at its first hump and the later humps recompact; the FE-corrected design meets
    its target within 0.1 % in an independent FE run at the designed pulse, whose scale on the
    trace as measured gives that peak pressure."""
    import fem
    from lumped.scene import scene_from_dict, with_pulse

    cc, d, scene, target = ns["cc"], ns["d"], ns["scene"], ns["target"]
    parts = cc.split.parts()
    assert sum(v for v, _ in parts.values()) == pytest.approx(cc.rel_diff, abs=1e-15)
    r, err = parts["recompaction"]
    assert r > 2 * err > 0  # the decaying humps still press the compact denser
    one = cc.split.one.scene.pulse
    assert one.shape == "current" and one.trace.time.size < scene.pulse.trace.time.size
    assert one.trace.t[-1] == pytest.approx(scene.pulse.period, rel=1e-12)
    assert all(x["ended_by"] == "rest" for x in cc.fem_rows)
    assert (tmp / "rlc_crosscheck" / "report.md").is_file()
    assert d.converged and d.reachable and abs(d.rho_fem / target - 1) <= 1e-3
    coarse = ns["coarse"]
    check = fem.run(with_pulse(coarse, d.p_m_fem))  # the scene at the design's peak pressure
    assert abs(check.rho_end / target - 1) <= 1e-3, check.rho_end
    raw = coarse.to_dict()
    raw["pulse"] = {k: v for k, v in raw["pulse"].items() if k != "amplitude"} | {"scale": d.scale_fem}
    assert scene_from_dict(raw).pulse.amplitude == pytest.approx(d.p_m_fem, rel=1e-12)
    assert d.scale_lumped == pytest.approx(math.sqrt(d.p_m_lumped / scene.pulse.amplitude), rel=1e-12)


CHECKS |= {"ex07_rlc_trace": check_rlc_trace, "ex08_rlc_pulse": check_rlc_pulse}


def test_every_example_is_checked_documented_and_short():
    scripts = sorted(p.stem for p in EXAMPLES.glob("*.py"))
    assert scripts == sorted(CHECKS)
    listing = (EXAMPLES / "README.md").read_text()
    for name in scripts:
        text = (EXAMPLES / f"{name}.py").read_text()
        assert text.startswith('"""'), f"{name}: no docstring"
        pages = re.findall(r"docs/[\w-]+\.md", text)
        assert pages, f"{name}: its docstring cites no docs page"
        assert all((ROOT / p).is_file() for p in pages), pages
        assert len(text.splitlines()) <= 70, f"{name}: more than a few dozen lines"
        assert f"{name}.py" in listing, f"{name} is not listed in examples/README.md"
        # a script as the docstring says (python examples/NAME.py [OUT]) and a function the tests call
        assert re.search(r"^def main\(out\):$", text, re.M), f"{name}: no main(out)"
        script = 'main(Path(sys.argv[1] if len(sys.argv) > 1 else "out/examples"))'
        assert text.rstrip().endswith(script), f"{name}: does not end by running main as a script"


@pytest.mark.parametrize("name", sorted(CHECKS))
def test_example_runs(name, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)  # as a user runs them: from the repository root
    monkeypatch.setenv("MPLBACKEND", "Agg")
    spec = importlib.util.spec_from_file_location(f"examples_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    CHECKS[name](module.main(tmp_path), tmp_path)
