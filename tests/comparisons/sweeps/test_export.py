"""sweep-export: the CSV holds every stored case and reads back to the stored values exactly."""
import csv
import json

import pytest

from comparisons.sweeps import runner
from comparisons.sweeps.spec import load_spec
from comparisons.sweeps.store import Store
from sweep_fake import FAKE, cli, write_spec


def parse(cell):
    """Inverse of the export's cell format: empty -> None, JSON where it parses, else the text."""
    if cell == "":
        return None
    try:
        return json.loads(cell)
    except json.JSONDecodeError:
        return cell


def test_export_csv_round_trip(tmp_path, monkeypatch):
    spec_path = write_spec(tmp_path / "spec.toml", [0.15, 0.35, 1.25], periods_us=[17.3, 29],
                           extra='"powder.name" = ["AM", "alpha-AM"]')
    monkeypatch.setenv("SWEEP_FAKE_FAIL", repr(0.35e9))
    store = tmp_path / "s.sqlite"
    with Store(store) as st:
        runner.run_sweep(load_spec(spec_path), st, FAKE, workers=2, progress=False)
        rows = st.rows()
    out = tmp_path / "out.csv"
    res = cli("sweep-export", store, "--csv", out)
    assert res.returncode == 0, res.stderr
    assert "12 cases written" in res.stdout
    with open(out, newline="") as f:
        table = list(csv.DictReader(f))
    assert len(table) == len(rows) == 12
    header = list(table[0])
    assert header[:3] == ["pulse.amplitude", "pulse.period", "powder.name"]
    assert {"model", "status", "error", "runtime_s", "scene_hash", "case_key", "rho_end",
            "series"} <= set(header)
    by_key = {r["case_key"]: r for r in rows}
    for line in table:
        row = by_key.pop(line["case_key"])
        for k, v in row["inputs"]["axes"].items():
            assert parse(line[k]) == v  # floats exact (repr), strings as written
            if isinstance(v, float):
                assert float(line[k]) == v
        assert line["status"] == row["status"] and line["model"] == FAKE
        assert line["scene_hash"] == row["scene_hash"]
        assert parse(line["error"]) == row["error"]
        assert float(line["runtime_s"]) == row["runtime_s"]
        for k in ("rho_end", "reached_zero", "series", "label"):
            assert parse(line[k]) == (row["results"] or {}).get(k)
    assert not by_key
    assert sum(line["status"] == "failed" for line in table) == 4
    # rows sorted by the axis values, whatever order the workers finished in
    amps = [float(line["pulse.amplitude"]) for line in table]
    assert amps == sorted(amps)


def test_export_of_one_spec_only_in_its_order(tmp_path):
    a = write_spec(tmp_path / "a.toml", [0.3, 0.1], periods_us=[20])
    b = write_spec(tmp_path / "b.toml", [0.2], periods_us=[20, 30])
    store = tmp_path / "s.sqlite"
    with Store(store) as st:
        for s in (a, b):
            runner.run_sweep(load_spec(s), st, FAKE, workers=1, progress=False)
        assert len(st.rows()) == 4
    out = tmp_path / "a.csv"
    assert cli("sweep-export", store, "--csv", out, "--spec", a).returncode == 0
    with open(out, newline="") as f:
        table = list(csv.DictReader(f))
    assert [float(r["pulse.amplitude"]) for r in table] == [0.3e9, 0.1e9]


def test_export_of_one_model_only(tmp_path):
    from comparisons.sweeps import registry

    spec = load_spec(write_spec(tmp_path / "a.toml", [0.1, 0.2], periods_us=[20]))
    store = tmp_path / "s.sqlite"
    registry.register("fake-twin", FAKE)
    try:
        with Store(store) as st:
            runner.run_sweep(spec, st, FAKE, workers=1, progress=False)
            runner.run_sweep(spec, st, "fake-twin", workers=1, progress=False)  # same cases, other model
            assert len(st.rows()) == 4
    finally:
        del registry.MODELS["fake-twin"]
    out = tmp_path / "twin.csv"
    assert cli("sweep-export", store, "--csv", out, "--model", "fake-twin").returncode == 0
    with open(out, newline="") as f:
        table = list(csv.DictReader(f))
    assert [r["model"] for r in table] == ["fake-twin", "fake-twin"]


def test_export_in_human_units(tmp_path):
    spec = load_spec(write_spec(tmp_path / "a.toml", [0.5], periods_us=[29],
                                extra='"geometry.rod_radius" = {values = [1, 2], unit = "mm"}'))
    store = tmp_path / "s.sqlite"
    with Store(store) as st:
        runner.run_sweep(spec, st, "lumped", workers=1, progress=False)
        rows = {r["inputs"]["axes"]["geometry.rod_radius"]: r for r in st.rows()}
    si, human = tmp_path / "si.csv", tmp_path / "human.csv"
    assert cli("sweep-export", store, "--csv", si).returncode == 0
    assert cli("sweep-export", store, "--csv", human, "--units", "human").returncode == 0
    with open(human, newline="") as f:
        table = list(csv.DictReader(f))
    assert {"pulse.amplitude [GPa]", "pulse.period [us]", "geometry.rod_radius [mm]", "rho_end [g/cm^3]",
            "t_end [us]", "theta_end", "ended_by"} <= set(table[0])
    for line in table:
        r = rows[float(line["geometry.rod_radius [mm]"]) * 1e-3]
        assert float(line["pulse.amplitude [GPa]"]) == 0.5 and float(line["pulse.period [us]"]) == 29.0
        assert float(line["rho_end [g/cm^3]"]) == pytest.approx(r["results"]["rho_end"] / 1e3, rel=1e-14)
        assert float(line["t_end [us]"]) == pytest.approx(r["results"]["t_end"] * 1e6, rel=1e-14)
        assert float(line["theta_end"]) == r["results"]["theta_end"]  # dimensionless: as stored
    with open(si, newline="") as f:
        assert "rho_end" in next(csv.reader(f))
