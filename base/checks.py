"""Checking names and numbers of any input (scenes, sweep specs and stores, CLI options, the
Python API's arguments): the one "did you mean" hint and the one number reader.

:class:`Number` is one number option or key with its allowed range, defined once beside the option
(``lumped.solver.RTOL``, the scene keys of :mod:`lumped.sections`, ...) and called by every way of
giving it: the CLI's argument type (:meth:`Number.arg`), the scene and spec readers and the public
functions (:meth:`Number.read`). It refuses what is not a number (a string, a boolean, a list, a
TOML date or time), an integer too large for a double (a 400-digit integer), what is not finite
(NaN, infinity) and what lies outside the range, with a message naming the option and what is
allowed. :func:`number` is the same reader for a range given on the spot. The scene-key
validators built on them are :mod:`lumped.keys`.
"""
import argparse
import datetime
import difflib
import math
import numbers
from dataclasses import dataclass

from .errors import InputError


def did_you_mean(word, allowed):
    """``" (did you mean 'x'?)"`` for the entry of ``allowed`` closest to ``word`` ignoring case
    (``gpa`` -> ``GPa``, ``lumpd`` -> ``lumped``), else ``""``: the one hint of every name the
    project matches (scene keys and values, models, powders, units, options' names)."""
    allowed = [str(a) for a in allowed]
    folded = {}
    for a in sorted(allowed):
        folded.setdefault(a.lower(), a)
    word = str(word)
    if word.lower() in folded and folded[word.lower()] != word:
        return f" (did you mean '{folded[word.lower()]}'?)"
    hint = difflib.get_close_matches(word.lower(), sorted(folded), n=1)
    return f" (did you mean '{folded[hint[0]]}'?)" if hint and folded[hint[0]] != word else ""


def shown(value):
    """``value`` as a message shows it: a TOML date or time by its kind, a huge integer by its
    length, anything else by ``repr`` (at most 60 characters)."""
    if isinstance(value, datetime.datetime):
        return f"the date and time {value.isoformat()}"
    if isinstance(value, datetime.date):
        return f"the date {value.isoformat()}"
    if isinstance(value, datetime.time):
        return f"the time {value.isoformat()}"
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10 ** 30:
        return f"an integer of {len(str(abs(value)))} digits"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def is_number(value):
    """A real number of Python or numpy, not a boolean."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, type(None))) \
        and type(value).__name__ != "bool_"


@dataclass(frozen=True)
class Number:
    """One number option or key: ``name`` (as messages name it: ``"rtol"``, ``"scene key
    'pulse.period'"``), its range ``[lo, hi]`` (either end ``None``: none; ``lo_open`` /
    ``hi_open``: the end excluded), ``integer`` (a whole number, returned as ``int``), ``unit``
    (shown after the bounds), ``why`` (the reason of the range, appended to a refusal) and
    ``inf_ok`` (a limit, which ``inf`` lifts)."""

    name: str
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False
    unit: str = ""
    why: str = ""
    inf_ok: bool = False  # a limit: +inf (no limit) is allowed

    def allowed(self):
        """The range as a verb phrase: ``"be > 0"``, ``"lie in [1e-12, 0.01)"``, ``"be <= 1e+12
        Pa"``, ``"be a whole number >= 1"`` (``""``: any finite number)."""
        u = f" {self.unit}" if self.unit else ""
        whole = "a whole number " if self.integer else ""
        if self.lo is not None and self.hi is not None:
            return (f"{'be a whole number in' if self.integer else 'lie in'} {'(' if self.lo_open else '['}"
                    f"{self.lo:g}, {self.hi:g}{')' if self.hi_open else ']'}{u}")
        if self.lo is not None:
            return f"be {whole}{'>' if self.lo_open else '>='} {self.lo:g}{u}"
        if self.hi is not None:
            return f"be {whole}{'<' if self.hi_open else '<='} {self.hi:g}{u}"
        return "be a whole number" if self.integer else ""

    def _bound(self, low):
        """The bound that was crossed, as a verb phrase: ``"be > 0"``, ``"be at least 1000 Pa"``,
        ``"be at most 1e+12 Pa"``, ``"be a whole number >= 1"``."""
        u = f" {self.unit}" if self.unit else ""
        whole = "a whole number " if self.integer else ""
        if low:
            if self.lo == 0 or self.integer:
                return f"be {whole}{'>' if self.lo_open else '>='} {self.lo:g}{u}"
            return f"be {'more than' if self.lo_open else 'at least'} {self.lo:g}{u}"
        if self.integer:
            return f"be {whole}{'<' if self.hi_open else '<='} {self.hi:g}{u}"
        return f"be {'less than' if self.hi_open else 'at most'} {self.hi:g}{u}"

    def problem(self, value, shown_as=None):
        """``(what is wrong with value or None, the value as a float or int)``; ``shown_as``: how
        the message shows the value (default :func:`shown`)."""
        got = f"(got {shown(value) if shown_as is None else shown_as})"
        rng = self.allowed()
        also = f"; it must {rng}" if rng else ""
        if not is_number(value):
            return f"must be a number {got}{also}", None
        try:
            v = float(value)
        except OverflowError:
            return f"must be a number within double precision {got}{also}", None
        if not math.isfinite(v) and not (self.inf_ok and v == math.inf):
            return f"must be finite {got}{also}", None
        if self.integer and not v.is_integer():
            return f"must {rng} {got}", None
        low = self.lo is not None and (v <= self.lo if self.lo_open else v < self.lo)
        high = self.hi is not None and (v >= self.hi if self.hi_open else v > self.hi)
        if low or high:
            if self.lo is not None and self.hi is not None:  # the whole range too
                got = f"{got[:-1]}; allowed: {rng.split(' in ', 1)[1]})"
            return f"must {self._bound(low)} {got}" + (f": {self.why}" if self.why else ""), None
        return None, (int(value) if self.integer and math.isfinite(v) else v)

    def inside(self, v):
        """Is the float ``v`` finite and within the range? (The reader's fast path: a plain float
        that passes is read as itself, anything else goes through :meth:`problem`.)"""
        if v - v != 0.0:  # NaN or an infinity
            return False
        lo, hi = self.lo, self.hi
        if lo is not None and (v <= lo if self.lo_open else v < lo):
            return False
        return hi is None or (v < hi if self.hi_open else v <= hi)

    def read(self, value, name=None, error=InputError):
        """``value`` checked: a float (an int with ``integer``), or ``error`` naming ``name``
        (default :attr:`name`) and what is allowed."""
        if isinstance(value, float) and not self.integer and self.inside(value):
            return float(value)  # the common case, a float within the range: no message built
        what, v = self.problem(value)
        if what is not None:
            raise error(f"{name or self.name} {what}")
        return v

    __call__ = read

    def optional(self, value, name=None, error=InputError):
        """:meth:`read`, with ``None`` passed through (an option left at its default)."""
        return None if value is None else self.read(value, name, error)

    def arg(self, text):
        """The ``type=`` of the CLI's argument: the text as a number (whole or decimal, ``1e-6``),
        checked; argparse names the argument in the message."""
        try:
            value = int(text) if self.integer and str(text).strip().lstrip("+-").isdigit() else float(text)
        except (TypeError, ValueError):
            rng = self.allowed()
            raise argparse.ArgumentTypeError(f"must be a number (got {text!r})"
                                             + (f"; it must {rng}" if rng else "")) from None
        what, v = self.problem(value, shown_as=repr(text))
        if what is not None:
            raise argparse.ArgumentTypeError(what)
        return v

    def named(self, name):
        """The same range under another name (``--rtol`` of one command, ``rtol`` of a function)."""
        return Number(name, self.lo, self.hi, self.lo_open, self.hi_open, self.integer, self.unit, self.why,
                      self.inf_ok)


def number(value, name, *, positive=False, nonnegative=False, integer=False, lo=None, hi=None,
           lo_open=False, hi_open=False, unit="", why="", error=ValueError):
    """``value`` as a float (an int with ``integer``), or ``error`` raised with a message naming
    ``name`` (e.g. ``"scene key 'pulse.period'"``) and what is allowed: :class:`Number` with the
    range given here (``positive``: > 0, ``nonnegative``: >= 0, or ``lo``/``hi``)."""
    if positive and lo is None:
        lo, lo_open = 0.0, True
    elif nonnegative and lo is None:
        lo = 0.0
    return Number(name, lo, hi, lo_open, hi_open, integer, unit, why).read(value, error=error)
