"""What produced a result file, and the one CSV form every result table is written in (the lumped
model's figures and design chart, :mod:`lumped.figures`, :mod:`lumped.design_chart`, and the
comparison studies' tables, :mod:`comparisons.report`).

- :func:`provenance`: what was run (scene or spec), the package versions, the commit, the date;
- :func:`write_csv`: one row per case, SI, the provenance as the first line (``# provenance: {json}``;
  ``pandas.read_csv(path, comment="#")`` and :func:`read_csv` skip it); floats written with ``repr``
  (read back to the same float), booleans ``true``/``false``, lists and tables as JSON, missing
  values empty (:func:`cell`).
"""
import csv
import json
import subprocess
from pathlib import Path

from .outputs import staged
from .strict_json import dumps
from .versions import utc_now, versions

#: The start of a result CSV's first line.
PREFIX = "# provenance: "


def git_commit():
    """The checkout's commit (12 hex digits, ``+dirty`` with uncommitted changes), or ``None``."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(["git", "-C", str(here), "rev-parse", "--short=12", "HEAD"], capture_output=True,
                             text=True, timeout=5)
        dirty = subprocess.run(["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    if out.returncode != 0:
        return None
    return out.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")


def provenance(what, source, **extra):
    """``{"what", "source", "versions", "commit", "date", **extra}`` (``source``: the scene or
    spec as run, e.g. its file and its resolved data)."""
    return {"what": what, "source": source, "versions": versions(), "commit": git_commit(),
            "date": utc_now(), **extra}


def cell(v):
    """One CSV cell: empty for ``None``, ``true``/``false``, floats by ``repr``, else JSON."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(float(v))  # numpy's float64 too: the shortest repr that reads back to it
    if isinstance(v, (int, str)):
        return str(int(v)) if isinstance(v, int) else v
    if hasattr(v, "item"):  # numpy scalar
        return cell(v.item())
    return json.dumps(v)


def write_csv(path, rows, prov, columns=None):
    """Write ``rows`` (dicts, SI) as CSV with the provenance as the first line; returns the path.
    ``columns``: their order (default: the keys in order of first appearance). The file is written
    whole or not at all (:func:`base.outputs.staged`: a full disk leaves the older file, if any)."""
    if columns is None:
        columns = list(dict.fromkeys(k for r in rows for k in r))
    path = Path(path)
    with staged(path) as tmp, open(tmp, "w", newline="") as f:
        f.write(PREFIX + dumps(prov, sort_keys=True, default=str, nulls="all") + "\n")
        w = csv.writer(f)
        w.writerow(columns)
        for r in rows:
            w.writerow([cell(r.get(k)) for k in columns])
    return path


def read_csv(path):
    """(provenance dict, rows as dicts of strings) of a file written by :func:`write_csv`."""
    with open(path, newline="") as f:
        first = f.readline()
        if not first.startswith(PREFIX):
            raise ValueError(f"'{path}' has no provenance line")
        prov = json.loads(first[len(PREFIX):])
        rows = list(csv.DictReader(f))
    return prov, rows
