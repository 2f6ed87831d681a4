"""FE command line, output contract and failure modes."""
import json
import subprocess
import sys

import meshio
import numpy as np
import pytest

from fem import run
from fem.model import build_model
from fem.output import FrameWriter
from fem.result import JSON_KEYS
from fem.settings import load_scene, scene_from_dict
from fem.solver import FemRunError, integrate
from helpers import ROOT
from lumped.scene import SceneError

SMALL = ["--set", "fem.elements_powder=20", "--set", "fem.elements_shell=3", "--set", "fem.t_max=30e-6"]


def cli(*args):
    return subprocess.run([sys.executable, "-m", "fem", *args], capture_output=True, text=True, cwd=ROOT)


def documented_keys():
    """The ``fem run --json`` keys, in order, as docs/fem-usage.md lists them ("`--json` keys (SI;
    ...):" up to the paragraph's next sentence after the list): the backticked names outside the
    parentheses that explain them."""
    import re

    text = (ROOT / "docs" / "fem-usage.md").read_text()
    head = "`--json` keys (SI; `fem.result.JSON_KEYS`):"
    start = text.index(head) + len(head)
    body = text[start:text.index("A mean density is", start)]
    flat, depth = [], 0
    for ch in body:  # drop the (possibly nested) parenthesised explanations
        depth += ch == "("
        if depth == 0:
            flat.append(ch)
        depth -= ch == ")" and depth > 0
    return re.findall(r"`([a-z_]+)`", "".join(flat))


#: ``fem run --json`` keys, in order, read from docs/fem-usage.md (a key dropped from, added to or
#: moved in ``fem.result.JSON_KEYS`` without the documentation must fail here).
DOCUMENTED_KEYS = documented_keys()


def test_the_documented_keys_are_read_from_the_doc():
    """The reader finds the list itself: the keys it must see, and none of the explanations'."""
    assert DOCUMENTED_KEYS[:3] == ["rho_end", "rho_loaded", "theta_min"] and DOCUMENTED_KEYS[-1] == "warnings"
    assert len(DOCUMENTED_KEYS) == len(set(DOCUMENTED_KEYS)) >= 20
    assert "rho_max" not in DOCUMENTED_KEYS and "json" not in DOCUMENTED_KEYS


def test_cli_json_keys_exactly():
    p = cli("run", "scenes/default.toml", *SMALL, "--json")
    assert p.returncode == 0, p.stderr
    data = json.loads(p.stdout)
    assert list(data) == DOCUMENTED_KEYS and list(JSON_KEYS) == DOCUMENTED_KEYS
    assert data["ended_by"] == "time_cap" and data["t_end"] == pytest.approx(30e-6)
    assert 1675.0 < data["rho_end"] < 3660.0
    assert data["theta_min"] <= data["theta_max"] and data["steps"] > 0
    assert data["rho_limit"] is None and isinstance(data["recompaction_rate"], float)  # one window done


def test_cli_human_summary():
    p = cli("run", "scenes/default.toml", *SMALL)
    assert p.returncode == 0, p.stderr
    assert "g/cm^3" in p.stdout and " us " in p.stdout and "GPa" in p.stdout


@pytest.mark.parametrize("setting,key", [
    ("fem.cfl=1.5", "fem.cfl"),
    ("fem.integrator='leapfrog'", "fem.integrator"),
    ("fem.elements_powder=0", "fem.elements_powder"),
    ("fem.elements_shell=2.5", "fem.elements_shell"),
    ("fem.elastic_scale=-1", "fem.elastic_scale"),
    ("fem.hht_alpha=0.2", "fem.hht_alpha"),
    ("fem.viscosity_linear=-0.1", "fem.viscosity_linear"),
    ("fem.t_max=0", "fem.t_max"),
    ("fem.elements=10", "fem.elements"),
    ("fem.dt=29e-6", "fem.dt"),  # one step per period cannot resolve the pulse
    ("fem.rest_tol=0.5", "fem.rest_tol"),
    ("fem.rest_tol=0", "fem.rest_tol"),
])
def test_bad_fem_input_refused(setting, key, capsys, monkeypatch):
    from fem.cli import main

    monkeypatch.chdir(ROOT)
    assert main(["run", "scenes/default.toml", "--set", setting]) == 2
    err = capsys.readouterr().err
    assert key in err and err.strip().count("\n") == 0 and err.startswith("error: ")


def test_bad_input_exit_code_without_traceback():
    p = cli("run", "scenes/default.toml", "--set", "fem.cfl=2")
    assert p.returncode == 2
    assert "Traceback" not in p.stderr and "fem.cfl" in p.stderr


def test_out_dir_contract(tmp_path):
    sc = load_scene(ROOT / "scenes/default.toml", {"fem.elements_powder": 20, "fem.elements_shell": 3,
                                                    "fem.t_max": 20e-6, "fem.output_every": 200})
    r = run(sc, out=tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert list(summary) == DOCUMENTED_KEYS + ["scene", "times"]
    assert summary["scene"] == sc.to_dict()
    assert summary["times"][0] == 0.0 and summary["times"][-1] == pytest.approx(r.t_end)
    assert (tmp_path / "result.h5").exists()
    with meshio.xdmf.TimeSeriesReader(str(tmp_path / "result.xdmf")) as rd:
        pts, cells = rd.read_points_cells()
        assert np.allclose(pts[:, 0], r.r0) and np.all(pts[:, 1:] == 0)
        assert len(cells) == 1 and cells[0].type == "line" and len(cells[0].data) == 23
        assert rd.num_steps == len(summary["times"])
        t, pd, cd = rd.read_data(rd.num_steps - 1)
    assert t == pytest.approx(r.t_end)
    assert set(pd) == {"u", "v"}
    assert set(cd) == {"theta", "rho", "rho_unloaded", "sigma_r", "sigma_theta", "sigma_z", "Gamma0",
                       "plastic", "region"}
    assert np.allclose(pd["u"], r.x - r.r0) and np.allclose(pd["v"], r.v)
    assert np.array_equal(cd["region"][0], np.r_[np.zeros(20), np.ones(3)])
    assert np.allclose(cd["rho"][0], r.rho) and np.allclose(cd["sigma_r"][0], r.sigma[:, 0])
    assert set(np.unique(cd["plastic"][0])) <= {0, 1}


def test_nan_reported_with_time_and_element(tmp_path):
    """A non-finite modulus in one element: the run stops with a message naming the time and the
    element, keeps the frames written, never returns NaNs."""
    sc = load_scene(ROOT / "scenes/default.toml", {"fem.elements_powder": 20, "fem.elements_shell": 3,
                                                    "fem.output_every": 50})
    model = build_model(sc)
    model.Eb[7] = np.nan
    writer = FrameWriter(tmp_path, model.r0, model.region, model.left)
    with pytest.raises(FemRunError) as err:
        integrate(model, sc.fem, writer=writer)
    writer.close()
    msg = str(err.value)
    assert "element 7" in msg and "t = " in msg and " us" in msg
    assert err.value.element == 7
    with meshio.xdmf.TimeSeriesReader(str(tmp_path / "result.xdmf")) as rd:
        assert rd.num_steps >= 1


def test_inverted_element_reported():
    """An absurd pressure (1e4 GPa, beyond what a scene may give: set on the model) crushes an
    element within a step: stopped with the element named."""
    sc = load_scene(ROOT / "scenes/default.toml", {"fem.elements_powder": 10, "fem.elements_shell": 2,
                                                    "fem.cfl": 1.0, "fem.viscosity_linear": 0.0,
                                                    "fem.viscosity_quadratic": 0.0, "fem.t_max": 20e-6})
    model = build_model(sc)
    model.pulse = model.pulse._replace(p_m=1e13)
    with pytest.raises(FemRunError, match=r"inverted element .* in element \d+ \((powder|shell)"):
        integrate(model, sc.fem, integrator="explicit")


def test_implicit_newton_failure_reported(tmp_path):
    sc = load_scene(ROOT / "scenes/default.toml", {"fem.elements_powder": 10, "fem.elements_shell": 2,
                                                    "fem.integrator": "implicit"})
    model = build_model(sc)
    model.Eb[3] = np.inf
    with pytest.raises(FemRunError) as err:
        integrate(model, sc.fem)
    assert "element" in str(err.value) and "t = " in str(err.value)


def test_run_error_keeps_output(tmp_path):
    from fem.plan import prepare

    plan = prepare(load_scene(ROOT / "scenes/default.toml",
                              {"fem.elements_powder": 10, "fem.elements_shell": 2}))
    plan.model.Eb[4] = np.nan  # a broken modulus: the run fails at its first step, naming the element
    with pytest.raises(FemRunError):
        run(plan, out=tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["ended_by"] == "error" and "element 4" in summary["error"]
    assert (tmp_path / "result.xdmf").exists()


def test_scene_error_is_scene_error():
    with pytest.raises(SceneError, match="fem.cfl"):
        scene_from_dict({"geometry": {"powder_radius": 1e-2}, "powder": {"name": "AM"},
                         "pulse": {"amplitude": 1e8, "period": 1e-5}, "fem": {"cfl": 0}})
