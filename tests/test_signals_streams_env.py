"""Signals, streams and the environment (base.startup, base.cli): a Ctrl-C or SIGTERM early in any
CLI (while it still imports numpy, scipy, numba) is exit 130 with one line; a closed standard
output is a failed run; a terminal as the output is written, never read; a setting of the
environment that would break an import is one line (or, for the plotting backend, does not
matter: every plot is drawn by Agg into a file); a symbolic link loop as an output is one line."""
import os
import pty
import select
import signal
import subprocess
import sys
import time

import pytest

from helpers import ROOT, call
from sweep_fake import FAKE, TESTS, write_spec

SCENE = str(ROOT / "scenes" / "default.toml")
ENV = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), str(TESTS)]))
#: a long command of every CLI (it is interrupted long before it ends)
LONG = {"lumped": ["lumped", "figures", "--out", "OUT"],
        "fem": ["fem", "run", SCENE, "--set", "fem.elements_powder=400"],
        "comparisons": ["comparisons", "crosscheck", "--quick", "--out", "OUT"],
        "fem.render": ["fem.render", "RESULT", "--out", "OUT.png"]}


@pytest.mark.parametrize("cli", LONG)
@pytest.mark.parametrize("sig, delay", [(signal.SIGINT, 0.3), (signal.SIGTERM, 0.8)])
def test_an_early_ctrl_c_or_sigterm_is_exit_130_with_one_line(tmp_path, cli, sig, delay):
    from render_fixtures import write_result

    result = write_result(tmp_path / "result") if cli == "fem.render" else None
    argv = [str(result) if a == "RESULT" else a.replace("OUT", str(tmp_path / "out")) for a in LONG[cli]]
    proc = subprocess.Popen([sys.executable, "-m", *argv], cwd=tmp_path, env=ENV, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    time.sleep(delay)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, (cli, sig, err[-2000:])
    assert err.startswith("interrupted") and err.count("\n") == 1 and "Traceback" not in err, (cli, err)


def test_a_closed_standard_output_is_a_failed_run():
    """``lumped run ... >&-``: the result would be lost: exit 1, one line, before any work."""
    res = subprocess.run(f"{sys.executable} -m lumped run {SCENE} --json >&-", shell=True, cwd=ROOT, env=ENV,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 1, res.stderr
    assert res.stderr.startswith("error: standard output is closed") and res.stderr.count("\n") == 1


def test_an_export_to_a_terminal_writes_it_and_never_reads_it(tmp_path):
    """``sweep-export S --csv /dev/stdout`` on a terminal: the CSV on the terminal, no wait for input
    (the export's checks read only regular files; a terminal is written in place)."""
    from comparisons.sweeps import runner
    from comparisons.sweeps.spec import load_spec
    from comparisons.sweeps.store import Store

    spec = write_spec(tmp_path / "spec.toml", [0.1, 0.2], periods_us=[20])
    with Store(tmp_path / "s.sqlite") as st:
        runner.run_sweep(load_spec(spec), st, FAKE, workers=1, progress=False)
    master, slave = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "comparisons", "sweep-export", str(tmp_path / "s.sqlite"),
                             "--csv", "/dev/stdout"], stdin=slave, stdout=slave, stderr=subprocess.PIPE,
                            cwd=tmp_path, env=ENV)
    os.close(slave)
    text, t0 = b"", time.monotonic()
    while proc.poll() is None and time.monotonic() - t0 < 60:
        if select.select([master], [], [], 0.1)[0]:
            try:
                text += os.read(master, 65536)
            except OSError:
                break
    try:
        proc.wait(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail(f"sweep-export waited on the terminal: {text!r}")
    while select.select([master], [], [], 0.2)[0]:
        try:
            chunk = os.read(master, 65536)
        except OSError:
            break
        if not chunk:
            break
        text += chunk
    os.close(master)
    assert proc.returncode == 0, proc.stderr.read()
    assert b"pulse.amplitude" in text and b"2 cases written to /dev/stdout" in text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.sqlite", "spec.toml"]


def test_the_environment_cannot_break_a_command(tmp_path):
    """An unknown MPLBACKEND does not matter (every plot is drawn by Agg into a file); a
    NUMBA_NUM_THREADS numba cannot use is one line naming it (was numba's traceback at import)."""
    res = subprocess.run([sys.executable, "-m", "lumped", "figure", "2", "--out", str(tmp_path / "f")],
                         cwd=tmp_path, env={**ENV, "MPLBACKEND": "nosuchbackend"}, capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0 and (tmp_path / "f" / "fig2.png").stat().st_size > 1000, res.stderr
    for value in ("0", "-1", "two"):
        res = subprocess.run([sys.executable, "-m", "lumped", "run", SCENE], cwd=tmp_path,
                             env={**ENV, "NUMBA_NUM_THREADS": value}, capture_output=True, text=True,
                             timeout=120)
        assert res.returncode == 2 and res.stdout == "", res.stderr
        assert res.stderr.startswith("error: NUMBA_NUM_THREADS=") and res.stderr.count("\n") == 1, res.stderr


@pytest.mark.parametrize("argv", [
    ["lumped", "figure", "2", "--out", "LOOP"],
    ["fem", "run", SCENE, "--out", "LOOP"],
    ["comparisons", "crosscheck", "--out", "LOOP"],
    ["comparisons", "sweep-export", "STORE", "--csv", "LOOP"],
    ["comparisons", "sweep-plot", "STORE", "--x", "pulse.amplitude", "--z", "rho_end", "--out", "LOOP.png"],
    ["comparisons", "sweep", "SPEC", "--store", "LOOP", "--model", FAKE],
    ["fem", "render", str(ROOT), "--out", "LOOP.png"]])
def test_a_symbolic_link_loop_as_an_output_is_one_line(tmp_path, monkeypatch, capsys, argv):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "LOOP").symlink_to("LOOP2")
    (tmp_path / "LOOP2").symlink_to("LOOP")
    (tmp_path / "LOOP.png").symlink_to("LOOP.png")
    spec = write_spec(tmp_path / "spec.toml", [0.1], periods_us=[20])
    (tmp_path / "s.sqlite").write_bytes(b"")
    argv = [{"STORE": str(tmp_path / "s.sqlite"), "SPEC": str(spec)}.get(a, a) for a in argv]
    code, _, err = call(capsys, argv)
    assert code == 2 and err.startswith("error: ") and err.count("\n") == 1, err
    assert "symbolic link loop" in err and "Traceback" not in err, err


def test_a_signal_within_the_compiler_is_delivered_again(monkeypatch):
    """A Ctrl-C or SIGTERM that lands in numba's or llvmlite's Python code (a kernel compiled or
    loaded, partly through ctypes callbacks that print and drop what a handler raises: the
    interrupt was lost, the run went on to exit 0) is sent again a moment later; elsewhere it
    raises at once."""
    from base import interrupt

    sent = []
    monkeypatch.setattr(interrupt.os, "kill", lambda pid, sig: sent.append((pid, sig)))
    ns = {"sys": sys}
    exec(compile("frame = sys._getframe()", f"{os.sep}x{os.sep}numba{os.sep}core{os.sep}caching.py", "exec"),
         ns)
    interrupt.raise_interrupt(signal.SIGTERM, ns["frame"])  # within the compiler: no raise
    time.sleep(10 * interrupt.REDELIVER_S)
    assert sent == [(os.getpid(), signal.SIGTERM)]
    with pytest.raises(KeyboardInterrupt):
        interrupt.raise_interrupt(signal.SIGINT, sys._getframe())


def test_a_signal_that_a_library_swallowed_still_ends_the_run_as_interrupted(tmp_path):
    """A Ctrl-C that a library's bare ``except`` caught (seen: ``fem.render`` under SIGINT at
    0.3 s, exit 0 and nothing said, once in CI) ends the run as interrupted all the same: 130 and
    one line, not 0."""
    (tmp_path / "swallows.py").write_text(
        "import os, signal, time\n"
        "def main():\n"
        "    try:\n"
        "        os.kill(os.getpid(), signal.SIGINT)\n"
        "        time.sleep(1)\n"
        "    except:  # noqa: E722 (a library that swallows it)\n"
        "        pass\n"
        "    print('done')\n"
        "    return 0\n")
    env = dict(ENV, PYTHONPATH=os.pathsep.join([str(tmp_path), ENV["PYTHONPATH"]]))
    res = subprocess.run([sys.executable, "-c", "from base.startup import main; main('swallows')"],
                         cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60)
    assert res.returncode == 130 and res.stdout == "done\n", (res.returncode, res.stdout, res.stderr)
    assert res.stderr == "interrupted\n", res.stderr
