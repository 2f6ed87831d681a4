"""The tables of a sweep store (:mod:`comparisons.sweeps.store`): ``runs`` (one per sweep run, with
its heartbeat), ``cases`` (one row per finished case) and ``claims`` (cases a live run is running),
and the migration of a version-1 store."""

SCHEMA_VERSION = 2

SCHEMA = """
CREATE TABLE IF NOT EXISTS runs (
    run_id      INTEGER PRIMARY KEY,
    started     TEXT NOT NULL,          -- UTC ISO time
    finished    TEXT,
    spec        TEXT,                   -- spec file path
    model       TEXT NOT NULL,
    backend     TEXT NOT NULL,          -- 'processes:N' or 'dask:ADDRESS'
    n_cases     INTEGER NOT NULL,
    outcome     TEXT,                   -- 'complete', 'interrupted', 'error: ...' (NULL: running or killed)
    model_version TEXT,
    host        TEXT,                   -- where the driving process runs
    pid         INTEGER,
    heartbeat   REAL                    -- time.time() of the driver's last sign of life
);
CREATE TABLE IF NOT EXISTS cases (
    id          INTEGER PRIMARY KEY,
    model       TEXT NOT NULL,          -- name given to --model
    case_key    TEXT NOT NULL,          -- canonical JSON of the case's axis values (SI)
    scene_hash  TEXT NOT NULL,          -- Scene.hash() of the resolved scene ('raw-...' if invalid)
    inputs      TEXT NOT NULL,          -- JSON {"axes": {...}, "scene": full resolved scene}
    results     TEXT,                   -- JSON of the model's results (SI), NULL if failed
    status      TEXT NOT NULL CHECK (status IN ('ok', 'failed')),
    error       TEXT,                   -- 'ExceptionType: message' if failed
    traceback   TEXT,
    runtime_s   REAL,                   -- wall time of the model call in its worker
    attempts    INTEGER NOT NULL DEFAULT 1,
    run_id      INTEGER REFERENCES runs(run_id),
    finished    TEXT NOT NULL,          -- UTC ISO time the row was written
    model_version TEXT,                 -- 'PACKAGE_VERSION+src.HASH' (NULL: written before versions were)
    UNIQUE (model, case_key, scene_hash)
);
CREATE TABLE IF NOT EXISTS claims (
    model       TEXT NOT NULL,
    case_key    TEXT NOT NULL,
    scene_hash  TEXT NOT NULL,
    run_id      INTEGER NOT NULL,
    PRIMARY KEY (model, case_key, scene_hash)
);
CREATE INDEX IF NOT EXISTS claims_run ON claims (run_id);
"""

MIGRATE_1_2 = """
ALTER TABLE runs ADD COLUMN model_version TEXT;
ALTER TABLE runs ADD COLUMN host TEXT;
ALTER TABLE runs ADD COLUMN pid INTEGER;
ALTER TABLE runs ADD COLUMN heartbeat REAL;
ALTER TABLE cases ADD COLUMN model_version TEXT;
"""
