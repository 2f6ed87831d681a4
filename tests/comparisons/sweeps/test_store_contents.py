"""A store whose pages are sound but whose contents are damaged (edited by hand or by another
program): a row whose results or inputs are not what the store writes is skipped with one warning
naming the store and the case, by every command that reads stores (sweep-export, sweep-plot); a
table that lacks a column is refused with one line (exit 2). Never a traceback, never exit 1."""
import sqlite3

import pytest

from comparisons.cli import main
from comparisons.sweeps import runner
from comparisons.sweeps.spec import load_spec
from comparisons.sweeps.store import Store
from sweep_fake import FAKE, write_spec

DAMAGE = {  # (SQL, what the warning says)
    "results not JSON": ("UPDATE cases SET results = '{not json' WHERE id = 1", "results are not JSON"),
    "results a list": ("UPDATE cases SET results = '[1, 2]' WHERE id = 1", "results are not a table"),
    "inputs null": ("UPDATE cases SET inputs = 'null' WHERE id = 1", "inputs are not a table"),
    "inputs not JSON": ("UPDATE cases SET inputs = 'x' WHERE id = 1", "inputs are not JSON"),
    "axes a string": ("UPDATE cases SET inputs = '{\"axes\": \"a\", \"scene\": {}}' WHERE id = 1",
                      "inputs are not a table"),
}


@pytest.fixture(scope="module")
def good_store(tmp_path_factory):
    d = tmp_path_factory.mktemp("store")
    spec = load_spec(write_spec(d / "spec.toml", [0.4, 0.5]))
    with Store(d / "s.sqlite") as st:
        runner.run_sweep(spec, st, FAKE, workers=1, progress=False)
    return d / "s.sqlite"


def cli(capsys, *args):
    """``python -m comparisons ARGS`` in this process: (exit code, stderr)."""
    code = main([str(a) for a in args])
    return code, capsys.readouterr().err


def _damaged(good_store, tmp_path, sql):
    path = tmp_path / "s.sqlite"
    path.write_bytes(good_store.read_bytes())
    db = sqlite3.connect(path)
    db.execute(sql)
    db.commit()
    db.close()
    return path


@pytest.mark.parametrize("damage", sorted(DAMAGE))
def test_damaged_rows_are_skipped_with_one_warning_naming_store_and_case(damage, good_store, tmp_path,
                                                                          capsys):
    sql, words = DAMAGE[damage]
    store = _damaged(good_store, tmp_path, sql)
    for args in (("sweep-export", store, "--csv", tmp_path / "out.csv"),
                 ("sweep-plot", store, "--x", "pulse.amplitude", "--color", "pulse.period", "--z", "rho_end",
                  "--out", tmp_path / "out.png")):
        code, err = cli(capsys, *args)
        assert code == 0, err
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("warning: store ") and str(store) in lines[0]
        assert "case 1" in lines[0] and words in lines[0], lines[0]
    rows = (tmp_path / "out.csv").read_text().strip().splitlines()
    assert len(rows) == 1 + 3  # the header and the 3 sound cases of 4


@pytest.mark.parametrize("column", ["results", "inputs", "error", "model_version"])
def test_a_dropped_column_is_refused_with_one_line(column, good_store, tmp_path, capsys):
    store = _damaged(good_store, tmp_path, f"ALTER TABLE cases DROP COLUMN {column}")
    spec = write_spec(tmp_path / "spec.toml", [0.4])
    for args in (("sweep-export", store, "--csv", tmp_path / "out.csv"),
                 ("sweep-plot", store, "--x", "pulse.amplitude", "--z", "rho_end",
                  "--out", tmp_path / "o.png"),
                 ("sweep", spec, "--store", store, "--model", FAKE)):
        code, err = cli(capsys, *args)
        assert code == 2 and err.count("\n") == 1, err
        assert err.startswith(f"error: store '{store}' is damaged") and column in err
    assert not (tmp_path / "out.csv").exists() and not (tmp_path / "o.png").exists()


@pytest.mark.parametrize("where", ["BEGIN IMMEDIATE", "COMMIT"])
def test_a_signal_at_a_transaction_edge_leaves_none_open(where, tmp_path):
    """A Ctrl-C or SIGTERM raised as the transaction's BEGIN or COMMIT runs (a sweep interrupted
    there went on to 'cannot start a transaction within a transaction', exit 1): rolled back, the
    store takes the next transaction and keeps nothing of the interrupted one."""
    with Store(tmp_path / "s.sqlite") as st:
        real = st.db

        class Interrupted:  # the statement runs, then the signal's KeyboardInterrupt is raised
            def __getattr__(self, name):
                return getattr(real, name)

            def execute(self, sql, *args):
                out = real.execute(sql, *args)
                if sql == where:
                    raise KeyboardInterrupt
                return out

        st.db = Interrupted()
        with pytest.raises(KeyboardInterrupt), st.transaction() as db:
            db.execute("CREATE TABLE probe (x)")
        st.db = real
        assert not real.in_transaction
        with st.transaction() as db:  # the next one runs
            db.execute("CREATE TABLE after (x)")
        names = {r[0] for r in real.execute("SELECT name FROM sqlite_master")}
        assert "after" in names and ("probe" not in names or where == "COMMIT")
