"""Measured pulses: a pressure or coil-current trace, inline in a scene or from a CSV file, read and
validated once (:func:`read_trace`) into a :class:`Trace` (SI units). docs/scenes.md documents the
format; :mod:`lumped.sections` turns a trace into the scene's pulse and :mod:`lumped.pulse` its
compiled bundle.

A file is comma-separated text: lines starting with ``#`` and blank lines are skipped, the first
other line is the header, two columns each with its unit in brackets (``t [us], p [MPa]``, or
``t [us], I [kA]`` for a current; the units of :mod:`base.units`), then one point a line. The
times must increase; a pressure must be ``>= 0``; NaN and inf are refused; at least 2 and at most
:data:`MAX_POINTS` points. Every refusal is a :class:`lumped.keys.SceneError` naming the key or the
file with its row (the line number in the file) and column.
"""
import hashlib
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from base.units import UNITS, factor

from .keys import SceneError, key_numbers

#: Most points a trace may have: a 1 ns sampled trace of 1 ms, ten times the longest pulse train
#: a press makes (a capacitor discharge decays within ~100 us); 16 MB of arrays. Beyond it the
#: trace is refused (resample it); a file is refused from its size or its line count before it is
#: parsed.
MAX_POINTS = 1_000_000
#: Largest trace file read (bytes): MAX_POINTS lines of up to ~100 characters.
MAX_FILE_BYTES = 100 * MAX_POINTS

#: The quantity of each trace's second column.
DIMENSION = {"table": "pressure", "current": "current"}
#: The scene key of an inline trace's values.
VALUE_KEY = {"table": "pressure", "current": "current"}

_HEADER = re.compile(r"\s*([^\[\]]*?)\s*\[\s*([^\[\]]*?)\s*\]\s*")


@dataclass(frozen=True, eq=False)
class Trace:
    """A validated trace (SI): ``kind`` (``"table"``: ``values`` are pressures, Pa; ``"current"``:
    currents, A), ``time`` (s, as given, increasing) and ``values``; ``file`` (absolute path) and
    ``sha256`` (of its bytes) when read from a file, else None. Two traces are equal when their
    points are (:attr:`digest`)."""

    kind: str
    time: np.ndarray
    values: np.ndarray
    file: str | None = None
    sha256: str | None = None

    @property
    def digest(self) -> str:
        """SHA-256 of the points (the trace's identity)."""
        d = self.__dict__.get("_digest")
        if d is None:
            h = hashlib.sha256(self.kind.encode())
            h.update(np.ascontiguousarray(self.time).tobytes())
            h.update(np.ascontiguousarray(self.values).tobytes())
            d = h.hexdigest()
            object.__setattr__(self, "_digest", d)
        return d

    def __eq__(self, other):
        return isinstance(other, Trace) and self.digest == other.digest

    def __hash__(self):
        return hash(self.digest)

    def __repr__(self):
        where = f"file {self.file!r}" if self.file else "inline"
        return f"Trace({self.kind!r}, {self.time.size} points, {where})"

    @property
    def t(self) -> np.ndarray:
        """The times from the first point (s): the run starts at the trace's first point."""
        return self.time - self.time[0]

    @property
    def fraction(self) -> np.ndarray:
        """The values over their largest magnitude (:data:`lumped.pulse.Load`'s ``f``)."""
        return self.values / np.max(np.abs(self.values))

    @property
    def pressure_fraction(self) -> np.ndarray:
        """The pressure at the points over its peak (a current's squared)."""
        y = self.fraction
        return y * y if self.kind == "current" else y

    def to_dict(self) -> dict:
        """The trace's scene keys (SI): the file and its digest, or the inline points."""
        if self.file is not None:
            return {"file": self.file, "sha256": self.sha256}
        return {"time": self.time.tolist(), VALUE_KEY[self.kind]: self.values.tolist()}


def check_points(time, values, kind, where, row=None):
    """Refuse (:class:`SceneError`) a trace that is not finite, has fewer than 2 or more than
    :data:`MAX_POINTS` points, times that do not increase, or (a table) a negative pressure.
    ``where`` names it (``"scene key 'pulse.time'"``, ``"file 'trace.csv'"``); ``row(i)`` the
    ``i``-th point's row (default ``"point i+1"``)."""
    row = row or (lambda i: f"point {i + 1}")
    n = time.size
    if n < 2:
        raise SceneError(f"{where}: a trace needs at least 2 points (got {n})")
    if n > MAX_POINTS:
        raise SceneError(f"{where}: {n} points, more than the {MAX_POINTS:,} a trace may have (1 ms at "
                         f"1 ns); resample it")
    for name, a in (("time", time), (DIMENSION[kind], values)):
        bad = np.nonzero(~np.isfinite(a))[0]
        if bad.size:
            raise SceneError(f"{where}: {row(int(bad[0]))}: the {name} is {a[bad[0]]!r} (must be finite)")
    back = np.nonzero(np.diff(time) <= 0.0)[0]
    if back.size:
        i = int(back[0]) + 1
        raise SceneError(f"{where}: {row(i)}: the times must increase (t = {time[i]!r} s after "
                         f"{time[i - 1]!r} s)")
    if kind == "table":
        neg = np.nonzero(values < 0.0)[0]
        if neg.size:
            raise SceneError(f"{where}: {row(int(neg[0]))}: negative pressure {values[neg[0]]!r} Pa "
                             "(a magnetic pressure is >= 0)")
    if not np.any(values != 0.0):
        raise SceneError(f"{where}: the {DIMENSION[kind]} is 0 at every point (no pulse)")


def inline_trace(d, kind):
    """The trace of the inline keys ``pulse.time`` and ``pulse.pressure`` / ``pulse.current``
    (lists of numbers, SI)."""
    arrays = []
    for key in ("time", VALUE_KEY[kind]):  # each number read by the one reader (naming its element)
        arrays.append(np.array(key_numbers(d, "pulse", key), dtype=float))
    time, values = arrays
    if time.size != values.size:
        raise SceneError(f"scene keys 'pulse.time' and 'pulse.{VALUE_KEY[kind]}' must have as many "
                         f"points ({time.size} and {values.size})")
    check_points(time, values, kind, f"scene keys 'pulse.time', 'pulse.{VALUE_KEY[kind]}'")
    return Trace(kind, time, values)


def _header(line, kind, where):
    cols = line.split(",")
    if len(cols) != 2:
        raise SceneError(f"{where}: the header {line.strip()!r} must name two columns, time and "
                         f"{DIMENSION[kind]}, each with its unit in brackets (e.g. "
                         f"{'t [us], p [MPa]' if kind == 'table' else 't [us], I [kA]'})")
    scale = []
    for j, (col, dim) in enumerate(zip(cols, ("time", DIMENSION[kind]), strict=True)):
        m = _HEADER.fullmatch(col)
        if not m or not m.group(2):
            example = {"time": "t [us]", "pressure": "p [MPa]", "current": "I [kA]"}[dim]
            raise SceneError(f"{where}: column {j + 1} of the header ({col.strip()!r}) has no unit in "
                             f"brackets: give one of {', '.join(UNITS[dim])} (e.g. {example})")
        try:
            scale.append(factor(m.group(2), dim))
        except ValueError as err:
            raise SceneError(f"{where}: column {j + 1} of the header ({col.strip()!r}): {err}") from None
    return scale


def read_trace(path, kind, base=None):
    """The trace of the CSV file ``path`` (relative to the directory ``base``, default the current
    one) of a ``kind`` (``"table"`` or ``"current"``), see the module."""
    p = Path(path)
    if not p.is_absolute() and base is not None:
        p = Path(base) / p
    where = f"scene key 'pulse.file': file '{path}'"
    try:
        size = p.stat().st_size
        if size > MAX_FILE_BYTES:
            raise SceneError(f"{where}: {size / 1e6:.4g} MB, more than the {MAX_FILE_BYTES / 1e6:g} MB a "
                             f"trace file may have (at most {MAX_POINTS:,} points); resample it")
        data = p.read_bytes()
    except OSError as err:
        raise SceneError(f"{where}: cannot read it ({err.strerror or err})") from None
    if b"\0" in data:
        raise SceneError(f"{where}: not a text file (it holds NUL bytes); give comma-separated text")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise SceneError(f"{where}: not a text file (not UTF-8); give comma-separated text") from None
    n_lines = data.count(b"\n")
    if n_lines > MAX_POINTS + 1000:  # refused before parsing (comments aside)
        raise SceneError(f"{where}: {n_lines:,} lines, more than the {MAX_POINTS:,} points a trace may "
                         "have (1 ms at 1 ns); resample it")
    lines = text.splitlines()
    rows = [i for i, line in enumerate(lines) if line.strip() and not line.lstrip().startswith("#")]
    if not rows:
        raise SceneError(f"{where}: the file is empty (it needs a header such as 't [us], p [MPa]' and "
                         "the points)")
    s_t, s_y = _header(lines[rows[0]], kind, where)
    body = rows[1:]
    if not body:
        raise SceneError(f"{where}: no points after the header (a trace needs at least 2)")
    if len(body) > MAX_POINTS:
        raise SceneError(f"{where}: {len(body):,} points, more than the {MAX_POINTS:,} a trace may have "
                         "(1 ms at 1 ns); resample it")
    try:
        a = np.loadtxt([lines[i] for i in body], delimiter=",", ndmin=2, dtype=float)
    except ValueError:
        a = None
    if a is None or a.shape[1] != 2:
        for i in body:
            cols = lines[i].split(",")
            if len(cols) != 2:
                raise SceneError(f"{where}: row {i + 1}: {len(cols)} columns (time and "
                                 f"{DIMENSION[kind]} expected): {lines[i].strip()!r}")
            for j, c in enumerate(cols):
                try:
                    float(c)
                except ValueError:
                    raise SceneError(f"{where}: row {i + 1}, column {j + 1}: {c.strip()!r} is not a "
                                     "number") from None
        raise SceneError(f"{where}: cannot read the points")  # pragma: no cover (loadtxt agrees)
    check_points(a[:, 0] * s_t, a[:, 1] * s_y, kind, where, row=lambda k: f"row {body[k] + 1}")
    return Trace(kind, a[:, 0] * s_t, a[:, 1] * s_y, str(p.resolve()), hashlib.sha256(data).hexdigest())
