"""What every comparison script writes into ``--out DIR``: the provenance, the CSV, ``report.md``.

- :func:`provenance`, :func:`write_csv`, :func:`read_csv`: the project's one result-CSV form
  (:mod:`base.provenance`: the provenance as the first line, ``# provenance: {json}``);
- :class:`Report`: ``report.md`` built from sections, tables and figures;
- :func:`out_dir`: the output directory, created and marked as the study's, or :class:`OutputError` (a
  bad ``--out``: :func:`base.outputs.result_dir`'s rules).

Human units (mm, us, GPa, g/cm^3) are for the report and plots only; the CSV is SI.
"""
import math
from pathlib import Path

from base import outputs
from base.errors import InputError
from base.provenance import provenance, read_csv, write_csv

__all__ = ["OutputError", "Report", "check_out_dir", "fmt", "md_table", "out_dir", "provenance", "read_csv",
           "write_csv"]


class OutputError(InputError):
    """The output directory cannot be used."""


def out_dir(path, command="comparisons", name="--out"):
    """The study ``command``'s output directory ``path`` (created, or reused if it holds a result of
    the same study; :func:`base.outputs.result_dir`); returns a Path."""
    try:
        return outputs.result_dir(path, command, name)
    except InputError as err:
        raise OutputError(str(err)) from None


def check_out_dir(path, command="comparisons", name="--out"):
    """Check, creating nothing, that :func:`out_dir` would accept ``path`` (a study with several
    outputs checks them all first: :func:`base.outputs.check_result_dir`)."""
    try:
        return outputs.check_result_dir(path, command, name)
    except InputError as err:
        raise OutputError(str(err)) from None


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
        outputs.write_text(path, self.text())
        return path
