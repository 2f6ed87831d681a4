"""``python -m comparisons uniformity`` (a small grid): the atlas's numbers are the split by cause of
each point run independently, the amplitude rule, the store's resume, the files, bad input."""
import json

import pytest

from comparisons import report as rep
from comparisons.cli import main


def run_cli(capsys, *args):
    try:
        code = main(["uniformity", *map(str, args)])
    except SystemExit as e:
        code = e.code
    cap = capsys.readouterr()
    return code, cap.out, cap.err


SMALL = ["--periods", "10,40", "--rods", "0,0.6", "--shells", "1.5", "--fractions", "0.3", "--powders", "AM",
         "--elements", "8", "--workers", "1"]


def test_small_atlas_numbers_and_resume(tmp_path, capsys):
    from comparisons.atlas import study as atlas
    from comparisons.crosscheck import causes
    from fem.settings import scene_from_dict

    out = tmp_path / "u"
    code, stdout, err = run_cli(capsys, "--out", out, *SMALL)
    assert code == 0, err
    prov, rows = rep.read_csv(out / "atlas.csv")
    # the amplitude rule: p_m0* is AM's least threshold (1.11 GPa at ~29 us, docs/model.md)
    assert prov["what"] == "uniformity" and prov["p_m0_star"]["AM"] == pytest.approx(1.11e9, rel=3e-3)
    # 2 periods x (2 rods x 3 (no shell, shell, shell at low amplitude) + 1 shell of the R_c0 panel
    # + 1 amplitude), each point once
    assert len(rows) == 16 and all(r["status"] == "ok" for r in rows)
    for r in rows:
        parts = [float(r[f"rel_diff_{c}"]) for c in ("uniformity", "elastic", "recompaction")]
        assert sum(parts) == pytest.approx(float(r["rel_diff"]), abs=1e-12)
        assert float(r["p_m"]) == pytest.approx(float(r["fraction"]) * prov["p_m0_star"]["AM"], rel=1e-12)
        assert r["dominant_cause"] in ("uniformity", "elastic", "recompaction", "none")
    # one point by hand: the split of its scene gives the stored parts
    r = next(x for x in rows if float(x["r_m_R0"]) == 0.6 and float(x["R_c0_R0"]) == 1.1
             and float(x["T"]) == pytest.approx(40e-6))
    assert r["panels"] == f"rod, shell {atlas.MAP_SHELL:g}"
    scene = scene_from_dict(atlas.raw_scene("AM", float(r["T"]), 0.6, 1.1, float(r["p_m"]), 8))
    sp = causes.split(scene, levels=2)
    for c, (v, e) in sp.parts().items():
        assert float(r[f"rel_diff_{c}"]) == pytest.approx(v, rel=1e-9, abs=1e-15)
        assert float(r[f"rel_diff_{c}_err"]) == pytest.approx(e, rel=1e-9, abs=1e-15)
    # the criterion, the maps, the report
    crit = json.loads((out / "criterion.json").read_text())
    assert set(crit["causes"]) == {"uniformity", "elastic", "recompaction"}
    # too few held-out points to calibrate the spread into a 90 % interval: none, said so by null
    assert crit["interpolation"]["held_out"] < 9 and crit["interpolation"]["interval"] is None
    assert crit["points"]["train"] + crit["points"]["test"] == 16
    for f in ("atlas_0_AM.png", "atlas_1_AM.png", "atlas_2_AM.png", "atlas_3_AM.png", "atlas_4_AM.png",
              "atlas_collapse.png"):
        assert (out / f).stat().st_size > 1000
    text = (out / "report.md").read_text()
    assert "Where the lumped number may be trusted to 1 %" in text and "How converged the atlas is" in text
    # resume: the same command finds every case stored and runs none
    code, stdout, err = run_cli(capsys, "--out", out, *SMALL)
    assert code == 0, err
    from comparisons.sweeps.store import Store

    with Store(out / "store.sqlite", create=False) as st:
        assert all(x["attempts"] == 1 for x in st.rows()) and len(st.rows()) == 16


def test_atlas_is_uniformity_with_atlas(capsys):
    """``atlas`` is ``uniformity --atlas``: the same arguments, and the grid options (refused with
    --atlas) are not among its own."""
    from comparisons.cli import build_parser

    p = build_parser()
    a = vars(p.parse_args(["atlas", "--out", "x", "--powders", "AM", "--elements", "8", "--workers", "1"]))
    u = vars(p.parse_args(["uniformity", "--atlas", "--out", "x", "--powders", "AM", "--elements", "8",
                           "--workers", "1"]))
    assert a.pop("command") == "atlas" and u.pop("command") == "uniformity"
    assert a == u and a["atlas"] and a["func"] is u["func"]
    code, out, err = run_cli(capsys, "--atlas", "--periods", "10")
    assert code == 2 and "--periods" in err
    with pytest.raises(SystemExit) as e:
        main(["atlas", "--periods", "10"])
    assert e.value.code == 2 and "--periods" in capsys.readouterr().err


@pytest.mark.parametrize("args, what", [
    (["--periods", "10,x"], "--periods"), (["--rods", "1.2"], "--rods"), (["--shells", "0.5"], "--shells"),
    (["--powders", "XX"], "XX"), (["--fractions", "1.5"], "--fractions"), (["--elements", "2"], "--elements"),
    (["--workers", "0"], "--workers"), (["--atlas", "--periods", "10"], "--periods"),
])
def test_bad_input_is_one_error_line_and_exit_2(tmp_path, capsys, args, what):
    code, out, err = run_cli(capsys, "--out", tmp_path / "u", *args)
    assert code == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:") and what in lines[0], err


def test_a_map_estimated_beyond_its_limit_is_refused_before_anything_is_written(tmp_path, capsys):
    """The map's FE cost (element-steps of the train's and one pulse's ladders of every point,
    fem.cost) grows with the grid and --elements: estimated up front and refused above
    --max-element-steps, before --out exists."""
    from comparisons.atlas import check_cost
    from comparisons.atlas import study as atlas

    amp = {"AM": 1.1e9}

    def cost(periods, elements=8):
        return check_cost(atlas.cases(atlas.points(("AM",), periods, (0.0,), (1.5,), (0.3,)), amp, elements))
    one, two, finer = cost((10.0,)), cost((10.0, 40.0)), cost((10.0,), 16)
    assert 0 < one < two and finer > 2 * one  # a longer period, finer meshes: more steps, more elements
    for periods, limit in (("10", one / 2), ("10,40", (one + two) / 2)):
        out = tmp_path / "u"
        code, _, err = run_cli(capsys, "--out", out, "--periods", periods, "--rods", "0", "--shells", "1.5",
                               "--fractions", "0.3", "--powders", "AM", "--elements", "8",
                               "--max-element-steps", f"{limit:.6g}")
        assert code == 2 and err.startswith("error: the map's FE ladders are estimated at"), err
        assert err.count("\n") == 1 and "--max-element-steps" in err and not out.exists()
