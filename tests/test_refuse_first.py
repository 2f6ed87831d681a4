"""All checks first, then create: a command refused by any check (a scheduler it cannot use, an
estimate above the limits, two outputs that are one directory) has created nothing (no store,
no --out, no marker); and a scheduler lost mid-sweep is a failed run (exit 1) that says how to
resume, with the finished cases stored."""
import json
import os
import socket
import subprocess
import sys
import threading
import time

import pytest

from comparisons.sweeps import backends
from helpers import call, snapshot
from sweep_fake import FAKE, write_spec

#: --scheduler values no command can use, and words of the refusal
SCHEDULERS = {
    "port 1": ("tcp://127.0.0.1:1", "cannot connect"),
    "a .invalid host": ("tcp://nowhere.invalid:8786", "cannot resolve host"),
    "a missing scheduler file": ("sched/missing.json", "scheduler file not found"),
    "empty": ("", "is empty"),
    "port 99999": ("tcp://127.0.0.1:99999", "1..65535"),
    "a file that is not JSON": ("NOTJSON", "not JSON"),
    "JSON without an address": ("NOADDRESS", "no \"address\""),
    "another service on the port": ("SSH", "does not answer as a Dask scheduler"),
    "a service that says nothing": ("SILENT", "no Dask handshake"),
}
COMMANDS = {
    "sweep": ["sweep", "SPEC", "--model", FAKE, "--store", "OUT/s.sqlite"],
    "sweep --dry-run": ["sweep", "SPEC", "--model", FAKE, "--store", "OUT/s.sqlite", "--dry-run"],
    "uniformity": ["uniformity", "--periods", "10", "--rods", "0", "--shells", "1.5", "--powders", "AM",
                   "--elements", "8", "--out", "OUT"],
    "stability": ["stability", "--cases", "default", "--powders", "AM", "--out", "OUT"],
    "claims": ["claims", "--quick", "--out", "OUT"],
    "design": ["design", "SCENE", "--density", "2500", "--out", "OUT"],
}


def _server(banner):
    """A TCP server on localhost that sends ``banner`` (None: nothing) to each connection."""
    srv = socket.create_server(("127.0.0.1", 0))

    def answer(conn):
        if banner:
            conn.sendall(banner)
        time.sleep(2)
        conn.close()

    def serve():
        while True:
            try:
                conn, _ = srv.accept()
            except OSError:
                return
            threading.Thread(target=answer, args=(conn,), daemon=True).start()

    threading.Thread(target=serve, daemon=True).start()
    return srv


@pytest.fixture(scope="module")
def services():
    ssh, silent = _server(b"SSH-2.0-OpenSSH_9.6\r\n" * 4), _server(None)
    yield {"SSH": f"tcp://127.0.0.1:{ssh.getsockname()[1]}",
           "SILENT": f"tcp://127.0.0.1:{silent.getsockname()[1]}"}
    ssh.close()
    silent.close()


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("scheduler", SCHEDULERS)
def test_a_scheduler_that_cannot_be_used_is_refused_before_anything_is_created(tmp_path, monkeypatch, capsys,
                                                                             services, command, scheduler):
    from helpers import ROOT

    monkeypatch.setattr(backends, "PROBE_TIMEOUT_S", 0.6)
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    spec = write_spec(work / "spec.toml", [0.1], periods_us=[20])
    (work / "notjson.json").write_text("address: tcp://127.0.0.1:8786\n")
    (work / "noaddress.json").write_text(json.dumps({"type": "Scheduler"}))
    value, words = SCHEDULERS[scheduler]
    value = {"NOTJSON": str(work / "notjson.json"), "NOADDRESS": str(work / "noaddress.json"),
             **services}.get(value, value)
    subs = {"SPEC": str(spec), "SCENE": str(ROOT / "scenes" / "default.toml")}
    argv = ["comparisons"] + [subs.get(a, a).replace("OUT", str(work / "out")) for a in COMMANDS[command]]
    before = snapshot(work)
    code, _, err = call(capsys, argv + ["--scheduler", value])
    assert code == 2, (command, scheduler, err)
    assert err.startswith("error: ") and err.count("\n") == 1 and words in err, (command, scheduler, err)
    assert snapshot(work) == before  # no store, no --out, no marker


def test_an_estimate_and_every_output_are_checked_before_any_output_is_made(tmp_path, capsys):
    """crosscheck's FE estimate (memory at 10^7 elements, work at 10^5) refuses before --out exists;
    atlas with --out and --data-dir one directory, or a --data-dir of the user's, makes neither."""
    from base.outputs import MARKER

    out = tmp_path / "D"
    for elements in ("10000000", "100000"):
        code, _, err = call(capsys, ["comparisons", "crosscheck", "--elements", elements, "--quick",
                                     "--out", str(out)])
        assert code == 2 and "refused" in err and err.count("\n") == 1, err
        assert not out.exists()
    same = tmp_path / "X"
    same.mkdir()
    users = tmp_path / "mine"
    users.mkdir()
    (users / "notes.txt").write_text("the user's")
    before = snapshot(tmp_path)
    for data_dir, target, words in ((same, same, "one directory"), (users, out, "not a result of this tool")):
        code, _, err = call(capsys, ["comparisons", "atlas", "--data-dir", str(data_dir), "--out",
                                     str(target), "--powders", "AM"])
        assert code == 2 and words in err and err.count("\n") == 1, err
        assert snapshot(tmp_path) == before and not (same / MARKER).exists() and not out.exists()


def _started(args, env, until, timeout=60):
    """A process of ``python -m ARGS`` (its own session), once ``until()`` holds."""
    proc = subprocess.Popen([sys.executable, "-m", *args], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    t0 = time.monotonic()
    while not until():
        assert proc.poll() is None and time.monotonic() - t0 < timeout, args
        time.sleep(0.05)
    return proc


def test_a_scheduler_lost_mid_sweep_is_a_failed_run_that_says_how_to_resume(tmp_path, monkeypatch, capsys):
    """The scheduler killed while the sweep runs: SweepAborted (exit 1) saying that the same command
    resumes (and that it can on local processes); what finished is stored, and the same sweep
    without --scheduler completes it."""
    from comparisons.cli import main
    from helpers import ROOT
    from sweep_fake import TESTS

    monkeypatch.setattr(backends, "CONNECT_TIMEOUT", "1s")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), str(TESTS)]), SWEEP_FAKE_SLEEP="0.1")
    sched = tmp_path / "sched.json"
    spec = write_spec(tmp_path / "spec.toml", [0.1, 0.2, 0.3, 0.4, 0.5, 0.6], periods_us=[20, 30, 40, 50])
    store = tmp_path / "s.sqlite"
    scheduler = _started(["distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0",
                          "--scheduler-file", str(sched), "--no-dashboard"], env,
                         lambda: sched.exists() and sched.stat().st_size > 0)
    worker = None
    try:
        worker = _started(["distributed.cli.dask_worker", "--scheduler-file", str(sched), "--nthreads", "1",
                           "--no-dashboard", "--no-nanny"], env, lambda: True)

        def kill_when_some_are_stored():
            import sqlite3

            t0 = time.monotonic()
            while time.monotonic() - t0 < 60:
                try:
                    with sqlite3.connect(store) as db:
                        if db.execute("SELECT count(*) FROM cases").fetchone()[0] >= 3:
                            break
                except sqlite3.Error:
                    pass
                time.sleep(0.05)
            scheduler.kill()

        threading.Thread(target=kill_when_some_are_stored, daemon=True).start()
        code = main(["sweep", str(spec), "--store", str(store), "--model", FAKE, "--scheduler", str(sched),
                     "--quiet"])
        err = capsys.readouterr().err
    finally:
        for proc in (scheduler, worker):
            if proc is not None and proc.poll() is None:
                proc.kill()
            if proc is not None:
                proc.wait(timeout=30)
    assert code == 1, err
    assert err.startswith("error: the Dask cluster was lost") and err.count("\n") == 1, err
    assert "run the same command again to resume" in err and "without --scheduler" in err
    from comparisons.sweeps.store import Store

    with Store(store, create=False) as st:
        done = len(st.rows())
    assert 3 <= done < 24  # what finished before is stored
    again = ["sweep", str(spec), "--store", str(store), "--model", FAKE, "--workers", "1", "--quiet"]
    assert main(again) == 0
    assert f"{done} already stored, {24 - done} run now" in capsys.readouterr().out
