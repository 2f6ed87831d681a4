"""``comparisons atlas --report-only``: the maps and the collapse drawn from the shipped data (read and
checked by lumped.atlas_data), nothing run; the maps' values are the shipped table's."""
import csv
import io
import json
import math
import shutil

import pytest

from comparisons.atlas import study
from helpers import ROOT, call

DATA = ROOT / "lumped" / "data"
PANEL = "rod, no shell"


def one_panel(directory):
    """A data directory holding the shipped atlas's points of its first panel, its criterion and
    checksums made for them (the shipped data's own, subset so that one map is drawn)."""
    from lumped.atlas_data import write_checksums

    directory.mkdir()
    first, _, body = (DATA / "atlas.csv").read_text().partition("\n")
    rows = list(csv.DictReader(io.StringIO(body)))
    keep = [r for r in rows if r["panels"] == PANEL]  # the points of no other panel: one map is drawn
    out = io.StringIO()
    w = csv.DictWriter(out, list(rows[0]), lineterminator="\n")
    w.writeheader()
    w.writerows(keep)
    prov = json.loads(first[len("# provenance: "):])
    prov["rows"] = len(keep)  # a subset made on purpose: its provenance says so (atlas_data checks the count)
    (directory / "atlas.csv").write_text("# provenance: " + json.dumps(prov) + "\n" + out.getvalue())
    shutil.copy(DATA / "criterion.json", directory / "criterion.json")
    write_checksums(directory)
    return keep


def test_report_only_draws_the_maps_and_the_collapse_from_the_data(tmp_path, capsys):
    data = tmp_path / "data"
    keep = one_panel(data)
    out = tmp_path / "maps"
    code, stdout, err = call(capsys, ["comparisons", "atlas", "--report-only", "--data-dir", str(data),
                                      "--powders", "AM", "--out", str(out), "--json"])
    assert code == 0, err
    s = json.loads(stdout)
    # the periods x 8 rods, but for r_m/R0 0.1 at the periods of the (T, R_c0/R0) panel, which lies on
    # it too (left out)
    assert s["points"] == sum(r["powder"] == "AM" for r in keep) == (
        len(study.PERIODS_US) * 8 - len(study.panel_periods(study.PANELS[2][0])))
    assert s["files"] == ["atlas_0_AM.png", "atlas_collapse.png", "atlas_bounds.png"]
    for f in s["files"]:
        assert (out / f).stat().st_size > 20_000
    assert not (out / "store.sqlite").exists()  # nothing ran


def test_the_maps_values_are_the_shipped_tables():
    """The source the maps draw from (plots.table_source) gives each shipped point's parts, spread and
    dominant cause (as its code) at its (T, r_m) on the panel's axes; the held-out marks are the
    criterion's held-out points of the panel and the sampler's scenes on it."""
    from comparisons.atlas import plots
    from comparisons.atlas.criterion import held_out
    from comparisons.atlas.heldout import sample
    from lumped.atlas_data import read

    data = read(DATA)
    panel = study.PANELS[0]
    src = plots.table_source(data.rows)
    rows = {(float(r["T"]), float(r["r_m_R0"]) * study.R0): r for r in data.rows
            if r["powder"] == "AM" and PANEL in r["panels"].split(";")}
    for z in ("rel_diff_uniformity", "theta_spread", "dominant_code"):
        pts = src("AM", panel, z)
        assert len(pts) == len(rows) == len(study.PERIODS_US) * len(study.RODS)
        for (T, y), v, status in pts:
            r = rows[(T, y)]
            want = (study.DOMINANT.index(r["dominant_cause"]) if z == "dominant_code" else float(r[z]))
            assert status == "ok" and v == want
    amps = data.criterion["p_m0_star"]
    sam = sample(120)
    marks = plots.marks_of(data.rows, ("AM",), amps, sample=sam)[("AM", PANEL)]
    (_, _, grid_pts), (_, _, scenes) = marks
    assert sorted(grid_pts) == sorted(k for k, r in rows.items() if held_out(r))
    assert 0 < len(grid_pts) < len(rows)
    assert len(scenes) == sum(h.powder == "AM" and h.panel == PANEL for h in sam) > 0
    assert all(study.PERIODS_US[0] * 1e-6 < T < study.PERIODS_US[-1] * 1e-6 and 0 < y < study.R0
               for T, y in scenes)
    assert not any(math.isnan(v) for _, v, _ in src("AM", panel, "rel_diff_elastic"))


@pytest.mark.parametrize("args, what", [(["--store", "s.sqlite"], "--report-only runs nothing: drop --store"),
                                        (["--figures"], "drop --figures"),
                                        (["--refine", "1"], "drop --refine"),
                                        (["--refine-damped", "1"], "drop --refine-damped"),
                                        (["--powders", "am"], "unknown powder 'am' (did you mean 'AM'?)"),
                                        (["--periods", "10"], "drop --periods")])
def test_report_only_refuses_what_it_cannot_do(args, what, tmp_path, capsys):
    out = tmp_path / "maps"
    command = ["uniformity", "--atlas"] if "--periods" in args else ["atlas"]
    code, _, err = call(capsys, ["comparisons", *command, "--report-only", "--out", str(out), *args])
    assert code == 2 and err.startswith("error: ") and err.count("\n") == 1 and what in err, err
    assert not out.exists()


def test_report_only_is_of_the_atlas(tmp_path, capsys):
    code, _, err = call(capsys, ["comparisons", "uniformity", "--report-only", "--out", str(tmp_path / "m")])
    assert code == 2 and "--report-only draws the shipped atlas: give --atlas" in err, err


def test_damaged_data_are_refused_naming_the_file(tmp_path, capsys):
    data = tmp_path / "data"
    one_panel(data)
    with open(data / "atlas.csv", "a") as f:
        f.write("AM,x\n")
    out = tmp_path / "maps"
    code, _, err = call(capsys, ["comparisons", "atlas", "--report-only", "--data-dir", str(data),
                                 "--out", str(out)])
    assert code == 2 and "does not match its checksum" in err and "atlas.csv" in err, err
    assert not out.exists()
