"""The examples (``examples/*.py``) are documentation that runs: each is executed as a user runs it
(``python examples/NAME.py OUT`` from the repository root, in a subprocess) and must exit 0, write
the files it promises and print numbers that obey the physics it illustrates. Each example cites a
docs page that exists and is listed in examples/README.md."""
import json
import os
import re
import subprocess
import sys

import pytest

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


@pytest.mark.parametrize("name", sorted(CHECKS))
def test_example_runs(name, tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg",
               PYTHONPATH=os.pathsep.join([str(ROOT)] + [p for p in [os.environ.get("PYTHONPATH")] if p]))
    p = subprocess.run([sys.executable, str(EXAMPLES / f"{name}.py"), str(tmp_path)], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, f"exit {p.returncode}\n{p.stdout}\n{p.stderr}"
    CHECKS[name](p.stdout, tmp_path)
