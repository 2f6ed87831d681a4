"""What every comparison script writes into ``--out DIR``: the provenance, the CSV, ``report.md``.

- :func:`provenance`: what was run (scene or spec), the package versions, the commit, the date;
- :func:`write_csv`: one row per case, SI, the provenance as the first line (``# provenance: {json}``;
  ``pandas.read_csv(path, comment="#")`` and :func:`read_csv` skip it);
- :class:`Report`: ``report.md`` built from sections, tables and figures;
- :func:`out_dir`: the output directory, created and marked as the study's, or :class:`OutputError` (a
  bad ``--out``: :func:`lumped.outputs.result_dir`'s rules).

Human units (mm, us, GPa, g/cm^3) are for the report and plots only; the CSV is SI.
"""
import csv
import json
import math
import subprocess
from pathlib import Path

from lumped import outputs
from lumped.cliutil import InputError, dumps
from lumped.provenance import utc_now, versions


class OutputError(InputError):
    """The output directory cannot be used."""


def out_dir(path, command="comparisons"):
    """The study ``command``'s output directory ``path`` (created, or reused if it holds a result of
    the same study; :func:`lumped.outputs.result_dir`); returns a Path."""
    try:
        return outputs.result_dir(path, command)
    except InputError as err:
        raise OutputError(str(err)) from None


def _git_commit():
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
    return {"what": what, "source": source, "versions": versions(), "commit": _git_commit(),
            "date": utc_now(), **extra}


def _cell(v):
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (int, str)):
        return str(v)
    if hasattr(v, "item"):  # numpy scalar
        return _cell(v.item())
    return json.dumps(v)


def write_csv(path, rows, prov, columns=None):
    """Write ``rows`` (dicts, SI) as CSV with the provenance as the first line; returns the path.
    ``columns``: their order (default: the keys in order of first appearance)."""
    if columns is None:
        columns = []
        for r in rows:
            columns += [k for k in r if k not in columns]
    path = Path(path)
    with open(path, "w", newline="") as f:
        f.write("# provenance: " + dumps(prov, sort_keys=True, default=str, nulls="all") + "\n")
        w = csv.writer(f)
        w.writerow(columns)
        for r in rows:
            w.writerow([_cell(r.get(k)) for k in columns])
    return path


def read_csv(path):
    """(provenance dict, rows as dicts of strings) of a file written by :func:`write_csv`."""
    with open(path, newline="") as f:
        first = f.readline()
        if not first.startswith("# provenance: "):
            raise ValueError(f"'{path}' has no provenance line")
        prov = json.loads(first[len("# provenance: "):])
        rows = list(csv.DictReader(f))
    return prov, rows


def fmt(v, digits=4):
    """A number for a report table (``-`` for missing or nan)."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if v == 0.0:
            return "0"
        if abs(v) >= 1e5 or abs(v) < 1e-3:
            return f"{v:.{digits - 1}e}"
        return f"{v:.{digits}g}"
    return str(v)


def md_table(header, rows):
    """A markdown table: ``header`` a list of column titles, ``rows`` lists of cells (formatted)."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        lines.append("| " + " | ".join(c if isinstance(c, str) else fmt(c) for c in r) + " |")
    return "\n".join(lines)


class Report:
    """``report.md``: a title, the provenance in short, then paragraphs, tables and figures."""

    def __init__(self, title, prov):
        self.parts = [f"# {title}", ""]
        v = prov.get("versions", {})
        vs = ", ".join(f"{k} {val}" for k, val in v.items() if val)
        src = prov.get("source")
        src_text = src.get("file") if isinstance(src, dict) and src.get("file") else (
            src if isinstance(src, str) else "see the CSV header")
        self.parts += [f"Run {prov.get('date')} (commit {prov.get('commit')}); source: {src_text}; {vs}.", ""]

    def heading(self, text, level=2):
        self.parts += ["#" * level + " " + text, ""]

    def para(self, text):
        self.parts += [text, ""]

    def table(self, header, rows):
        self.parts += [md_table(header, rows), ""]

    def figure(self, name, caption):
        self.parts += [f"![{caption}]({name})", "", f"*{caption}*", ""]

    def text(self):
        return "\n".join(self.parts).rstrip() + "\n"

    def write(self, directory):
        path = Path(directory) / "report.md"
        path.write_text(self.text())
        return path
