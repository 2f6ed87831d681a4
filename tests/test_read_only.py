"""What is read-only is read: a store in a read-only directory (a read-only store file) is exported,
plotted and dry-run without a file written beside it; a read-only install (the package directory
not writable, a home that is not writable, a read-only NUMBA_CACHE_DIR: a system-wide or container
install run by another user) runs every command, numba caching its kernels in a private directory
of the user's in the temporary directory.

Run in subprocesses that cannot override file permissions: as root (CI containers), without the
capabilities that let root write anywhere (CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH, CAP_FOWNER)."""
import ctypes
import json
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from helpers import ROOT
from sweep_fake import FAKE, TESTS, write_spec

SCENE = str(ROOT / "scenes" / "default.toml")
PACKAGES = ("base", "lumped", "fem", "comparisons")


def _unprivileged():
    """preexec_fn: a root process loses the capabilities that bypass file permissions."""
    if os.geteuid() == 0:
        libc = ctypes.CDLL(None, use_errno=True)
        for cap in (1, 2, 3):  # CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH, CAP_FOWNER
            if libc.prctl(24, cap, 0, 0, 0) != 0:  # PR_CAPBSET_DROP
                raise OSError(ctypes.get_errno(), "cannot drop capabilities")


def _read_only(path):
    for p in [path, *Path(path).rglob("*")]:
        if not p.is_symlink():
            p.chmod(stat.S_IMODE(p.stat().st_mode) & ~0o222)


def _writable_again(path):
    for p in [path, *Path(path).rglob("*")]:
        if not p.is_symlink():
            p.chmod(stat.S_IMODE(p.stat().st_mode) | 0o200)


#: Runs CLI commands in one process: ``[[cli, [args...]], ...]`` on stdin; prints [[code, stderr], ...].
DRIVER = r"""
import contextlib, io, json, os, sys
from base.startup import install
install()
out = []
for cli, argv in json.load(sys.stdin):
    main = __import__(f"{cli}.cli", fromlist=["main"]).main
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except SystemExit as e:
            code = e.code
    out.append([code, err.getvalue()])
sys.stdout.write(json.dumps(out))
"""


@pytest.fixture(scope="module")
def install(tmp_path_factory):
    """A copy of the packages in a read-only directory, a read-only home, a read-only store beside a
    writable output directory; the private numba cache seeded from the checkout's (the kernels
    compile once otherwise, as they would on a first run)."""
    from base.jitcache import PRIVATE, cache_subpath
    from comparisons.sweeps import runner
    from comparisons.sweeps.spec import load_spec
    from comparisons.sweeps.store import Store

    try:
        subprocess.run([sys.executable, "-c", "pass"], preexec_fn=_unprivileged, check=True, timeout=60)
    except subprocess.SubprocessError:
        pytest.skip("root without CAP_SETPCAP: no process here respects file permissions")
    top = tmp_path_factory.mktemp("ro")
    pkg, home, tmp, ro, out = (top / n for n in ("pkg", "home", "tmp", "ro", "out"))
    for d in (pkg, home, tmp, ro, out):
        d.mkdir()
    for name in PACKAGES:
        shutil.copytree(ROOT / name, pkg / name, ignore=shutil.ignore_patterns("__pycache__"))
    private = tmp / PRIVATE.format(uid=os.geteuid())
    private.mkdir(mode=0o700)
    for name in ("lumped", "fem"):
        seeded = private / cache_subpath(pkg / name)
        seeded.mkdir()
        for f in (ROOT / name / "__pycache__").glob("*"):
            if f.suffix in (".nbi", ".nbc") or f.name == "numba-sources.sha256":
                shutil.copy(f, seeded)
    from fem import run
    from fem.settings import load_scene

    run(load_scene(SCENE, {"fem.elements_powder": 10, "fem.elements_shell": 2, "fem.t_max": 3e-6}),
        out=ro / "result")
    spec = write_spec(ro / "spec.toml", [0.1, 0.2], periods_us=[20])
    with Store(ro / "s.sqlite") as st:
        runner.run_sweep(load_spec(spec), st, FAKE, workers=1, progress=False)
    for d in (pkg, home, ro):
        _read_only(d)
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME",
                                                            "XDG_CONFIG_HOME", "MPLCONFIGDIR")}
    env.update(PYTHONPATH=os.pathsep.join([str(pkg), str(TESTS)]), HOME=str(home), TMPDIR=str(tmp))
    yield {"top": top, "pkg": pkg, "home": home, "ro": ro, "out": out, "env": env, "spec": spec}
    for d in (pkg, home, ro):
        _writable_again(d)


def _run(install, cases, env=None):
    res = subprocess.run([sys.executable, "-c", DRIVER], input=json.dumps(cases), capture_output=True,
                         text=True, cwd=install["home"], env={**install["env"], **(env or {})},
                         preexec_fn=_unprivileged, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    return json.loads(res.stdout)


def test_the_test_cannot_write_where_it_checks_read_only(install):
    res = subprocess.run([sys.executable, "-c", f"open({str(install['pkg'] / 'x')!r}, 'w')"],
                         preexec_fn=_unprivileged, capture_output=True, text=True)
    assert res.returncode != 0 and "Permission denied" in res.stderr


def test_a_read_only_install_runs_every_command_and_reads_a_read_only_store(install):
    ro, out = install["ro"], install["out"]
    before = sorted(p.name for p in ro.iterdir())
    cases = [
        ["lumped", ["run", SCENE, "--json"]],
        ["lumped", ["threshold", SCENE, "--json"]],
        ["lumped", ["figure", "2", "--out", str(out / "fig"), "--quiet"]],
        ["fem", ["run", SCENE, "--set", "fem.elements_powder=12", "--set", "fem.t_max=5e-6", "--out",
                 str(out / "res")]],
        ["comparisons", ["sweep-export", str(ro / "s.sqlite"), "--csv", str(out / "s.csv")]],
        ["comparisons", ["sweep-plot", str(ro / "s.sqlite"), "--x", "pulse.amplitude", "--z", "rho_end",
                         "--out", str(out / "p.png")]],
        ["comparisons", ["sweep", str(install["spec"]), "--store", str(ro / "s.sqlite"), "--model", FAKE,
                         "--dry-run"]],
        ["fem", ["render", str(ro / "result"), "--out", str(out / "r.png"), "--no-reference"]],
        ["comparisons", ["sweep", str(install["spec"]), "--store", str(ro / "s.sqlite"), "--model", FAKE]],
    ]
    results = _run(install, cases)
    for (cli, argv), (code, err) in zip(cases[:-1], results[:-1], strict=True):
        assert code == 0, (cli, argv, err)
        assert err == "", (argv, err)  # no traceback, no warning (numba's locator, matplotlib's cache)
    code, err = results[-1]  # a sweep writes: refused up front, in one line
    assert code == 2 and err.count("\n") == 1 and "is read-only" in err and "--dry-run" in err, err
    assert sorted(p.name for p in ro.iterdir()) == before  # no -wal, -shm or journal beside the store
    assert (out / "fig" / "fig2.csv").is_file() and (out / "res" / "summary.json").is_file()
    assert (out / "s.csv").read_text().count("\n") == 3 and (out / "r_profiles.png").is_file()


def test_a_read_only_numba_cache_dir(install):
    """NUMBA_CACHE_DIR read-only (and the package and the home too): the kernels still run, cached
    in the user's private directory."""
    (code, err), = _run(install, [["lumped", ["run", SCENE, "--json"]]],
                        env={"NUMBA_CACHE_DIR": str(install["home"])})
    assert code == 0 and "Traceback" not in err, err
