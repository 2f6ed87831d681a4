"""The examples (``examples/*.py``) are documentation that runs: each is executed as a user runs it
(``python examples/NAME.py OUT`` from the repository root, in a subprocess) and must exit 0, write
the files it promises and print numbers that obey the physics it illustrates; or (:data:`VALUES`)
executed in this process as its own ``__main__`` (``runpy``, the same arguments and directory), and
the values it computes (its module's names) checked against the physics and independent runs.
Each example cites a docs page that exists and is listed in examples/README.md."""
import json
import math
import os
import re
import runpy
import subprocess
import sys

import numpy as np
import pytest
from scipy.constants import mu_0

from helpers import ROOT

EXAMPLES = ROOT / "examples"
PNG = b"\x89PNG\r\n\x1a\n"
#: The published AM threshold minimum (docs/model.md, "Figures of the paper and published numbers").
AM_P_M0_MIN = 1.11e9
AM_T_MIN = 29e-6


def numbers(text, name):
    """Every number printed as ``name = VALUE`` (in its printed unit)."""
    return [float(v) for v in re.findall(rf"\b{re.escape(name)} = ([-+]?[0-9.]+(?:e[-+]?[0-9]+)?)", text)]


def number(text, name):
    found = numbers(text, name)
    assert len(found) == 1, f"expected one '{name} = ...' in the output, found {found}:\n{text}"
    return found[0]


def word(text, name):
    found = re.findall(rf"\b{re.escape(name)} = (\w+)", text)
    assert len(found) == 1, f"expected one '{name} = ...' in the output, found {found}:\n{text}"
    return found[0]


def png(path):
    assert path.is_file(), f"{path} was not written"
    assert path.read_bytes()[:8] == PNG, f"{path} is not a PNG"


def check_lumped_run(out, tmp):
    rho0, rho_max = 1.6754, 3.66  # AM, g/cm^3 (docs/powders.md)
    below, above = numbers(out, "rho_end")
    assert rho0 < below < rho_max
    assert re.search(r"ended_by = rest at", out), out  # 0.5 GPa lies below the threshold: it comes to rest
    assert numbers(out, "t_compacted")[0] <= numbers(out, "t_end")[0]
    # 2 GPa lies above the threshold (about 1.11 GPa at 29 us): full density and an elastic impact
    assert re.search(r"at p_m = 2 GPa: .*ended_by = zero_porosity", out), out
    assert above == pytest.approx(rho_max, rel=1e-4)
    assert number(out, "impact_speed") > 0
    summary = json.loads((tmp / "lumped_run.json").read_text())
    assert list(summary) == ["rho_end", "theta_end", "reached_zero", "impact_speed", "t_end", "stops",
                             "ended_by", "t_compacted"]
    assert summary["rho_end"] / 1e3 == pytest.approx(below, abs=1e-4)


def check_threshold_curve(out, tmp):
    rows = [(float(T), float(p)) for T, p in re.findall(r"T = +([0-9.]+) us: p_m0 = ([0-9.]+) GPa", out)]
    assert len(rows) == 5, out
    T_min, p_min = min(rows, key=lambda r: r[1])
    assert T_min == pytest.approx(AM_T_MIN * 1e6)  # the minimum is an inner point, at the published period
    assert p_min == pytest.approx(AM_P_M0_MIN / 1e9, rel=0.01)
    ps = [p for _, p in rows]
    i = ps.index(p_min)
    assert all(a > b for a, b in zip(ps[:i], ps[1:i + 1], strict=True))  # falls towards the minimum
    assert all(a < b for a, b in zip(ps[i:-1], ps[i + 1:], strict=True))  # rises towards quasi-static
    png(tmp / "threshold_curve.png")


def check_fem_profile(out, tmp):
    fe, lumped = (float(v) for v in re.search(r"FE rho_end = ([0-9.]+) g/cm\^3 \(unloaded\) against lumped "
                                              r"([0-9.]+)", out).groups())
    assert abs(fe - lumped) / lumped < 0.01  # the mean densities agree (docs/results.md: to ~0.2 %)
    th_min, th_max, th_lumped = (float(v) for v in re.search(
        r"FE theta from ([0-9.]+) to ([0-9.]+) \(lumped, uniform: ([0-9.]+)\)", out).groups())
    assert th_min < th_lumped < th_max  # a non-uniform field around the uniform value
    assert abs(number(out, "energy_residual")) < 1e-4  # energy balance
    assert word(out, "ended_by") == "rest"
    drawn = [float(t) for t in re.search(r"drawn: .*: ([0-9., ]+) us", out).group(1).split(", ")]
    assert drawn == pytest.approx([5.0, 15.0, 30.0], abs=1.0)  # the nearest written frames
    summary = json.loads((tmp / "fem_run" / "summary.json").read_text())
    assert summary["rho_end"] / 1e3 == pytest.approx(fe, abs=1e-4)
    assert (tmp / "fem_run" / "result.xdmf").is_file()
    png(tmp / "fem_run.png")
    png(tmp / "fem_run_profiles.png")


def check_crosscheck(out, tmp):
    total = re.search(r"rel_diff = ([-+0-9.]+) % \+- ([0-9.]+) %", out)
    rel_diff, rel_err = (float(v) for v in total.groups())
    parts = {c: tuple(float(x) for x in m) for c, *m in
             re.findall(r"^ +(uniformity|elastic|recompaction) +([-+0-9.]+) % \+- ([0-9.]+) %", out, re.M)}
    assert set(parts) == {"uniformity", "elastic", "recompaction"}, out
    assert abs(rel_diff) < 1.0  # the mean densities agree to well within 1 %
    assert rel_err < abs(rel_diff)  # even coarse meshes resolve the difference
    # the later humps of the endless train press the sprung-back compact denser (docs/fem.md)
    assert parts["recompaction"][0] > parts["recompaction"][1]
    # springback within one pulse leaves the elastic compact less dense than the stiff one
    assert parts["elastic"][0] < -parts["elastic"][1]
    assert word(out, "dominant_cause") in {"uniformity", "elastic", "recompaction", "none"}
    d = tmp / "crosscheck"
    assert "## Split by cause" in (d / "report.md").read_text()
    assert (d / "crosscheck.csv").is_file()
    for name in ("crosscheck_causes.png", "crosscheck_history.png", "crosscheck_theta.png"):
        png(d / name)


def check_dask_sweep(out, tmp):
    from comparisons.sweeps.store import Store
    from lumped.scene import load_scene
    from lumped.solver import solve

    assert re.search(r"first run on tcp://[^:]+:\d+: 9 cases: 0 already stored, 9 run now", out), out
    assert re.search(r"again on tcp://[^:]+:\d+: 9 cases: 9 already stored, 0 run now", out), out  # resumes
    rows = re.findall(r"p_m = ([0-9.]+) GPa: ok, rho_end = ([0-9.]+) g/cm\^3, ended_by = rest", out)
    assert len(rows) == 9, out
    rho = [float(r) for _, r in rows]
    assert all(a < b for a, b in zip(rho, rho[1:], strict=False))  # Fig. 2: denser with the amplitude
    # the case at the default scene's own pulse (0.5 GPa) is the plain lumped run of that scene
    at_default = dict(rows)["0.50"]
    assert float(at_default) == pytest.approx(solve(load_scene(ROOT / "scenes/default.toml")).rho_end / 1e3,
                                              abs=1e-4)
    with Store(tmp / "sweep.sqlite", create=False) as st:
        stored = st.rows("lumped")
    assert len(stored) == 9 and all(r["status"] == "ok" for r in stored)
    assert (tmp / "sweep.toml").is_file()


def check_design(out, tmp):
    target = 3.0
    lumped = re.search(r"lumped: p_m = ([0-9.]+) GPa gives rho_end = ([0-9.]+) g/cm\^3; threshold "
                       r"p_m0 = ([0-9.]+) GPa, margin = ([-0-9.]+) %", out)
    p_l, rho_l, p0, margin = (float(v) for v in lumped.groups())
    assert rho_l == pytest.approx(target, abs=1e-4)
    assert p_l < p0 and margin > 0  # a density below full density is reached below the threshold
    fe = re.search(r"FE: p_m = ([0-9.]+) GPa gives rho_fem = ([0-9.]+) \+- ([0-9.]+) g/cm\^3", out)
    p_f, rho_f, err = (float(v) for v in fe.groups())
    assert word(out, "converged") == "True" and word(out, "reachable") == "True"
    assert abs(rho_f - target) <= 1e-3 * target  # within the design's tolerance
    assert err < 1e-3 * target
    assert abs(p_f / p_l - 1) < 0.02  # the FE corrects the lumped pulse by little (0.2 % in density)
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


#: Examples checked on their values, run in this process (see the module).
VALUES = {"ex07_rlc_trace": check_rlc_trace, "ex08_rlc_pulse": check_rlc_pulse}


def test_every_example_is_checked_documented_and_short():
    scripts = sorted(p.stem for p in EXAMPLES.glob("*.py"))
    assert scripts == sorted({**CHECKS, **VALUES})
    listing = (EXAMPLES / "README.md").read_text()
    for name in scripts:
        text = (EXAMPLES / f"{name}.py").read_text()
        assert text.startswith('"""'), f"{name}: no docstring"
        pages = re.findall(r"docs/[\w-]+\.md", text)
        assert pages, f"{name}: its docstring cites no docs page"
        assert all((ROOT / p).is_file() for p in pages), pages
        assert len(text.splitlines()) <= 70, f"{name}: more than a few dozen lines"
        assert f"{name}.py" in listing, f"{name} is not listed in examples/README.md"


@pytest.mark.parametrize("name", sorted(CHECKS))
def test_example_runs(name, tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg",
               PYTHONPATH=os.pathsep.join([str(ROOT)] + [p for p in [os.environ.get("PYTHONPATH")] if p]))
    p = subprocess.run([sys.executable, str(EXAMPLES / f"{name}.py"), str(tmp_path)], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, f"exit {p.returncode}\n{p.stdout}\n{p.stderr}"
    CHECKS[name](p.stdout, tmp_path)


@pytest.mark.parametrize("name", sorted(VALUES))
def test_example_values(name, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    monkeypatch.setattr(sys, "argv", [str(EXAMPLES / f"{name}.py"), str(tmp_path)])
    monkeypatch.setenv("MPLBACKEND", "Agg")
    VALUES[name](runpy.run_path(str(EXAMPLES / f"{name}.py"), run_name="__main__"), tmp_path)
