"""What a sweep store guarantees against misuse: exports never over a store, no orphaned workers
after a SIGKILL of the driver, one model version per store unless asked, sizes refused before
anything is built, concurrent sweeps sharing the work, and lumped chunks equal to single runs."""
import os
import signal
import sqlite3
import sys
import time
import tracemalloc

import pytest

from comparisons.cli import main
from comparisons.sweeps import registry, runner
from comparisons.sweeps.spec import SpecError, load_spec
from comparisons.sweeps.store import Store, StoreError, is_sqlite, pid_alive
from sweep_fake import FAKE, ROOT, cli, write_spec


def n_rows(path):
    """The cases stored so far (0 while the sweep has created the file but not yet its tables)."""
    with sqlite3.connect(path) as db:
        try:
            return db.execute("SELECT count(*) FROM cases").fetchone()[0]
        except sqlite3.OperationalError as err:
            if "no such table" not in str(err):
                raise
            return 0


@pytest.fixture
def small_store(tmp_path):
    spec = write_spec(tmp_path / "spec.toml", [0.1, 0.2], periods_us=[20])
    store = tmp_path / "s.sqlite"
    with Store(store) as st:
        runner.run_sweep(load_spec(spec), st, FAKE, workers=1, progress=False)
    return store


def export(capsys, *args):
    code = main(["sweep-export", *map(str, args)])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_export_never_writes_over_its_store_nor_another_sqlite_file_unless_forced(tmp_path, small_store,
                                                                                   capsys):
    store = small_store
    before = store.read_bytes()
    link = tmp_path / "link.sqlite"
    link.symlink_to(store)
    for target, extra in ((store, []), (store, ["--force"]), (link, ["--force"]),
                          (tmp_path / "s.sqlite-wal", ["--force"]), (tmp_path / "s.sqlite-journal", [])):
        code, out, err = export(capsys, store, "--csv", target, *extra)
        assert code == 2, (target, extra, out)
        assert err.startswith("error: ") and "is the store being exported" in err
        assert len(err.strip().splitlines()) == 1
    assert store.read_bytes() == before and n_rows(store) == 2
    assert not (tmp_path / "s.sqlite-journal").exists()

    other = tmp_path / "other.sqlite"
    with sqlite3.connect(other) as db:
        db.execute("CREATE TABLE t (x)")
    code, _, err = export(capsys, store, "--csv", other)
    assert code == 2 and "is an SQLite file" in err and "--force" in err
    assert is_sqlite(other)
    code, _, err = export(capsys, store, "--csv", other, "--force")
    assert code == 0, err
    assert not is_sqlite(other) and other.read_text().startswith("pulse.amplitude,")
    # an existing CSV is replaced whole, and no temporary file is left beside it
    out = tmp_path / "out.csv"
    out.write_text("old\n" * 1000)
    assert export(capsys, store, "--csv", out)[0] == 0
    assert len(out.read_text().splitlines()) == 3
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []


def start_sweep(tmp_path, sleep):
    """A sweep of six fake cases of ``sleep`` s each on two workers, started in the background:
    ``(spec, store, process)``."""
    spec = write_spec(tmp_path / "spec.toml", [0.1, 0.2, 0.3, 0.4, 0.5, 0.6], periods_us=[20])
    store = tmp_path / "s.sqlite"
    proc = cli("sweep", spec, "--store", store, "--model", FAKE, "--workers", "2", "--no-progress",
               env={"SWEEP_FAKE_SLEEP": f"{sleep}"}, popen=True)
    return spec, store, proc


def wait_until(proc, condition, timeout=60.0):
    """Poll ``condition()`` until it holds, while the process ``proc`` still runs (at most ``timeout`` s)."""
    deadline = time.monotonic() + timeout
    while not condition():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.05)


def _children(pid):
    try:
        return [int(c) for c in open(f"/proc/{pid}/task/{pid}/children").read().split()]
    except OSError:
        return []


def test_sigkill_of_the_driver_leaves_no_worker_alive_and_the_sweep_resumes(tmp_path):
    spec, store, proc = start_sweep(tmp_path, sleep=1.0)
    try:
        wait_until(proc, lambda: len(_children(proc.pid)) >= 2)  # the pool's two workers are up
        time.sleep(0.3)
        workers = _children(proc.pid)
        proc.send_signal(signal.SIGKILL)  # the driver alone, not its process group
        proc.wait(timeout=10)
        t0 = time.monotonic()
        while any(pid_alive(w) for w in workers) and time.monotonic() - t0 < 10:
            time.sleep(0.05)
        alive = [w for w in workers if pid_alive(w)]
        assert not alive, f"workers {alive} outlived their driver"
        assert time.monotonic() - t0 < 2  # they noticed within a second or so, not at the end of their case
    finally:
        for w in _children(proc.pid):
            os.kill(w, signal.SIGKILL)
        if proc.poll() is None:
            proc.kill()
    # the dead driver's claims are free: the same command does the rest, each case once
    res = cli("sweep", spec, "--store", store, "--model", FAKE, "--workers", "2", "--no-progress")
    assert res.returncode == 0, res.stderr
    with Store(store) as st:
        rows = st.rows()
        assert st.db.execute("SELECT count(*) FROM claims").fetchone()[0] == 0
    assert len(rows) == 6 and len({r["case_key"] for r in rows}) == 6
    assert all(r["status"] == "ok" and r["attempts"] == 1 for r in rows)


MODEL_SOURCE = '''
def f(scene):
    return {"rho_end": scene.pulse.amplitude / 1e6}
'''


def test_a_store_refuses_results_of_another_model_version_unless_asked(tmp_path, monkeypatch, capsys):
    module = tmp_path / "versioned_model_for_test.py"
    module.write_text(MODEL_SOURCE)
    monkeypatch.syspath_prepend(str(tmp_path))
    model = "versioned_model_for_test:f"
    store = tmp_path / "s.sqlite"
    spec_a = load_spec(write_spec(tmp_path / "a.toml", [0.1, 0.2], periods_us=[20]))
    spec_b = load_spec(write_spec(tmp_path / "b.toml", [0.3], periods_us=[20]))
    v1 = registry.model_version(model)
    with Store(store) as st:
        runner.run_sweep(spec_a, st, model, workers=1, progress=False)
        assert [r["model_version"] for r in st.rows()] == [v1, v1]
        assert st.db.execute("SELECT model_version FROM runs").fetchone()[0] == v1
    module.write_text(MODEL_SOURCE + "# a change of the model's code\n")
    v2 = registry.model_version(model)
    assert v2 != v1 and v2.split("+")[0] == v1.split("+")[0]  # same package version, other sources
    with Store(store) as st:
        with pytest.raises(StoreError) as err:
            runner.run_sweep(spec_b, st, model, workers=1, progress=False)
        assert f"2 at version {v1}" in str(err.value) and f"this code is version {v2}" in str(err.value)
        assert "--allow-mixed-versions" in str(err.value)
        assert len(st.rows()) == 2  # nothing added
    args = ["sweep", str(tmp_path / "b.toml"), "--store", str(store), "--model", model, "--no-progress"]
    assert main(args + ["--dry-run"]) == 2  # the dry run says what the run would do
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count(f"version {v1}") == 2 and "Traceback" not in err
    assert main(args + ["--allow-mixed-versions"]) == 0
    with Store(store) as st:
        assert sorted(r["model_version"] for r in st.rows()) == sorted([v1, v1, v2])
        assert st.versions(model) == {v1: 2, v2: 1}


V1_SCHEMA = """
CREATE TABLE runs (run_id INTEGER PRIMARY KEY, started TEXT NOT NULL, finished TEXT, spec TEXT,
    model TEXT NOT NULL, backend TEXT NOT NULL, n_cases INTEGER NOT NULL, outcome TEXT);
CREATE TABLE cases (id INTEGER PRIMARY KEY, model TEXT NOT NULL, case_key TEXT NOT NULL,
    scene_hash TEXT NOT NULL, inputs TEXT NOT NULL, results TEXT, status TEXT NOT NULL, error TEXT,
    traceback TEXT, runtime_s REAL, attempts INTEGER NOT NULL DEFAULT 1, run_id INTEGER,
    finished TEXT NOT NULL, UNIQUE (model, case_key, scene_hash));
INSERT INTO cases (model, case_key, scene_hash, inputs, status, finished)
    VALUES ('lumped', '{}', 'abc', '{"axes": {}, "scene": {}}', 'ok', '2026-01-01');
PRAGMA user_version = 1;
"""


def test_a_store_of_the_first_schema_is_read_and_its_rows_count_as_of_unknown_version(tmp_path):
    path = tmp_path / "old.sqlite"
    with sqlite3.connect(path) as db:
        db.executescript(V1_SCHEMA)
    with Store(path) as st:
        assert st.rows()[0]["model_version"] is None
        with pytest.raises(StoreError, match="1 at an unrecorded version"):
            st.check_version("lumped", registry.model_version("lumped"))
        st.check_version("lumped", registry.model_version("lumped"), allow_mixed=True)
        st.check_version("fem", registry.model_version("fem"))  # other models: no rows, no conflict


def test_a_huge_spec_is_refused_from_its_axes_before_anything_is_built(tmp_path, capsys):
    huge = tmp_path / "huge.toml"
    huge.write_text(f'base = "{ROOT / "scenes" / "default.toml"}"\n[axes]\n'
                    '"pulse.amplitude" = {linspace = [0.1, 2.0, 10000], unit = "GPa"}\n'
                    '"pulse.period" = {logspace = [0, 3, 10000], unit = "us"}\n')
    store = tmp_path / "s.sqlite"
    for extra in (["--dry-run"], []):
        t0 = time.monotonic()
        code = main(["sweep", str(huge), "--store", str(store), "--model", FAKE, *extra])
        err = capsys.readouterr().err
        assert code == 2
        assert "has 100,000,000 cases (10000 x 10000), more than the limit of 1,000,000" in err
        assert "--max-cases" in err and len(err.strip().splitlines()) == 1
        assert time.monotonic() - t0 < 5  # nothing built (10^8 cases would take hours and ~500 GB)
    assert not store.exists()
    assert main(["sweep", str(huge), "--store", str(store), "--max-cases", "99999999", "--dry-run"]) == 2
    assert "more than the limit of 99,999,999" in capsys.readouterr().err


def test_a_dry_run_streams_the_cases(tmp_path, capsys):
    spec_path = tmp_path / "mid.toml"
    spec_path.write_text(f'base = "{ROOT / "scenes" / "default.toml"}"\n[axes]\n'
                         '"pulse.amplitude" = {linspace = [0.1, 2.0, 40], unit = "GPa"}\n'
                         '"pulse.period" = {logspace = [0, 3, 25], unit = "us"}\n')
    args = ["sweep", str(spec_path), "--store", str(tmp_path / "s.sqlite"), "--dry-run", "--no-progress"]
    assert main(args + ["--max-cases", "999"]) == 2
    assert "1,000 cases" in capsys.readouterr().err
    tracemalloc.start()
    try:
        assert main(args + ["--max-cases", "1000"]) == 0
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert "1000 cases (40 x 25; 0 invalid scenes)" in capsys.readouterr().out
    # a list of the 1000 validated cases alone holds ~5 MB; streaming holds one case at a time
    assert peak < 1e6, f"dry run peak {peak / 1e6:.1f} MB"


def test_two_sweeps_on_one_store_share_the_cases(tmp_path):
    spec = write_spec(tmp_path / "spec.toml", [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8],
                      periods_us=[20, 30, 40])
    store = tmp_path / "s.sqlite"
    args = ("sweep", spec, "--store", store, "--model", FAKE, "--workers", "2", "--no-progress")
    procs = [cli(*args, env={"SWEEP_FAKE_SLEEP": "0.5"}, popen=True) for _ in range(2)]
    outs = [p.communicate(timeout=120) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], outs
    ran = []
    for out, _ in outs:
        line = next(ln for ln in out.splitlines() if ln.startswith("24 cases:"))
        ran.append(int(line.split(" already stored, ")[1].split(" run now")[0]))
    assert sum(ran) == 24 and min(ran) > 0, outs  # every case done once, by one of them
    with Store(store) as st:
        rows = st.rows()
        assert st.db.execute("SELECT count(*) FROM claims").fetchone()[0] == 0
        assert st.db.execute("SELECT count(*) FROM runs WHERE outcome = 'complete'").fetchone()[0] == 2
    assert len(rows) == 24 and len({r["case_key"] for r in rows}) == 24
    assert all(r["status"] == "ok" and r["attempts"] == 1 for r in rows)
    assert len({r["run_id"] for r in rows}) == 2


def test_a_live_claim_is_respected_and_a_dead_one_taken_over(tmp_path):
    spec = load_spec(write_spec(tmp_path / "spec.toml", [0.1, 0.2], periods_us=[20]))
    cases = spec.cases()
    with Store(tmp_path / "s.sqlite") as st:
        other = st.start_run("x", FAKE, "test", 2)  # a live run: this very process, beating now
        todo, _, _ = st.claim(FAKE, cases, other)
        assert todo == cases
        mine = st.start_run("y", FAKE, "test", 2)
        assert st.claim(FAKE, cases, mine) == ([], [], cases)
        st.db.execute("UPDATE runs SET pid = ? WHERE run_id = ?", (_dead_pid(), other))  # its process died
        assert st.claim(FAKE, cases, mine)[0] == cases
        third = st.start_run("z", FAKE, "test", 2)
        assert st.claim(FAKE, cases, third)[2] == cases  # now mine is the live claim
        st.finish_run(mine, "interrupted")  # ending a run frees its claims
        assert st.claim(FAKE, cases, third)[0] == cases


def _dead_pid():
    import subprocess

    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_lumped_chunks_share_prepared_and_give_exactly_the_single_runs(monkeypatch):
    from lumped import solver

    spec = load_spec(ROOT / "scenes" / "sweeps" / "fig1_period_amplitude.toml")
    periods = spec.axes[1].values[::10]  # 1, 31.6, 1000 us
    cases = [c for c in spec.iter_cases(inner=runner.PULSE_AXES)
             if c.axes["pulse.amplitude"] in (0.5e9, 1.5e9, 3.0e9) and c.axes["pulse.period"] in periods]
    assert len(cases) == 18 and {c.axes["powder.name"] for c in cases} == {"AM", "alpha-AM"}
    built = []
    real = solver.Prepared.__init__
    monkeypatch.setattr(solver.Prepared, "__init__",
                        lambda self, scene, **kw: built.append(1) or real(self, scene, **kw))
    outcomes = registry.run_chunk(registry.MODELS["lumped"], [c.raw for c in cases])
    assert len(built) == 2  # one per powder, not one per case
    import json

    for c, out in zip(cases, outcomes, strict=True):
        assert out["status"] == "ok", out["error"]
        assert json.loads(out["results"]) == solver.solve(c.scene).summary()  # exactly, key by key
    # the map's chunks: half a powder's 252 cases each (2 per worker); other models: one case per task
    assert runner.chunk_size(spec.n_cases, 2, True) == 126 and runner.chunk_size(spec.n_cases, 2, False) == 1


def test_spec_errors_are_refused_the_same_before_and_during_a_run(tmp_path):
    spec_path = write_spec(tmp_path / "spec.toml", [0.1, 0.2], periods_us=[20])
    with pytest.raises(SpecError, match="more than the limit of 1"):
        with Store(tmp_path / "s.sqlite") as st:
            runner.run_sweep(load_spec(spec_path), st, FAKE, workers=1, progress=False, max_cases=1)
    with Store(tmp_path / "s.sqlite") as st:
        assert st.rows() == [] and st.db.execute("SELECT count(*) FROM runs").fetchone()[0] == 0


def test_a_damaged_store_is_refused_by_every_command_and_never_written(tmp_path, small_store, capsys):
    """One page overwritten (0xff): every command that opens the store refuses it with one error
    line (exit 2) and leaves its bytes as they were (it used to take a sweep's 'runs' row, and end
    in a traceback with new cases)."""
    with sqlite3.connect(small_store) as db:  # everything into the main file
        db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    for extra in ("-wal", "-shm"):
        (tmp_path / f"s.sqlite{extra}").unlink(missing_ok=True)
    good = small_store.read_bytes()
    page = 4096
    assert len(good) >= 6 * page
    more = write_spec(tmp_path / "more.toml", [0.1, 0.2, 0.3], periods_us=[20])
    commands = [["sweep", more, "--store", small_store, "--model", FAKE, "--workers", "1", "--quiet"],
                ["sweep", more, "--store", small_store, "--model", FAKE, "--dry-run"],
                ["sweep-export", small_store, "--csv", tmp_path / "x.csv"],
                ["sweep-plot", small_store, "--x", "pulse.amplitude", "--z", "rho_end",
                 "--out", tmp_path / "x.png"],
                ["stability", "--cases", "default", "--powders", "AM", "--store", small_store,
                 "--out", tmp_path / "stab"]]
    for k in (1, 3, 5):  # a table's page, an index's, the last
        bad = bytearray(good)
        bad[k * page:(k + 1) * page] = b"\xff" * page
        small_store.write_bytes(bytes(bad))
        for args in commands:
            code = main([str(a) for a in args])
            err = capsys.readouterr().err
            assert code == 2, (k, args[0], err)
            assert err.startswith("error: ") and err.count("\n") == 1 and str(small_store) in err, err
            assert "damaged" in err or "not a usable SQLite store" in err
            assert small_store.read_bytes() == bytes(bad), (k, args[0])
    assert not (tmp_path / "x.csv").exists() and not (tmp_path / "x.png").exists()


def test_sigterm_stops_a_sweep_as_ctrl_c_does_and_it_resumes(tmp_path):
    spec, store, proc = start_sweep(tmp_path, sleep=0.5)
    try:
        wait_until(proc, lambda: store.exists() and n_rows(store) >= 1)  # a case finished and stored
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130 and err.startswith("interrupted (") and err.count("\n") == 1, err
    with Store(store) as st:
        assert st.db.execute("SELECT outcome FROM runs").fetchone()[0] == "interrupted"
        assert st.db.execute("SELECT count(*) FROM claims").fetchone()[0] == 0
    res = cli("sweep", spec, "--store", store, "--model", FAKE, "--workers", "2", "--no-progress")
    assert res.returncode == 0 and n_rows(store) == 6, res.stderr


def test_a_models_version_hashes_the_sources_it_names(tmp_path, monkeypatch):
    (tmp_path / "named_sources_model.py").write_text(
        MODEL_SOURCE + "f.sources = ('named_sources_model', 'named_sources_helper')\n")
    (tmp_path / "named_sources_helper.py").write_text("X = 1\n")
    (tmp_path / "named_sources_other.py").write_text("Y = 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    model = "named_sources_model:f"
    v1 = registry.model_version(model)
    (tmp_path / "named_sources_other.py").write_text("Y = 2\n")  # not named: the same version
    assert registry.model_version(model) == v1
    (tmp_path / "named_sources_helper.py").write_text("X = 2\n")  # named: another version
    assert registry.model_version(model) != v1


def test_a_study_models_version_hashes_the_packages_it_stands_on():
    """A model under comparisons/ without ``sources`` (the atlas's point) is defined by comparisons/,
    fem/, lumped/ and base/: a changed FE or lumped model must not reuse its stored points; a model
    under fem/ by fem/, lumped/ and base/ only."""
    def packages(target):
        return {f.relative_to(ROOT).parts[0] for f in registry.source_files(target)}

    assert packages("comparisons.atlas.study:point_model") == {"comparisons", "fem", "lumped", "base"}
    assert packages("fem.auto:max_step") == {"fem", "lumped", "base"}
    assert packages("comparisons.sweeps.registry:lumped_model") == {"lumped", "base"}
