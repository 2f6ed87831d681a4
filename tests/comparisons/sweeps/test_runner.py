"""Sweep runner: interruption and resume, failures, killed workers, Dask vs processes, real lumped runs."""
import os
import signal
import sqlite3
import time

import pytest

from comparisons.sweeps import backends, registry, runner
from comparisons.sweeps.spec import load_spec
from comparisons.sweeps.store import Store
from sweep_fake import FAKE, ROOT, cli, write_spec

AMPS = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]  # GPa; x 2 periods = 12 cases


def stored_count(path):
    if not path.exists():
        return 0
    try:
        with sqlite3.connect(path, timeout=5) as db:
            return db.execute("SELECT count(*) FROM cases WHERE status = 'ok'").fetchone()[0]
    except sqlite3.OperationalError:  # not created yet
        return 0


def expected_keys(spec_path):
    return sorted(c.key for c in load_spec(spec_path).cases())


def assert_complete_once(store_path, spec_path, model=FAKE):
    with Store(store_path) as st:
        rows = st.rows(model)
    keys = sorted(r["case_key"] for r in rows)
    assert keys == expected_keys(spec_path)  # every case, each exactly once
    assert all(r["status"] == "ok" for r in rows)
    assert all(r["attempts"] == 1 for r in rows)  # nothing stored was run again
    return rows


def run_until_killed(spec, store, sig, k, env):
    proc = cli("sweep", spec, "--store", store, "--model", FAKE, "--workers", "2", "--no-progress",
               env=env, popen=True)
    try:
        deadline = time.monotonic() + 60
        while stored_count(store) < k:
            assert proc.poll() is None, f"sweep ended before being interrupted: {proc.communicate()}"
            assert time.monotonic() < deadline, "sweep too slow"
            time.sleep(0.02)
        os.killpg(proc.pid, sig)  # the CLI and its workers (Ctrl-C reaches the whole process group)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return proc.returncode, out, err


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT])
def test_interrupted_sweep_resumes_with_every_case_exactly_once(tmp_path, sig):
    spec = write_spec(tmp_path / "spec.toml", AMPS)
    store = tmp_path / "store.sqlite"
    env = {"SWEEP_FAKE_SLEEP": "0.15"}
    rc, out, err = run_until_killed(spec, store, sig, 3, env)
    n_before = stored_count(store)
    assert 3 <= n_before < 12, "the interruption came too late to test anything"
    if sig == signal.SIGINT:
        assert rc == 130 and "interrupted" in err and "Traceback" not in err, err
    else:
        assert rc == -signal.SIGKILL
    res = cli("sweep", spec, "--store", store, "--model", FAKE, "--workers", "2", "--no-progress", env=env)
    assert res.returncode == 0, res.stderr
    assert f"{n_before} already stored, {12 - n_before} run now" in res.stdout
    assert_complete_once(store, spec)
    again = cli("sweep", spec, "--store", store, "--model", FAKE, "--no-progress")
    assert "12 already stored, 0 run now" in again.stdout


def test_keyboard_interrupt_inside_a_case_stops_the_sweep_and_it_resumes(tmp_path, monkeypatch):
    spec_path = write_spec(tmp_path / "spec.toml", AMPS)
    store = tmp_path / "store.sqlite"
    monkeypatch.setenv("SWEEP_FAKE_INTERRUPT", f"{0.4e9!r}:{tmp_path / 'marker'}")
    spec = load_spec(spec_path)
    with Store(store) as st:
        t0 = time.monotonic()
        with pytest.raises(KeyboardInterrupt) as info:
            runner.run_sweep(spec, st, FAKE, workers=2, progress=False)
        # the workers are stopped at once (SIGTERM kills them: they must not inherit the driver's
        # SIGTERM handler, else each one would be waited for, 5 s)
        assert time.monotonic() - t0 < 4
        assert info.value.report.interrupted
        rows = st.rows(FAKE)
        assert len(rows) < 12
        # the interrupted case (of the two at 0.4 GPa, the one a worker took first: its period is in
        # the marker) is not stored
        T_hit = float((tmp_path / "marker").read_text())
        assert not any(r["inputs"]["axes"]["pulse.amplitude"] == 0.4e9 and r["inputs"]["axes"]["pulse.period"]
                       == T_hit for r in rows)
        report = runner.run_sweep(spec, st, FAKE, workers=2, progress=False)
        assert report.stored_before == len(rows) and report.ran == 12 - len(rows)
    assert_complete_once(store, spec_path)


def test_killed_worker_process_is_replaced_and_no_case_is_lost(tmp_path, monkeypatch):
    spec_path = write_spec(tmp_path / "spec.toml", AMPS)
    store = tmp_path / "store.sqlite"
    marker = tmp_path / "died"
    monkeypatch.setenv("SWEEP_FAKE_DIE", f"{0.3e9!r}:{marker}")
    with Store(store) as st:
        report = runner.run_sweep(load_spec(spec_path), st, FAKE, workers=2, progress=False)
    assert marker.exists()  # a worker really died
    assert report.failed == 0
    assert_complete_once(store, spec_path)


def test_case_that_always_kills_its_worker_is_recorded_as_failed(tmp_path, monkeypatch):
    spec_path = write_spec(tmp_path / "spec.toml", AMPS, periods_us=[20])
    monkeypatch.setenv("SWEEP_FAKE_DIE_ALWAYS", repr(0.3e9))
    monkeypatch.setenv("SWEEP_FAKE_SLEEP", "0.2")
    blamed = []
    real = backends.StartLog.culprits
    monkeypatch.setattr(backends.StartLog, "culprits",
                        lambda self, processes: blamed.append(real(self, processes)) or blamed[-1])
    t0 = time.monotonic()
    with Store(tmp_path / "s.sqlite") as st:
        report = runner.run_sweep(load_spec(spec_path), st, FAKE, workers=2, progress=False)
        rows = st.rows()
    assert time.monotonic() - t0 < 10  # the pool's SIGTERM stops the other worker at once
    killers = {c.index for c in load_spec(spec_path).cases() if c.axes["pulse.amplitude"] == 0.3e9}
    # only the killers are blamed, each twice, with their own exit code
    assert all(set(b) <= killers and set(b.values()) == {3} for b in blamed), (blamed, killers)
    assert sorted(i for b in blamed for i in b) == sorted(2 * list(killers))
    assert report.ran == 6 and report.failed == 1
    assert len(rows) == 6 and len({r["case_key"] for r in rows}) == 6
    for r in rows:
        if r["inputs"]["axes"]["pulse.amplitude"] == 0.3e9:
            assert r["status"] == "failed"
            assert r["error"] == "WorkerDied: the worker process running this case died twice (exit code 3)"
        else:  # the cases running beside it are not blamed
            assert r["status"] == "ok" and r["attempts"] == 1


def test_failing_case_is_recorded_not_fatal_and_retried_only_on_request(tmp_path):
    spec = write_spec(tmp_path / "spec.toml", [0.1, 0.2, 0.3], periods_us=[20],
                      extra='"geometry.rod_radius" = {values = [1, 10], unit = "mm"}')  # 10 mm: invalid
    store = tmp_path / "store.sqlite"
    args = ("sweep", spec, "--store", store, "--model", FAKE, "--no-progress", "--workers", "2")
    assert "0 stored ok, 0 stored failed, 6 to run" in cli(*args, "--dry-run").stdout
    assert not store.exists()  # a dry run creates nothing
    res = cli(*args, env={"SWEEP_FAKE_FAIL": repr(0.2e9)})
    assert res.returncode == 0, res.stderr
    assert "6 cases: 0 already stored, 6 run now, 4 of them failed" in res.stdout
    with Store(store) as st:
        rows = {(r["inputs"]["axes"]["pulse.amplitude"], r["inputs"]["axes"]["geometry.rod_radius"]): r
                for r in st.rows()}
    assert len(rows) == 6
    bad = rows[(0.2e9, 1e-3)]
    assert bad["status"] == "failed" and bad["results"] is None
    assert bad["error"] == "RuntimeError: fake failure at p_m = 200000000.0"
    invalid = rows[(0.1e9, 10e-3)]
    assert (invalid["status"] == "failed" and "rod_radius" in invalid["error"]
            and "SceneError" in invalid["error"])
    assert rows[(0.1e9, 1e-3)]["status"] == "ok" and rows[(0.3e9, 1e-3)]["status"] == "ok"

    dry = cli(*args, "--dry-run")
    assert "6 cases (3 x 1 x 2; 3 invalid scenes)" in dry.stdout
    assert "2 stored ok, 4 stored failed, 0 to run" in dry.stdout
    assert "4 to run" in cli(*args, "--dry-run", "--retry-failed").stdout
    # without --retry-failed the failure stays, and nothing runs (even though it would now succeed)
    res = cli(*args)
    assert "6 already stored, 0 run now" in res.stdout
    with Store(store) as st:
        assert {r["case_key"]: r for r in st.rows()}[bad["case_key"]]["status"] == "failed"
    # on request, the failed cases run again: the fake failure is gone, the invalid scenes stay invalid
    res = cli(*args, "--retry-failed")
    assert res.returncode == 0, res.stderr
    assert "2 already stored, 4 run now, 3 of them failed" in res.stdout
    with Store(store) as st:
        after = {r["case_key"]: r for r in st.rows()}
    assert len(after) == 6
    fixed = after[bad["case_key"]]
    assert fixed["status"] == "ok" and fixed["error"] is None and fixed["attempts"] == 2
    assert fixed["results"]["rho_end"] == pytest.approx(1000.0 + 200.0 + 20.0 / 3.0)


def _comparable(rows):
    return sorted((r["case_key"], r["scene_hash"], r["inputs"], r["results"], r["status"], r["error"])
                  for r in rows)


def test_dask_local_cluster_gives_the_same_rows_as_processes(tmp_path, monkeypatch):
    import distributed  # a dependency of the project (dask[distributed])
    spec_path = write_spec(tmp_path / "spec.toml", [0.1, 0.2, 0.3, 0.4], periods_us=[20, 30, 40])
    monkeypatch.setenv("SWEEP_FAKE_FAIL", repr(0.3e9))
    spec = load_spec(spec_path)
    with Store(tmp_path / "p.sqlite") as st:
        runner.run_sweep(spec, st, FAKE, workers=2, progress=False)
        by_processes = st.rows()
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, protocol="tcp",
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        # through the CLI: its process is a client; the cases run in this process's cluster threads
        res = cli("sweep", spec_path, "--store", tmp_path / "d.sqlite", "--model", FAKE,
                  "--scheduler", cluster.scheduler_address)
        assert res.returncode == 0, res.stderr
        assert "12 cases: 0 already stored, 12 run now, 3 of them failed" in res.stdout
        assert res.stderr == ""  # no progress bar off a terminal (stderr is a pipe here)
        with Store(tmp_path / "d.sqlite") as st:
            by_dask = st.rows()
    assert len(by_dask) == 12
    assert _comparable(by_dask) == _comparable(by_processes)
    with Store(tmp_path / "d.sqlite") as st:
        backend = st.db.execute("SELECT backend FROM runs").fetchone()[0]
    assert backend.startswith("dask:tcp://127.0.0.1")


def test_real_lumped_sweep_on_processes_and_dask(tmp_path):
    import distributed  # a dependency of the project (dask[distributed])

    from fem.settings import load_scene
    from lumped.scene import with_overrides
    from lumped.solver import ENDED_BY, solve

    spec_path = write_spec(tmp_path / "spec.toml", [0.2, 0.5, 1.5], periods_us=[29])
    spec = load_spec(spec_path)
    with Store(tmp_path / "p.sqlite") as st:
        report = runner.run_sweep(spec, st, "lumped", workers=2, progress=False)
        rows = st.rows("lumped")
    assert report.ran == 3 and report.failed == 0
    by_amp = {r["inputs"]["axes"]["pulse.amplitude"]: r["results"] for r in rows}
    # the stored results are the lumped CLI's dict of that very scene
    scene = with_overrides(load_scene(ROOT / "scenes" / "default.toml"),
                           {"pulse.amplitude": 0.5e9, "pulse.period": 29e-6})
    assert by_amp[0.5e9] == pytest.approx(solve(scene).summary())
    assert by_amp[0.2e9]["rho_end"] < by_amp[0.5e9]["rho_end"] < by_amp[1.5e9]["rho_end"]
    assert all(r["ended_by"] in ENDED_BY for r in by_amp.values())
    assert by_amp[1.5e9]["reached_zero"]  # above p_m0(29 us) ~ 1.11 GPa
    assert rows[0]["scene_hash"] == next(c for c in spec.cases() if c.key == rows[0]["case_key"]).scene.hash()
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, protocol="tcp",
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        with Store(tmp_path / "d.sqlite") as st:
            runner.run_sweep(spec, st, "lumped", scheduler=cluster.scheduler_address, progress=False)
            assert _comparable(st.rows("lumped")) == _comparable(rows)


def test_registry_keeps_the_real_models_and_takes_test_models():
    assert registry.MODELS["lumped"] == "comparisons.sweeps.registry:lumped_model"
    assert registry.MODELS["fem"] == "comparisons.sweeps.registry:fem_model"
    registry.register("fake-for-test", FAKE)
    try:
        assert registry.resolve("fake-for-test") == FAKE
        assert registry.check_available("fake-for-test") == FAKE
    finally:
        del registry.MODELS["fake-for-test"]
    with pytest.raises(registry.ModelError, match="unknown model 'lumpd'"):
        registry.resolve("lumpd")
    with pytest.raises(registry.ModelError, match="cannot load model 'no_such_module:f'"):
        registry.check_available("no_such_module:f")


def test_dask_worker_killed_mid_case_is_rescheduled(tmp_path, monkeypatch):
    import distributed  # a dependency of the project (dask[distributed])
    spec_path = write_spec(tmp_path / "spec.toml", [0.1, 0.2, 0.3], periods_us=[20])
    marker = tmp_path / "died"
    monkeypatch.setenv("SWEEP_FAKE_DIE", f"{0.2e9!r}:{marker}")  # inherited by the worker processes
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        with Store(tmp_path / "d.sqlite") as st:
            report = runner.run_sweep(load_spec(spec_path), st, FAKE, scheduler=cluster.scheduler_address,
                                      progress=False)
    assert marker.exists()  # the worker process really died
    assert report.failed == 0
    assert_complete_once(tmp_path / "d.sqlite", spec_path)


def test_real_fem_sweep(tmp_path):
    registry.check_available("fem")
    spec_path = write_spec(tmp_path / "spec.toml", [0.3, 0.8], periods_us=[29], extra="")
    text = spec_path.read_text().replace("[axes]", "[scene.fem]\nelements_powder = 20\nelements_shell = 3\n"
                                         "[scene.pulse]\ncycles = 1\n[axes]")
    spec_path.write_text(text)
    res = cli("sweep", spec_path, "--store", tmp_path / "s.sqlite", "--model", "fem", "--workers", "2",
              "--no-progress")
    assert res.returncode == 0, res.stderr
    with Store(tmp_path / "s.sqlite") as st:
        rows = st.rows("fem")
    assert len(rows) == 2 and all(r["status"] == "ok" for r in rows)
    for r in rows:
        assert {"rho_end", "theta_min", "theta_max", "theta_std", "t_end", "ended_by", "energy_residual",
                "max_tension", "steps", "runtime_s"} <= set(r["results"])
        assert r["inputs"]["scene"]["fem"]["elements_powder"] == 20
    lo, hi = sorted(rows, key=lambda r: r["inputs"]["axes"]["pulse.amplitude"])
    assert lo["results"]["rho_end"] < hi["results"]["rho_end"]


def test_repeated_axis_values_are_refused_alike_by_dry_run_and_run(tmp_path):
    spec_path = write_spec(tmp_path / "spec.toml", [0.1, 0.1, 0.2], periods_us=[20])
    store = tmp_path / "s.sqlite"
    results = [cli("sweep", spec_path, "--store", store, "--model", FAKE, *extra)
               for extra in (["--dry-run"], [])]
    for res in results:
        assert res.returncode == 2
        assert "axis 'pulse.amplitude' gives the value 100000000.0 twice (positions 1 and 2)" in res.stderr
    assert results[0].stderr == results[1].stderr
    assert not store.exists()


def _broken_worker(target, raws):
    raise ImportError("no module named 'comparisons' on this worker")  # as on a misconfigured cluster


def test_cluster_errors_stop_the_sweep_without_recording_failures(tmp_path, monkeypatch):
    import distributed  # a dependency of the project (dask[distributed])
    spec_path = write_spec(tmp_path / "spec.toml", [0.1, 0.2], periods_us=[20])
    monkeypatch.setattr(backends.registry, "run_chunk", _broken_worker)  # fails outside the model call
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp",
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        with Store(tmp_path / "d.sqlite") as st:
            with pytest.raises(runner.SweepAborted, match="the cluster could not run case .*ImportError"):
                runner.run_sweep(load_spec(spec_path), st, FAKE, scheduler=cluster.scheduler_address,
                                 progress=False)
            assert st.rows() == []  # not case failures: a re-run on a working cluster runs them
