"""The shipped validity data damaged in every way a file can be (truncated, emptied, binary, a BOM, a
column renamed, values edited, NaN, one powder, a criterion invalid or empty, its envelopes or
metric edited): the lumped answer is still given, with ``in_domain`` false and the reason naming the
file, never a traceback and never a silently wrong validity. Each damage is tried twice: with the
checksums recorded with the data (the checksum catches it) and with checksums recomputed over the
damaged data (the schema and range checks of lumped.atlas_data catch it)."""
import csv
import io
import json
import shutil

import pytest

import lumped.validity as validity_mod
from helpers import ROOT
from lumped import atlas_data
from lumped.atlas_data import AtlasDamaged

DATA = ROOT / "lumped" / "data"


def _csv(d, edit):
    path = d / "atlas.csv"
    path.write_bytes(edit(path.read_bytes()))


def _lines(edit):
    def apply(raw):
        lines = raw.decode().split("\n")
        return "\n".join(edit(lines)).encode()
    return apply


def _column(name, f, rows=None):
    """Apply ``f`` to the values of the column ``name`` (of the first ``rows`` rows, default all)."""
    def edit(raw):
        first, _, body = raw.decode().partition("\n")
        table = list(csv.reader(io.StringIO(body)))
        j = table[0].index(name)
        for row in table[1:][:rows]:
            row[j] = f(row[j])
        out = io.StringIO()
        csv.writer(out, lineterminator="\n").writerows(table)
        return (first + "\n" + out.getvalue()).encode()
    return edit


def _crit(d, text):
    (d / "criterion.json").write_text(text)


def _envelope(d, **edit):
    """The criterion with the uniformity envelope's entries edited."""
    crit = json.loads((d / "criterion.json").read_text())
    crit["envelopes"]["uniformity"].update(edit)
    return json.dumps(crit)


def _metric(d, **edit):
    """The criterion with the interpolation's metric weights edited."""
    crit = json.loads((d / "criterion.json").read_text())
    crit["metric"]["weights"].update(edit)
    return json.dumps(crit)


def _scale(x, k):
    try:
        return repr(float(x) * k)
    except ValueError:
        return x


DAMAGE = {
    "truncated": lambda d: _csv(d, lambda b: b[: len(b) // 3]),
    "empty": lambda d: _csv(d, lambda b: b""),
    "provenance only": lambda d: _csv(d, lambda b: b.split(b"\n")[0] + b"\n"),
    "header only": lambda d: _csv(d, lambda b: b"\n".join(b.split(b"\n")[:2]) + b"\n"),
    "cut at a row": lambda d: _csv(d, lambda b: b"\n".join(b.split(b"\n")[:1500]) + b"\n"),
    "cut within a row": lambda d: _csv(d, lambda b: b[: b.index(b"\n", len(b) // 2) - 20]),
    "binary": lambda d: _csv(d, lambda b: bytes(range(256)) * 40),
    "a BOM": lambda d: _csv(d, lambda b: b"\xef\xbb\xbf" + b),
    "a renamed column": lambda d: _csv(d, lambda b: b.replace(b",rel_diff_elastic,", b",rel_diff_elast,", 1)),
    "all NaN": lambda d: _csv(d, _column("rel_diff_uniformity", lambda x: "nan")),
    "negative periods": lambda d: _csv(d, _column("T", lambda x: "-" + x)),
    "a cause x100": lambda d: _csv(d, _column("rel_diff_elastic", lambda x: _scale(x, 100.0))),
    "a value 1e300": lambda d: _csv(d, _column("rel_diff_uniformity", lambda x: "1e300", rows=1)),
    "a period 1e300": lambda d: _csv(d, _column("T", lambda x: "1e300", rows=1)),
    "a decrement 2": lambda d: _csv(d, _column("decrement", lambda x: "2.0", rows=1)),
    "a decrement 0": lambda d: _csv(d, _column("decrement", lambda x: "0", rows=1)),
    "a decrement NaN": lambda d: _csv(d, _column("decrement", lambda x: "nan", rows=1)),
    "one powder only": lambda d: _csv(d, _lines(lambda ls: [x for x in ls if not x.startswith("alpha-AM,")])),
    "criterion invalid": lambda d: _crit(d, "{not json"),
    "criterion {}": lambda d: _crit(d, "{}"),
    "criterion p_m0_star 0": lambda d: _crit(d, json.dumps({**json.loads((d / "criterion.json").read_text()),
                                                            "p_m0_star": {"AM": 0.0, "alpha-AM": 2e9}})),
    "criterion envelope, an unknown group": lambda d: _crit(d, _envelope(
        d, groups=["period", "period_elastic", "amplitude"])),
    "criterion envelope direction 0": lambda d: _crit(d, _envelope(d, directions=[1.0, 0.0, -1.0])),
    "criterion metric, a negative weight": lambda d: _crit(d, _metric(d, amplitude=-0.35)),
    "criterion metric, an unknown group": lambda d: _crit(d, _metric(d, period=2.0)),
    "criterion metric, a weight NaN": lambda d: _crit(d, _metric(d, thickness=float("nan"))),
    "criterion empty": lambda d: _crit(d, ""),
    "criterion missing": lambda d: (d / "criterion.json").unlink(),
}


@pytest.fixture()
def data(tmp_path):
    d = tmp_path / "data"
    shutil.copytree(DATA, d)
    return d


def test_the_shipped_data_pass_their_own_checks():
    got = atlas_data.read(DATA)
    assert {r["powder"] for r in got.rows} == {"AM", "alpha-AM"} and len(got.rows) > 100
    assert atlas_data.sha256(DATA / "atlas.csv") == json.loads((DATA / "checksums.json").read_text())[
        "sha256"]["atlas.csv"]


@pytest.mark.parametrize("recompute", [False, True], ids=["checksum", "schema"])
@pytest.mark.parametrize("damage", sorted(DAMAGE))
def test_damaged_data_are_refused_naming_the_file(damage, recompute, data):
    DAMAGE[damage](data)
    if recompute and (data / "criterion.json").exists():
        atlas_data.write_checksums(data)  # the damage consistent with its checksums
    with pytest.raises(AtlasDamaged) as err:
        atlas_data.read(data)
    assert any(f in str(err.value) for f in ("atlas.csv", "criterion.json", "checksums.json"))


def test_missing_or_damaged_checksums_are_refused(data):
    (data / "checksums.json").write_text("[]")
    with pytest.raises(AtlasDamaged, match="checksums.json"):
        atlas_data.read(data)
    (data / "checksums.json").unlink()
    with pytest.raises(AtlasDamaged, match="checksums.json' is missing"):
        atlas_data.read(data)


@pytest.mark.parametrize("damage", ["a cause x100", "truncated", "criterion {}"])
def test_lumped_run_still_answers_with_in_domain_false_and_the_reason(damage, data, monkeypatch, capsys):
    """`lumped run --json` on damaged data: exit 0, the lumped answer (the density does not depend
    on the atlas) and a validity outside the domain whose basis names the damage."""
    from lumped.cli import main

    DAMAGE[damage](data)
    monkeypatch.setattr(validity_mod, "DATA", data)
    assert main(["run", str(ROOT / "scenes" / "default.toml"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["rho_end"] == pytest.approx(2908.2, abs=0.1)
    v = out["validity"]
    assert v["in_domain"] is False and v["expected_rel_error"] is None and "damaged" in v["basis"]
    assert str(data) in v["basis"]
