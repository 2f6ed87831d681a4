"""The lumped CLI contract: JSON keys and units, human output, figures as CSV + PNG."""
import json
import subprocess
import sys

import pytest

from base.provenance import read_csv
from helpers import ROOT

RUN_KEYS = {"rho_end", "theta_end", "reached_zero", "impact_speed", "t_end", "stops", "ended_by", "validity",
            "t_compacted"}


def lumped(*args):
    p = subprocess.run([sys.executable, "-m", "lumped", *args], capture_output=True, text=True, cwd=ROOT)
    assert p.returncode == 0, p.stderr
    return p.stdout


def test_run_json_keys_and_values():
    out = json.loads(lumped("run", "scenes/default.toml", "--json"))
    assert set(out) == RUN_KEYS
    assert out["ended_by"] == "rest" and out["reached_zero"] is False
    assert 2000 < out["rho_end"] < 3660 and out["t_end"] > 0
    hard = json.loads(lumped("run", "scenes/default.toml", "--json", "--set", "pulse.amplitude=2e9"))
    assert hard["reached_zero"] is True and hard["rho_end"] == 3660.0 and hard["impact_speed"] > 0


def test_run_human_summary_in_human_units():
    out = lumped("run", "scenes/default.toml")
    assert "g/cm^3" in out and "us" in out and "AM" in out


def test_threshold_json_matches_published_value():
    out = json.loads(lumped("threshold", "scenes/default.toml", "--json"))
    assert set(out) == {"p_m0"}
    assert out["p_m0"] == pytest.approx(1.11e9, rel=0.01)
    step = json.loads(lumped("threshold", "scenes/default.toml", "--json", "--set", "pulse.shape=step"))
    assert step["p_m0"] == pytest.approx(1.94e9, rel=0.01)


def test_figure_1_csv_and_png(tmp_path):
    lumped("figure", "1", "--out", str(tmp_path), "--quiet")
    prov, rows = read_csv(tmp_path / "fig1.csv")
    assert prov["what"] == "figure 1" and prov["versions"]["numpy"]
    sin2 = [r for r in rows if r["shape"] == "sin2"]
    for powder in ("AM", "alpha-AM"):
        pts = [r for r in sin2 if r["curve"] == powder]
        assert len(pts) >= 100
        T = [float(r["T_s"]) for r in pts]
        assert min(T) == pytest.approx(1e-6) and max(T) == pytest.approx(100e-6)
    am = [r for r in sin2 if r["curve"] == "AM"]
    best = min(am, key=lambda r: float(r["p_m0_Pa"]))
    assert (abs(float(best["T_s"]) - 29e-6) <= 1.5e-6
            and float(best["p_m0_Pa"]) == pytest.approx(1.11e9, rel=0.01))
    png = (tmp_path / "fig1.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20000


def test_unknown_figure_refused():
    p = subprocess.run([sys.executable, "-m", "lumped", "figure", "7", "--out", "/tmp/x"],
                       capture_output=True, text=True, cwd=ROOT)
    assert p.returncode == 2 and "argument number: must be a whole number <= 6" in p.stderr
