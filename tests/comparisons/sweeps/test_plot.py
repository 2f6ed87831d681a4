"""``python -m comparisons sweep-plot``: the values on the plot are the stored ones, in human units;
maps on a grid with missing (failed) points; bad input refused."""
import json
import subprocess
import sys

import numpy as np
import pytest

from comparisons.sweeps import plot
from comparisons.sweeps.spec import Case, case_key
from comparisons.sweeps.store import Store
from helpers import ROOT

PERIODS = [10e-6, 20e-6, 40e-6]  # s
RODS = [0.0, 2e-3]  # m


def z_of(T, r_m, powder):
    return 2000.0 + 1e7 * T + 1e5 * r_m + (100.0 if powder == "AM" else 0.0)


@pytest.fixture
def store(tmp_path):
    path = tmp_path / "tiny.sqlite"
    with Store(path) as st:
        i = 0
        for p in ("AM", "alpha-AM"):
            for T in PERIODS:
                for r in RODS:
                    axes = {"powder.name": p, "pulse.period": T, "geometry.rod_radius": r}
                    c = Case(i, axes, case_key(axes), {"powder": {"name": p}})
                    failed = (p, T, r) == ("AM", 20e-6, 2e-3)
                    st.record("m", c, {"status": "failed" if failed else "ok",
                                       "error": "boom" if failed else None,
                                       "results": None if failed else json.dumps({"rho_end": z_of(T, r, p)}),
                                       "runtime_s": 0.1})
                    i += 1
    return path


def cli(*args):
    return subprocess.run([sys.executable, "-m", "comparisons", "sweep-plot", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)


def main_inproc(capsys, *args):
    """The CLI in this process (bad input is refused before any work: no subprocess needed)."""
    from comparisons.cli import main

    try:
        code = main(["sweep-plot", *map(str, args)])
    except SystemExit as e:  # argparse
        code = e.code
    return code, capsys.readouterr().err


def test_map_grid_holds_the_stored_values_and_nan_for_the_failed_case(store):
    pts = plot.points(store, ("pulse.period", "geometry.rod_radius"), "rho_end",
                            where={"powder.name": "AM"})
    xs, ys, Z = plot.grid(pts)
    assert xs == PERIODS and ys == RODS
    for j, r in enumerate(RODS):
        for i, T in enumerate(PERIODS):
            if (T, r) == (20e-6, 2e-3):
                assert np.isnan(Z[j, i])
            else:
                assert Z[j, i] == pytest.approx(z_of(T, r, "AM"))
    # human units at the edges
    assert plot.label("pulse.period") == "T (us)" and plot.label("rho_end") == "rho_end (g/cm^3)"
    assert plot.human("pulse.period", [29e-6])[0] == pytest.approx(29.0)
    assert plot.human("geometry.rod_radius", [1e-3])[0] == pytest.approx(1.0)
    # the studies' result keys too, from the one table the export uses
    assert plot.label("fem_rho_end") == "fem_rho_end (g/cm^3)" and plot.label("gap_rod") == "gap_rod (mm)"
    assert plot.human("gap_rod", [2e-5])[0] == pytest.approx(0.02)


def test_cli_line_and_map(store, tmp_path):
    res = cli(store, "--x", "pulse.period", "--color", "powder.name", "--z", "rho_end",
              "--where", "geometry.rod_radius=0.0", "--out", tmp_path / "line.png")
    assert res.returncode == 0, res.stderr
    assert "6 cases" in res.stdout and (tmp_path / "line.png").stat().st_size > 5000
    res = cli(store, "--x", "pulse.period", "--y", "geometry.rod_radius", "--z", "rho_end", "--where",
              "powder.name=alpha-AM", "--contours", "2200,2300", "--out", tmp_path / "map.png")
    assert res.returncode == 0, res.stderr
    assert "6 cases" in res.stdout and (tmp_path / "map.png").stat().st_size > 5000


@pytest.mark.parametrize("args, what", [
    (["--x", "pulse.nope", "--z", "rho_end"], "pulse.nope"),
    (["--x", "pulse.period", "--z", "nope"], "nope"),
    (["--x", "pulse.period", "--z", "rho_end"], "several cases"),  # the other axes not fixed
    (["--x", "pulse.period", "--z", "rho_end", "--where", "powder.name=XX"], "no stored case"),
    (["--x", "pulse.period", "--y", "geometry.rod_radius", "--color", "powder.name", "--z", "rho_end"],
     "--color"),
    (["--x", "pulse.period", "--z", "rho_end", "--contours", "a,b"], "--contours"),
])
def test_bad_input_is_one_error_line_and_exit_2(store, tmp_path, capsys, args, what):
    code, err = main_inproc(capsys, store, *args, "--out", tmp_path / "x.png")
    assert code == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:") and what in lines[0], err
    assert not (tmp_path / "x.png").exists()


def test_bad_store_and_suffix(store, tmp_path, capsys):
    for args, what in (([tmp_path / "none.sqlite"], "not found"),
                       ([store, "--out", tmp_path / "x.txt"], ".png")):
        out = [] if "--out" in args else ["--out", tmp_path / "x.png"]
        code, err = main_inproc(capsys, *args, "--x", "pulse.period", "--z", "rho_end", *out)
        assert code == 2 and err.startswith("error:") and what in err, err


def test_plots_of_nothing_are_refused_non_numeric_results_and_axes(tmp_path, capsys):
    """--z ended_by drew empty axes and said 'N cases plotted': a result or an axis that is not a
    number (a name, a boolean, a list) is refused naming the numeric ones; nothing is written.
    (powder.name stays usable to split the cases: --color, --where.)"""
    path = tmp_path / "cats.sqlite"
    with Store(path) as st:
        for i, (p, T) in enumerate((p, T) for p in ("AM", "alpha-AM") for T in PERIODS):
            axes = {"powder.name": p, "pulse.period": T}
            st.record("m", Case(i, axes, case_key(axes), {"powder": {"name": p}}),
                      {"status": "ok", "error": None, "runtime_s": 0.1,
                       "results": json.dumps({"rho_end": z_of(T, 0.0, p), "ended_by": "rest",
                                              "reached_zero": False, "series": [1.0, 2.0]})})
    for args, what in ((["--x", "pulse.period", "--color", "powder.name", "--z", "ended_by"], "'ended_by'"),
                       (["--x", "pulse.period", "--color", "powder.name", "--z", "reached_zero"],
                        "'reached_zero'"),
                       (["--x", "pulse.period", "--color", "powder.name", "--z", "series"], "'series'"),
                       (["--x", "powder.name", "--z", "rho_end", "--where", "pulse.period=1e-05"],
                        "--x 'powder.name' is not numeric"),
                       (["--x", "pulse.period", "--y", "powder.name", "--z", "rho_end"],
                        "--y 'powder.name' is not numeric")):
        code, err = main_inproc(capsys, path, *args, "--out", tmp_path / "x.png")
        assert code == 2, (args, err)
        assert err.startswith("error: ") and err.count("\n") == 1 and what in err, err
        if "--z" in args and args[args.index("--z") + 1] != "rho_end":
            assert "numeric results: rho_end" in err
    assert not (tmp_path / "x.png").exists()
    code, err = main_inproc(capsys, path, "--x", "pulse.period", "--color", "powder.name", "--z", "rho_end",
                            "--out", tmp_path / "x.png")
    assert code == 0 and (tmp_path / "x.png").exists(), err
