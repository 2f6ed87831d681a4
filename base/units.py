"""Human units at the edges, SI inside: one table of units for every input and output that takes
them (sweep axes, CSV export, design targets), and the one parser of a quantity with a unit.

Units are matched ignoring case (``gpa``, ``Gpa`` and ``GPa`` are one unit; ``US`` is ``us``): no
two units of a dimension differ only in case (a test holds the table to that), so the match is
never ambiguous. Names (models, powders, scene keys and values) are matched exactly, with a
did-you-mean hint (:func:`base.checks.did_you_mean`)."""
import math
import re

from .checks import did_you_mean

#: SI factor of each unit, by dimension (the first unit of each is the SI one)
UNITS = {
    "length": {"m": 1.0, "mm": 1e-3, "um": 1e-6},
    "time": {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9},
    "pressure": {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9},
    "density": {"kg/m^3": 1.0, "g/cm^3": 1e3},
    "current": {"A": 1.0, "kA": 1e3},
}
#: other spellings
ALIASES = {"kg/m3": "kg/m^3", "g/cm3": "g/cm^3", "g/cc": "g/cm^3"}
#: the unit each dimension is shown in (the README's mm, us, GPa, g/cm^3)
HUMAN = {"length": "mm", "time": "us", "pressure": "GPa", "density": "g/cm^3", "current": "kA"}
#: scene keys that have a dimension
DIMENSION = {
    "geometry.rod_radius": "length", "geometry.powder_radius": "length", "geometry.shell_radius": "length",
    "pulse.amplitude": "pressure", "pulse.period": "time", "fem.t_max": "time", "fem.dt": "time",
    "powder.rho_max": "density", "powder.E_s": "pressure", "powder.hardening.tau0_max": "pressure",
}

_NUMBER = re.compile(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


def canonical(unit, dimension):
    """The unit of ``dimension``'s table that ``unit`` names (an alias, any case), or None."""
    table = UNITS[dimension]
    folded = {u.lower(): u for u in table} | {a.lower(): u for a, u in ALIASES.items() if u in table}
    return folded.get(str(unit).strip().lower())


def factor(unit, dimension):
    """SI factor of ``unit`` (a unit of ``dimension``, any case); ``ValueError`` naming the allowed
    ones."""
    table = UNITS[dimension]
    name = canonical(unit, dimension)
    if name is None:
        raise ValueError(f"unit must be one of {', '.join(table)} (a {dimension}; got {unit!r})"
                         + did_you_mean(unit, [*table, *(a for a, u in ALIASES.items() if u in table)]))
    return table[name]


def to_human(value, dimension):
    """SI ``value`` in the human unit of ``dimension``, to 15 significant digits (0.5, not
    0.5000000000000001)."""
    return float(f"{value / UNITS[dimension][HUMAN[dimension]]:.15g}")


def parse(text, dimension, what, error=ValueError):
    """A positive quantity as text: ``"3.2g/cm3"``, ``"3.2 g/cm^3"``, ``"29us"`` or a bare number
    in SI (``"3200"``) -> the SI value; else ``error`` naming ``what`` and the units allowed."""
    table = UNITS[dimension]
    si = next(iter(table))
    forms = ", ".join([*table, *(a for a, u in ALIASES.items() if u in table)])
    m = _NUMBER.fullmatch(str(text))
    if not m:
        raise error(f"{what} must be a number in {si} or a number with a unit ({forms}) (got {text!r})")
    value, unit = float(m.group(1)), m.group(2)
    if unit:
        if canonical(unit, dimension) is None:
            raise error(f"{what}: unknown unit {unit!r} in {text!r}"
                        f"{did_you_mean(unit, [*table, *(a for a, u in ALIASES.items() if u in table)])}; "
                        f"give {si} or one of {forms}")
        value *= factor(unit, dimension)
    if not (math.isfinite(value) and value > 0):
        raise error(f"{what} must be a positive finite number (got {text!r})")
    return value
