"""``python -m comparisons uniformity`` (a small grid): the map's numbers against the two models run
independently, the amplitude rule, the store's resume, bad input."""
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


SMALL = ["--periods", "10,40", "--rods", "0,0.6", "--shells", "1.5", "--powders", "AM", "--elements", "8",
         "--no-figures", "--no-thick", "--workers", "1", "--no-progress"]


def test_small_map_numbers_and_resume(tmp_path, capsys):
    import fem
    from comparisons.fem_view import fem_row
    from fem.settings import scene_from_dict
    from lumped.scene import with_overrides
    from lumped.solver import solve

    out = tmp_path / "u"
    code, stdout, err = run_cli(capsys, "--out", out, *SMALL)
    assert code == 0, err
    prov, rows = rep.read_csv(out / "uniformity.csv")
    assert prov["what"] == "uniformity" and prov["fraction"] == 0.75
    # 2 periods x (2 rods x 2 shells + 1 shell of the rc map at r_m/R0 = 0.1)
    assert len(rows) == 10 and all(r["status"] == "ok" for r in rows)
    for r in rows:
        lum, fe, fine, coarse = (float(r[k]) for k in ("lumped_rho_end", "fem_rho_end", "fem_rho_fine",
                                                        "fem_rho_coarse"))
        assert fe == pytest.approx(2 * fine - coarse, rel=1e-12)  # first-order Richardson of two levels
        assert float(r["rel_diff"]) == pytest.approx((fe - lum) / lum, rel=1e-9)
        assert float(r["fem_rho_err"]) == pytest.approx(abs(fine - coarse), rel=1e-9)
        assert float(r["theta_spread"]) >= 0
    # one point by hand: its amplitude is 0.75 of AM's minimum threshold (1.11 GPa, docs/model.md), and both
    # models give the stored values
    r = next(x for x in rows if x["group"] == "rm" and x["r_m_R0"] == "0.6" and x["R_c0_R0"] == "1.0"
             and float(x["T"]) == pytest.approx(40e-6))
    raw = {"geometry": {"rod_radius": float(r["r_m"]), "powder_radius": 10e-3,
                        "shell_radius": float(r["R_c0"])},
           "powder": {"name": "AM"}, "pulse": {"amplitude": 1e9, "period": float(r["T"])}}
    assert float(r["p_m"]) == pytest.approx(0.75 * 1.11e9, rel=3e-3)
    assert {float(x["p_m"]) for x in rows} == {float(r["p_m"])}
    s = with_overrides(scene_from_dict(raw), {"pulse.amplitude": float(r["p_m"])})
    if r["cycles"]:
        s = with_overrides(s, {"pulse.cycles": int(r["cycles"])})
    assert float(r["lumped_rho_end"]) == pytest.approx(solve(s).rho_end, rel=1e-12)
    fine = fem_row(fem.run(with_overrides(s, {"fem.elements_powder": 8})), s)
    assert float(r["fem_rho_fine"]) == pytest.approx(fine["rho_end"], rel=1e-12)
    # the maps and the report
    for f in ("uniformity_rm_AM.png", "uniformity_rc_AM.png", "report.md"):
        assert (out / f).stat().st_size > 1000
    assert "Where the lumped model can be trusted to 1 %" in (out / "report.md").read_text()
    # resume: the same command finds every case stored and runs none
    code, stdout, err = run_cli(capsys, "--out", out, *SMALL)
    assert code == 0, err
    from comparisons.sweeps.store import Store

    with Store(out / "store.sqlite", create=False) as st:
        assert all(x["attempts"] == 1 for x in st.rows())
        assert len(st.rows()) == 10


@pytest.mark.parametrize("args, what", [
    (["--periods", "10,x"], "--periods"), (["--rods", "1.2"], "--rods"), (["--shells", "0.5"], "--shells"),
    (["--powders", "XX"], "XX"), (["--fraction", "1.5"], "--fraction"), (["--elements", "2"], "--elements"),
    (["--workers", "0"], "--workers"),
])
def test_bad_input_is_one_error_line_and_exit_2(tmp_path, capsys, args, what):
    code, out, err = run_cli(capsys, "--out", tmp_path / "u", *args)
    assert code == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:") and what in lines[0], err
