"""What a verdict is, and how a claim's parts make one.

A claim is checked as a few parts, each a yes/no decided by numbers with their tolerances
(:mod:`comparisons.claims.measures`): a part holds only where its numbers decide it beyond the
errors. The claim's verdict: ``"holds"`` (every part holds), ``"fails"`` (none does),
``"holds_partly"`` (some do: :attr:`Verdict.holds_for` names where), ``"undecided"`` (no part
could be evaluated: the model has no values there).
"""
from dataclasses import dataclass, field

VERDICTS = ("holds", "holds_partly", "fails", "undecided")


@dataclass(frozen=True)
class Part:
    """One part of a claim: ``label`` (where or what, e.g. ``"r_m/R0 = 0.4"``), ``holds`` (True,
    False, or None when it could not be evaluated), ``why`` (the deciding numbers in words);
    ``at``: ``(name, value, unit)`` where the part is one point of a range (a period), so that the
    parts that hold are named as a range."""

    label: str
    holds: bool | None
    why: str = ""
    at: tuple | None = None


@dataclass(frozen=True)
class Verdict:
    """A claim's verdict for one model: ``verdict`` (one of :data:`VERDICTS`), ``holds_for`` (the
    parts that hold, for ``holds_partly``), ``evidence`` (flat ``{name: number or text}``: the
    numbers that decide it), ``parts`` (:class:`Part`), ``tolerance`` (what sets the tolerances)."""

    claim: str
    model: str
    verdict: str
    holds_for: str | None
    evidence: dict = field(default_factory=dict)
    parts: tuple = ()
    tolerance: str = ""

    def text(self):
        """One sentence: the verdict and each part's numbers."""
        head = {"holds": "holds", "fails": "fails", "undecided": "undecided",
                "holds_partly": f"holds partly ({self.holds_for})"}[self.verdict]
        body = "; ".join(f"{p.label}: {'yes' if p.holds else 'no' if p.holds is False else 'n/a'}"
                         + (f" ({p.why})" if p.why else "") for p in self.parts)
        return f"{head}: {body}." if body else f"{head}."


def decide(claim, model, parts, evidence, tolerance, joiner="; "):
    """The :class:`Verdict` of ``parts`` (see the module docstring)."""
    known = [p for p in parts if p.holds is not None]
    if not known:
        verdict, where = "undecided", None
    elif all(p.holds for p in known) and len(known) == len(parts):
        verdict, where = "holds", None
    elif any(p.holds for p in known):
        verdict, where = "holds_partly", _where([p for p in known if p.holds], len(parts), joiner)
    else:
        verdict, where = "fails", None
    return Verdict(claim, model, verdict, where, dict(evidence), tuple(parts), tolerance)


def _where(held, n, joiner):
    """The parts that hold, in words: a range of their ``at`` values with the count, or their labels."""
    if all(p.at is not None for p in held):
        name, _, unit = held[0].at
        return f"{name} = {ranges([p.at[1] for p in held])} {unit} ({len(held)} of {n})"
    return joiner.join(p.label for p in held)


def published_interval(value, unit):
    """The interval a published number stands for: ``value`` plus or minus half of ``unit``, the
    last digit it is given to (``~29 us``: 28.5 .. 29.5 us; ``0.2 R0``: 0.15 .. 0.25 R0)."""
    return value - unit / 2, value + unit / 2


def overlaps(x, u, interval):
    """Whether ``x +- u`` meets ``interval``."""
    lo, hi = interval
    return x + u >= lo and x - u <= hi


def ranges(values, fmt="{:.3g}"):
    """``values`` as text: ``"a"``, or ``"a .. b"`` (the smallest and largest)."""
    vs = sorted(values)
    if not vs:
        return "none"
    if len(vs) == 1:
        return fmt.format(vs[0])
    return fmt.format(vs[0]) + " .. " + fmt.format(vs[-1])
