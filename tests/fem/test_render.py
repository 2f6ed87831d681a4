"""Off-screen rendering of FE results (fem/render/), on synthetic result dirs in the FE output
contract (tests/render_fixtures.py) and on a real small run."""
import json
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import matplotlib
import numpy as np
import pytest
from PIL import Image

from fem import render as R
from helpers import ROOT
from render_fixtures import NO_ROD_NO_SHELL, WITH_ROD, write_result


@pytest.fixture(scope="module")
def dirs(tmp_path_factory):
    base = tmp_path_factory.mktemp("render")
    return {
        "uniform": write_result(base / "uniform", WITH_ROD),
        "nonuniform": write_result(base / "nonuniform", WITH_ROD, nonuniform=True),
        "bare": write_result(base / "bare", NO_ROD_NO_SHELL, nonuniform=True),
        "unloaded": write_result(base / "unloaded", WITH_ROD, nonuniform=True, unloaded=True,
                                 times=np.linspace(0.0, 20e-6, 3)),
    }


def _copy(src, dst):
    shutil.copytree(src, dst)
    return dst


def _rgb(path):
    return np.asarray(Image.open(path).convert("RGB")).astype(float)


def _colour(name):
    return np.array(matplotlib.colors.to_rgb(name)) * 255


def _single(result_dir, out, t_us=20.0, field="theta", window=(600, 520)):
    """Render one time; returns the image, the result (frame at t) and the layout's pixel mapping."""
    R.render(result_dir, out, field=field, times_us=[t_us], window=window, profiles=False)
    res = R.Result(result_dir)
    frame = res.frames(field, res.steps_for([t_us], 1))[0]
    res.close()
    layout = R.Layout(window[0], window[1], 1)
    g = res.scene.geometry
    return _rgb(out), res, frame, layout, layout.px_per_m(max(g.shell_radius, g.powder_radius))


def _pixel(img, layout, scale, r, angle=0.0):
    cx, cy = layout.centre_px(0)
    x = int(round(cx + r * scale * np.cos(angle)))
    y = int(round(cy - r * scale * np.sin(angle)))
    return img[y, x]


def _powder_samples(img, res, frame, layout, scale, n=40):
    """Pixel colours along four rays across the middle 80 % of the powder annulus."""
    r_in, r_out = frame.r[0], frame.r[res.elements_powder]
    rs = r_in + (r_out - r_in) * np.linspace(0.1, 0.9, n)
    return np.array([_pixel(img, layout, scale, r, a) for a in (0.3, 1.9, 3.5, 5.0) for r in rs])


def _h5_name(result_dir, step, attribute):
    """The dataset in result.h5 that holds ``attribute`` of step ``step`` (from the XDMF)."""
    grid = ET.parse(result_dir / "result.xdmf").getroot().find("Domain/Grid")[step]
    for c in grid:
        if c.tag == "Attribute" and c.get("Name") == attribute:
            return c[0].text.split(":")[1]
    raise KeyError(attribute)


def _main_err(capsys, *args):
    """Exit code and stderr of the render command line (in process)."""
    code = R.main([str(a) for a in args])
    return code, capsys.readouterr().err


class TestCrossSection:
    def test_image_written_with_the_asked_size_and_not_blank(self, dirs, tmp_path):
        out = tmp_path / "side.png"
        done = R.render(dirs["nonuniform"], out, times_us=[0, 10, 20], window=(900, 400), reference=False)
        assert done.out == out and out.is_file() and done.times == pytest.approx([0, 10e-6, 20e-6])
        assert Image.open(out).size == (900, 400)
        pix = _rgb(out)
        assert pix.std() > 20.0  # not a blank canvas
        # three discs side by side: the rod's grey sits at each subplot's centre
        layout = R.Layout(900, 400, 3)
        for i in range(3):
            cx, cy = layout.centre_px(i)
            assert np.abs(pix[int(cy), int(cx)] - _colour(R.ROD_COLOUR)).max() < 12
        assert done.profiles is not None and Image.open(done.profiles).size[0] > 100

    def test_colours_follow_the_field(self, dirs, tmp_path):
        """A porosity gradient shows as a colour gradient; a uniform porosity as one colour."""
        img_u, res_u, fr_u, lay, s = _single(dirs["uniform"], tmp_path / "u.png")
        img_n, res_n, fr_n, lay, s = _single(dirs["nonuniform"], tmp_path / "n.png")
        var_u = _powder_samples(img_u, res_u, fr_u, lay, s).var(axis=0).sum()
        var_n = _powder_samples(img_n, res_n, fr_n, lay, s).var(axis=0).sum()
        assert var_u < 5.0
        assert var_n > 200.0 and var_n > 50 * max(var_u, 1.0)
        # and the colours are the colour map's at the element's value (lighting off, shared range)
        field = R.FIELDS["theta"]
        vals = R.powder_cell_values(res_n, field, fr_n)
        lo, hi = R.colour_limits(res_n, field, [fr_n])
        cmap = matplotlib.colormaps[field.cmap]
        for x in (0.2, 0.5, 0.8):
            r = fr_n.r[0] + x * (fr_n.r[res_n.elements_powder] - fr_n.r[0])
            e = np.searchsorted(fr_n.r, r) - 1
            expected = np.array(cmap((vals[e] - lo) / (hi - lo))[:3]) * 255
            assert np.abs(_pixel(img_n, lay, s, r, 0.7) - expected).max() < 15

    def test_rod_and_shell_drawn_only_when_present(self, dirs, tmp_path):
        grey, copper, white = _colour(R.ROD_COLOUR), _colour(R.SHELL_COLOUR), np.full(3, 255.0)
        img, res, fr, lay, s = _single(dirs["nonuniform"], tmp_path / "rod.png")
        assert np.abs(_pixel(img, lay, s, 0.0) - grey).max() < 12
        r_int, r_out = fr.r[res.elements_powder], fr.r[-1]
        assert np.abs(_pixel(img, lay, s, 0.5 * (r_int + r_out), 1.0) - copper).max() < 12
        assert np.abs(_pixel(img, lay, s, 1.05 * r_out, 1.0) - white).max() < 3

        img, res, fr, lay, s = _single(dirs["bare"], tmp_path / "bare.png")
        centre = _pixel(img, lay, s, 0.0)
        assert np.abs(centre - grey).max() > 40  # no rod at r_m = 0 ...
        field = R.FIELDS["theta"]
        vals = R.powder_cell_values(res, field, fr)
        lo, hi = R.colour_limits(res, field, [fr])
        inner = np.array(matplotlib.colormaps[field.cmap]((vals[0] - lo) / (hi - lo))[:3]) * 255
        assert np.abs(centre - inner).max() < 25  # ... the axis is powder
        # no shell: just outside the powder is background, not copper
        assert np.abs(_pixel(img, lay, s, 1.03 * fr.r[-1], 1.0) - white).max() < 3

    def test_stress_field_in_gpa_and_profiles_beside(self, dirs, tmp_path):
        out = tmp_path / "s.png"
        prof = R.render(dirs["bare"], out, field="sigma_r", times_us=[5, 14.5], window=(640, 480)).profiles
        assert Image.open(out).size == (640, 480)
        assert Path(prof).name == "s_profiles.png" and Path(prof).is_file()
        res = R.Result(dirs["bare"])
        fr = res.frames("sigma_r", [res.steps_for([14.5], 1)[0]])[0]
        lo, hi = R.colour_limits(res, R.FIELDS["sigma_r"], [fr])
        assert lo == -hi and 0.1 < hi < 1.0  # GPa, symmetric about zero for a signed field
        res.close()


class TestReference:
    def test_lumped_reference_follows_the_lumped_run(self):
        from fem.settings import scene_from_dict
        from lumped.solver import solve

        scene = scene_from_dict(WITH_ROD)
        ref, note = R.lumped_reference(scene)
        assert ref is not None, note
        lumped = solve(scene)
        assert ref.theta_at(lumped.t_end * 2) == pytest.approx(lumped.theta_end, abs=1e-6)
        assert ref.theta_at(0.0) == pytest.approx(scene.powder.theta0, abs=1e-9)
        mid = len(lumped.t) // 2
        assert ref.theta_at(lumped.t[mid]) == pytest.approx(lumped.theta[mid], abs=1e-6)
        for name in ("rho", "rho_unloaded"):  # the rigid-plastic density is an unloaded one
            r, rho = ref.profile(name, lumped.t[mid])
            assert r[0] == scene.geometry.rod_radius and r[1] == pytest.approx(lumped.R[mid])
            assert rho[0] == pytest.approx(scene.powder.rho_max * (1 - lumped.theta[mid]), rel=1e-6)
        r, u = ref.profile("u", lumped.t[mid])
        assert u[0] == pytest.approx(0.0, abs=1e-12) and r[59] == pytest.approx(lumped.R[mid])


class TestReader:
    def test_end_is_the_last_frame(self, dirs, capsys):
        import math

        res = R.Result(dirs["uniform"])
        assert res.steps_for([0.0, math.inf], 2) == [0, 10]
        # times nearest the same written step draw it once (it was drawn twice, side by side)
        t_end = res.times[-1] * 1e6
        assert res.steps_for([0.0, t_end, math.inf], 3) == [0, 10]
        res.close()
        with pytest.raises(SystemExit) as exit_:
            R.main([str(dirs["uniform"]), "--out", "x.png", "--times", "5,ending"])
        err = capsys.readouterr().err
        assert exit_.value.code == 2 and "--times" in err and "'end'" in err and err.count("\n") == 1

    def test_reads_only_the_asked_steps(self, dirs):
        res = R.Result(dirs["nonuniform"])
        calls = []
        inner = res.series._reader.read_data
        res.series._reader.read_data = lambda k: calls.append(k) or inner(k)
        frames = res.frames("rho", res.steps_for([4.0, 16.0], 4))
        res.close()
        assert [f.t for f in frames] == pytest.approx([4e-6, 16e-6])
        assert calls == [2, 8]  # of 11 steps

    def test_the_region_field_splits_powder_and_shell(self, dirs, tmp_path):
        """The split is the written ``region``, not a guess from geometry: a region that puts the
        interface at another node than the scene's powder radius is refused."""
        res = R.Result(dirs["nonuniform"])
        assert res.elements_powder == 40 and len(res.cells) == 46
        res.close()
        d = _copy(dirs["nonuniform"], tmp_path / "region")
        with h5py.File(d / "result.h5", "r+") as f:
            for k in range(11):
                region = f[_h5_name(d, k, "region")]
                region[30:] = 1
        with pytest.raises(R.RenderError, match="does not match the mesh"):
            R.Result(d)

    def test_unloaded_density_offered_when_written(self, dirs, tmp_path):
        res = R.Result(dirs["unloaded"])
        fr = res.frames("rho_unloaded", [2])[0]
        fr_loaded = res.frames("rho", [2])[0]
        fr_theta = res.frames("theta", [2])[0]
        res.close()
        n = res.elements_powder
        theta = fr_theta.values[:n]
        assert fr.values[:n] == pytest.approx(res.scene.powder.rho_max * (1 - theta), rel=1e-12)
        assert fr_loaded.values[:n] == pytest.approx(1.01 * fr.values[:n], rel=1e-12)
        # the compact's porosity (pores over unloaded volume) and density (mass over volume) agree
        rho_max = res.scene.powder.rho_max
        theta_c = R.compact_mean(res, "theta", fr_theta)
        assert R.compact_mean(res, "rho_unloaded", fr) == pytest.approx(rho_max * (1 - theta_c), rel=1e-12)
        assert R.compact_mean(res, "rho", fr_loaded) == pytest.approx(1.01 * rho_max * (1 - theta_c),
                                                                      rel=1e-12)
        out = tmp_path / "unl.png"
        done = R.render(dirs["unloaded"], out, field="rho_unloaded", times_us=[20], window=(300, 280),
                        reference=False)
        assert Image.open(done.out).size == (300, 280) and done.profiles.is_file()
        with pytest.raises(R.RenderError, match="'rho_unloaded' is not in .* it has theta, rho, sigma_r"):
            R.render(dirs["uniform"], tmp_path / "x.png", field="rho_unloaded")


class TestAnimation:
    def test_gif_has_one_frame_per_step(self, dirs, tmp_path):
        import imageio.v3 as iio

        out = tmp_path / "a.gif"
        prof = R.render(dirs["nonuniform"], out, window=(320, 300), reference=False, fps=4).profiles
        frames = iio.imread(out, index=None)
        assert frames.shape[0] == 11 and frames.shape[1:3] == (300, 320)
        assert np.abs(frames[0].astype(float) - frames[-1]).mean() > 1.0  # it moves
        assert iio.immeta(out, index=0)["duration"] == pytest.approx(250)  # ms: 4 frames per second
        assert Path(prof).is_file()

    def test_mp4(self, dirs, tmp_path):
        import imageio

        out = tmp_path / "a.mp4"
        R.render(dirs["bare"], out, times_us=[0, 4, 8, 12, 16, 20], window=(320, 240), profiles=False)
        reader = imageio.get_reader(out)
        assert reader.get_meta_data()["size"] == (320, 240)
        assert sum(1 for _ in reader) == 6

    def test_mp4_without_imageio_ffmpeg_is_refused(self, dirs, tmp_path, monkeypatch, capsys):
        monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # import fails as if not installed
        code, err = _main_err(capsys, dirs["bare"], "--out", tmp_path / "a.mp4")
        assert code == 2 and "imageio-ffmpeg" in err and ".gif" in err
        assert not (tmp_path / "a.mp4").exists()

    @pytest.mark.parametrize("fps", ["1e-9", "0", "-3", "nan", "1e4"])
    def test_frame_rates_a_gif_cannot_store_are_refused(self, dirs, tmp_path, capsys, fps):
        """A GIF stores frame times in 1/100 s (16 bits): 1e-9 fps wrote an unreadable file."""
        code, err = _main_err(capsys, dirs["uniform"], "--out", tmp_path / "a.gif", f"--fps={fps}")
        assert code == 2 and err.startswith("error: --fps must lie in") and err.count("\n") == 1
        assert list(tmp_path.iterdir()) == []


class TestOutputPath:
    def test_upper_case_suffixes_are_accepted(self, dirs, tmp_path, capsys):
        out = tmp_path / "X.PNG"
        assert R.main([str(dirs["bare"]), "--out", str(out), "--times", "10", "--window", "300,280",
                       "--no-reference"]) == 0
        assert f"wrote {out}" in capsys.readouterr().out
        assert Image.open(out).format == "PNG" and Image.open(out).size == (300, 280)
        assert sorted(p.name for p in tmp_path.iterdir()) == ["X.PNG", "X_profiles.png"]
        out = tmp_path / "Y.GIF"
        assert R.main([str(dirs["bare"]), "--out", str(out), "--times", "0,20", "--window", "160,150",
                       "--no-profiles"]) == 0
        assert Image.open(out).format == "GIF" and Image.open(out).n_frames == 2

    @pytest.mark.parametrize("name", ["d.gif", "d.png", "d_profiles.png"])
    def test_a_directory_in_the_way_is_refused(self, dirs, tmp_path, capsys, name):
        (tmp_path / name).mkdir()
        out = tmp_path / (name.replace("_profiles", ""))
        code, err = _main_err(capsys, dirs["uniform"], "--out", out, "--no-reference")
        assert code == 2 and "is a directory" in err and err.count("\n") == 1
        assert sorted(p.name for p in tmp_path.iterdir()) == [name] and not any((tmp_path / name).iterdir())

    def test_an_existing_file_is_replaced_whole_and_a_refusal_leaves_it(self, dirs, tmp_path, capsys):
        out = tmp_path / "x.png"
        out.write_bytes(b"old")
        code, err = _main_err(capsys, dirs["uniform"], "--out", out, "--field", "nope")
        assert code == 2 and out.read_bytes() == b"old"
        assert R.main([str(dirs["uniform"]), "--out", str(out), "--window", "300,280", "--no-profiles"]) == 0
        assert Image.open(out).size == (300, 280)
        assert sorted(p.name for p in tmp_path.iterdir()) == ["x.png"]  # no temporary left behind


class TestSummaryAgainstMesh:
    """summary.json's scene and times must describe the mesh and frames they come with."""

    @pytest.mark.parametrize("key, value", [("rod_radius", 5e-3), ("rod_radius", 0.0),
                                            ("powder_radius", 9e-3), ("shell_radius", 12e-3),
                                            ("shell_radius", 10e-3)])
    def test_an_edited_geometry_is_refused(self, dirs, tmp_path, capsys, key, value):
        d = _copy(dirs["uniform"], tmp_path / "edited")
        summary = json.loads((d / "summary.json").read_text())
        summary["scene"]["geometry"][key] = value
        (d / "summary.json").write_text(json.dumps(summary))
        code, err = _main_err(capsys, d, "--out", tmp_path / "x.png", "--no-reference")
        assert code == 2 and "does not match the mesh" in err and "not from one run" in err
        assert err.count("\n") == 1 and not (tmp_path / "x.png").exists()

    def test_times_from_another_run_are_refused(self, dirs, tmp_path, capsys):
        d = _copy(dirs["uniform"], tmp_path / "other")
        summary = json.loads((d / "summary.json").read_text())
        summary["times"] = summary["times"][:-1]
        (d / "summary.json").write_text(json.dumps(summary))
        code, err = _main_err(capsys, d, "--out", tmp_path / "x.png", "--no-reference")
        assert code == 2 and "frame times" in err and "not from one run" in err


class TestBrokenFiles:
    """Truncated, overwritten or corrupted result files: one ``error:`` line, exit 2, no traceback."""

    def _broken(self, dirs, tmp_path, how):
        d = _copy(dirs["uniform"], tmp_path / how)
        h5 = d / "result.h5"
        size = h5.stat().st_size
        if how == "truncated":
            with open(h5, "r+b") as f:
                f.truncate(size // 2)
        elif how == "empty":
            h5.write_bytes(b"")
        elif how == "points_zeroed":  # what a second run into the same directory left behind
            with h5py.File(h5, "r+") as f:
                f["data0"][...] = 0.0
        elif how == "u_garbage":
            with h5py.File(h5, "r+") as f:
                f[_h5_name(d, 10, "u")][...] = np.nan
        elif how == "missing":
            h5.unlink()
        elif how == "xdmf_garbage":
            (d / "result.xdmf").write_text("<Xdmf")
        elif how == "summary_empty":
            (d / "summary.json").write_text("{}")
        return d

    @pytest.mark.parametrize("how, message", [
        ("truncated", "cannot read the mesh"), ("empty", "cannot read the mesh"),
        ("points_zeroed", "not a chain of elements"), ("u_garbage", "'u' is not finite"),
        ("missing", "cannot read the mesh"), ("xdmf_garbage", "not a readable XDMF"),
        ("summary_empty", 'no "scene"')])
    def test_one_error_line(self, dirs, tmp_path, capsys, how, message):
        d = self._broken(dirs, tmp_path, how)
        code, err = _main_err(capsys, d, "--out", tmp_path / "x.png", "--times", "20", "--no-reference")
        assert code == 2 and message in err and err.startswith("error: ") and err.count("\n") == 1
        assert not (tmp_path / "x.png").exists()

    def test_truncated_file_from_the_command_line(self, dirs, tmp_path):
        d = self._broken(dirs, tmp_path, "points_zeroed")
        bad = subprocess.run([sys.executable, "-m", "fem", "render",
                              str(d), "--out", str(tmp_path / "x.png")],
                             cwd=ROOT, capture_output=True, text=True)
        assert bad.returncode == 2 and "Traceback" not in bad.stderr and bad.stderr.count("\n") == 1


@pytest.mark.parametrize("args, message", [
    (["{missing}", "--out", "{tmp}/x.png"], "does not exist"),
    (["{tmp}", "--out", "{tmp}/x.png"], "no result.xdmf"),
    (["{ok}", "--out", "{tmp}/x.png", "--field", "porosity"], "unknown field 'porosity'"),
    (["{ok}", "--out", "{tmp}/x.png", "--times", "5,25"], "25 us is outside the run"),
    (["{ok}", "--out", "{tmp}/x.png", "--times", "-1"], "outside the run"),
    (["{ok}", "--out", "{tmp}/x.tiff"], "unknown suffix"),
    (["{ok}", "--out", "{tmp}/no/x.png"], "does not exist"),
    (["{ok}", "--out", "{tmp}/x.mp4", "--window", "321,240"], "even window size"),
    (["{ok}", "--out", "{tmp}/x.png", "--clim", "3,1"], "MIN must be < MAX"),
])
def test_bad_input_is_one_clear_error(dirs, tmp_path, capsys, args, message):
    import argparse

    args = [a.format(missing=tmp_path / "nothing", tmp=tmp_path, ok=dirs["uniform"]) for a in args]
    sub = argparse.ArgumentParser().add_subparsers()
    parsed = R.add_render_parser(sub).parse_args(args)
    assert R.render_main(parsed) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and err.startswith("error: ")
    assert not (tmp_path / "x.png").exists()


class TestCommandLine:
    def test_python_m_fem_render(self, dirs, tmp_path, capsys):
        """The subcommand hooked into fem's CLI (``python -m fem render``)."""
        from fem import cli

        out = tmp_path / "cli.png"
        assert cli.main(["render", str(dirs["bare"]), "--out", str(out), "--times", "10", "--window",
                         "300,280", "--no-reference"]) == 0
        assert Image.open(out).size == (300, 280) and (tmp_path / "cli_profiles.png").is_file()
        assert f"wrote {out}" in capsys.readouterr().out
        assert cli.main(["render", str(dirs["bare"]), "--out", str(out), "--field", "sigma"]) == 2
        assert "unknown field 'sigma'" in capsys.readouterr().err

    def test_exit_codes(self, dirs, tmp_path):
        """The real command: bad input exits 2 with one line and no traceback."""
        bad = subprocess.run([sys.executable, "-m", "fem.render", str(dirs["uniform"]), "--out",
                              str(tmp_path / "x.png"), "--field", "nope"], cwd=ROOT, capture_output=True,
                             text=True)
        assert bad.returncode == 2 and "Traceback" not in bad.stderr and "unknown field 'nope'" in bad.stderr
        bad = subprocess.run([sys.executable, "-m", "fem.render", str(dirs["uniform"]), "--out",
                              str(tmp_path / "x.png"), "--window", "abc"], cwd=ROOT, capture_output=True,
                             text=True)
        assert bad.returncode == 2 and "Traceback" not in bad.stderr and "--window" in bad.stderr
        assert bad.stderr.startswith("error: ") and bad.stderr.count("\n") == 1


def test_real_small_fe_run(tmp_path):
    """A real (coarse, one-pulse) FE run rendered: its compaction front shows as a colour change."""
    from fem import run
    from fem.settings import scene_from_dict

    d = dict(WITH_ROD, pulse={"amplitude": 0.5e9, "period": 29e-6, "cycles": 1},
             fem={"elements_powder": 30, "elements_shell": 4, "output_every": 200})
    run_dir = tmp_path / "fe"
    run(scene_from_dict(d), out=run_dir)
    res = R.Result(run_dir)
    t_end_us = res.times[-1] * 1e6
    res.close()
    out = tmp_path / "fe.png"
    prof = R.render(run_dir, out, times_us=[0, 12, t_end_us], window=(900, 400)).profiles
    assert Image.open(out).size == (900, 400) and Path(prof).is_file()
    img, res, fr, lay, s = _single(run_dir, tmp_path / "end.png", t_us=t_end_us)
    assert np.abs(_pixel(img, lay, s, 0.0) - _colour(R.ROD_COLOUR)).max() < 12
    assert np.abs(_pixel(img, lay, s, 0.5 * (fr.r[res.elements_powder] + fr.r[-1]), 2.0)
                  - _colour(R.SHELL_COLOUR)).max() < 12
    theta = fr.values[: res.elements_powder]
    # the FE's densities are total mass over total volume (docs/fem.md): the written fields give the summary's
    res = R.Result(run_dir)
    last = [len(res.times) - 1]
    assert R.compact_mean(res, "rho", res.frames("rho", last)[0]) == pytest.approx(
        res.summary["rho_loaded"], rel=1e-9)
    assert "rho_unloaded" in res.fields  # the FE writes the unloaded density (the contract's optional field)
    assert R.compact_mean(res, "rho_unloaded", res.frames("rho_unloaded", last)[0]) \
        == pytest.approx(res.summary["rho_end"], rel=1e-9)
    assert R.compact_mean(res, "theta", res.frames("theta", last)[0]) \
        == pytest.approx(res.summary["theta_end"], rel=1e-9)
    res.close()
    assert theta.max() - theta.min() > 0.02  # the FE compaction is not uniform ...
    assert _powder_samples(img, res, fr, lay, s).var(axis=0).sum() > 200.0  # ... and it shows


@pytest.mark.parametrize("pulse", [
    {"amplitude": 0.5e9, "period": 29e-6, "decrement": 0.5},
    {"shape": "table", "time": [0.0, 2e-6, 15e-6, 29e-6, 40e-6], "pressure": [0.0, 0.5e9, 0.3e9, 0.0, 0.0]},
], ids=["damped train", "table"])
def test_a_real_run_under_any_pulse(tmp_path, pulse):
    """A damped train and a table, end to end (8 elements): the FE run written, then drawn with the
    lumped reference of the same pulse (the lumped run's end state at the end)."""
    from fem import run
    from fem.settings import scene_from_dict
    from lumped.solver import solve

    d = dict(WITH_ROD, pulse=pulse, fem={"elements_powder": 8, "elements_shell": 2, "output_every": 400})
    scene = scene_from_dict(d)
    r = run(scene, out=tmp_path / "fe")
    assert r.ended_by == "rest"
    out = tmp_path / "end.png"
    done = R.render(tmp_path / "fe", out, times_us=[r.t_end * 1e6], window=(240, 200), profiles=False)
    assert done.note is None and Image.open(out).size == (240, 200)
    res = R.Result(tmp_path / "fe")
    ref, note = R.lumped_reference(res.scene)
    res.close()
    lumped = solve(scene)
    assert ref.theta_at(lumped.t_end * 2) == pytest.approx(lumped.theta_end, abs=1e-9)
    assert ref.rho_end == pytest.approx(lumped.rho_end, rel=1e-12)
