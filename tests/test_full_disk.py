"""A full disk (here: the file-size limit, ``ulimit -f``, which needs no privileges; SIGXFSZ ignored
as the CLIs ignore it, so that a write fails with EFBIG as it fails with ENOSPC on a full file
system) ends every writing command as a failed run: exit 1, one ``error:`` line naming the file,
nothing half-written left (no partial file, no temporary file, no ``.partial`` directory, no new
result directory), an older result kept. And the write helpers themselves under an injected
ENOSPC."""
import errno
import json
import os
import subprocess
import sys

import pytest

from helpers import ROOT
from sweep_fake import TESTS

SCENE = str(ROOT / "scenes" / "default.toml")
SMALL_FE = ["--set", "fem.elements_powder=12", "--set", "fem.elements_shell=2", "--set", "fem.t_max=4e-6"]

#: Runs CLI commands in one process under a file-size limit each: on stdin as JSON ``[warm, cases]``,
#: ``warm`` commands run first without a limit (``[[cli, [args...]], ...]``), then the
#: ``[[limit_bytes, cli, [args...]], ...]``; prints ``[[code, stderr], ...]``. ``race`` in a
#: command's place makes the FE's room check pass (the disk filling between the check and the write).
DRIVER = r"""
import contextlib, io, json, os, resource, signal, sys
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
from base.startup import install
install()
warm, cases = json.load(sys.stdin)
for cli, argv in warm:  # load (or compile) the kernels first: numba's own cache is not the test
    with contextlib.redirect_stderr(io.StringIO()), contextlib.redirect_stdout(io.StringIO()):
        __import__(f"{cli}.cli", fromlist=["main"]).main(argv)
out = []
for limit, cli, argv in cases:
    if cli == "race":
        import fem.output, fem.scene_run
        fem.output.FrameWriter.check_room = lambda self, n, what: None
        fem.scene_run.check_output_space = lambda plan, d: None
        cli = "fem"
    main = __import__(f"{cli}.cli", fromlist=["main"]).main
    err = io.StringIO()
    resource.setrlimit(resource.RLIMIT_FSIZE, (limit, resource.RLIM_INFINITY))
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except SystemExit as e:
            code = e.code
    resource.setrlimit(resource.RLIMIT_FSIZE, (resource.RLIM_INFINITY, resource.RLIM_INFINITY))
    out.append([code, err.getvalue()])
sys.stdout.write(json.dumps(out))
sys.stdout.flush()
os._exit(0)  # as the CLIs do after a broken HDF5 file (base.outputs.EXIT_AT_ONCE)
"""


def run_limited(cases, cwd):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), str(TESTS)]))
    warm = [["lumped", ["run", SCENE, "--json"]], ["fem", ["run", SCENE, *SMALL_FE, "--json"]]]
    res = subprocess.run([sys.executable, "-c", DRIVER], input=json.dumps([warm, cases]), capture_output=True,
                         text=True, cwd=cwd, env=env, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    return json.loads(res.stdout)


def listing(root):
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """Every writing command once under a limit its output exceeds, in one process; the files before."""
    from comparisons.sweeps import runner
    from comparisons.sweeps.spec import load_spec
    from comparisons.sweeps.store import Store
    from sweep_fake import FAKE, write_spec

    top = tmp_path_factory.mktemp("full")
    spec = write_spec(top / "spec.toml", [0.1, 0.2, 0.3], periods_us=[20, 30])
    with Store(top / "s.sqlite") as st:
        runner.run_sweep(load_spec(spec), st, FAKE, workers=1, progress=False)
    (top / "old.csv").write_text("an older export\n")
    before = listing(top)
    cases = {
        "lumped figure": [20_000, "lumped", ["figure", "2", "--out", "fig", "--quiet"]],
        "fem run": [60_000, "fem", ["run", SCENE, *SMALL_FE, "--set", "fem.output_every=1", "--out", "res"]],
        "fem run, the disk filling after the check": [
            60_000, "race", ["run", SCENE, *SMALL_FE, "--set", "fem.output_every=1", "--out", "race"]],
        "sweep-export": [300, "comparisons", ["sweep-export", "s.sqlite", "--csv", "old.csv"]],
        "sweep-plot": [2_000, "comparisons", ["sweep-plot", "s.sqlite", "--x", "pulse.amplitude", "--z",
                                              "rho_end", "--color", "pulse.period", "--out", "plot.png"]],
        "sweep --store": [3_000, "comparisons", ["sweep", "spec.toml", "--store", "new.sqlite", "--model",
                                                 FAKE, "--workers", "1", "--quiet"]],
    }
    results = run_limited(list(cases.values()), top)
    return top, before, dict(zip(cases, results, strict=True))


@pytest.mark.parametrize("command, names", [
    ("lumped figure", "fig2.csv"), ("fem run", "res"),
    ("fem run, the disk filling after the check", "result.h5"), ("sweep-export", "old.csv"),
    ("sweep-plot", "plot.png"), ("sweep --store", "new.sqlite")])
def test_a_full_disk_is_a_failed_run_naming_the_file_and_leaving_nothing(written, command, names):
    top, before, results = written
    code, err = results[command]
    assert code == 1, (command, err)
    assert err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err, (command, err)
    assert names in err and ("File too large" in err or "full" in err or "space" in err), (command, err)
    # nothing half-written: only what was there before (and the FE's lock files, by design)
    assert [p for p in listing(top) if not p.endswith(".lock")] == before, command
    assert (top / "old.csv").read_text() == "an older export\n"


def test_the_write_helpers_under_an_injected_enospc(tmp_path, monkeypatch):
    """``staged`` (every result file), the marker and the stdout flush: ENOSPC is WriteFailed /
    a failed run naming the file; the older file is kept and no temporary file is left."""
    from base import outputs
    from base.cli import run_command
    from base.errors import WriteFailed
    from base.provenance import write_csv

    target = tmp_path / "t.csv"
    target.write_text("older\n")
    real = os.replace

    def full(src, dst):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "replace", full)
    with pytest.raises(WriteFailed, match="t.csv.*No space left"):
        write_csv(target, [{"a": 1.0}], {"what": "test"})
    with pytest.raises(WriteFailed, match="No space left"):
        outputs.write_marker(tmp_path, "x")
    monkeypatch.setattr(os, "replace", real)
    assert target.read_text() == "older\n" and sorted(p.name for p in tmp_path.iterdir()) == ["t.csv"]

    def prints(args):
        print("a result")

    class Full:  # standard output to a full disk (> /dev/full)
        def write(self, text):
            return len(text)

        def flush(self):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(sys, "stdout", Full())
    assert run_command(prints, None) == 1


def test_stdout_to_a_full_device_is_a_failed_run():
    """``lumped run ... > /dev/full``: exit 1 and one line, not exit 0 with the result lost (nor the
    interpreter's 'Exception ignored' at exit)."""
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full here")
    res = subprocess.run(f"{sys.executable} -m lumped run {SCENE} --json > /dev/full", shell=True, cwd=ROOT,
                         capture_output=True, text=True, timeout=120,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert res.returncode == 1, res.stderr
    assert res.stderr.startswith("error: ") and res.stderr.count("\n") == 1, res.stderr
    assert "standard output" in res.stderr and "No space left" in res.stderr
