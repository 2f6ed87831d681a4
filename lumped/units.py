"""Human units at the edges, SI inside: one table of units for every input and output that takes
them (sweep axes, CSV export, target densities)."""
import re

from .keys import did_you_mean

#: SI factor of each unit, by dimension (the first unit of each is the SI one)
UNITS = {
    "length": {"m": 1.0, "mm": 1e-3, "um": 1e-6},
    "time": {"s": 1.0, "ms": 1e-3, "us": 1e-6},
    "pressure": {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9},
    "density": {"kg/m^3": 1.0, "g/cm^3": 1e3},
}
#: spellings without the caret
ALIASES = {"kg/m3": "kg/m^3", "g/cm3": "g/cm^3"}
#: the unit each dimension is shown in (the README's mm, us, GPa, g/cm^3)
HUMAN = {"length": "mm", "time": "us", "pressure": "GPa", "density": "g/cm^3"}
#: scene keys that have a dimension
DIMENSION = {
    "geometry.rod_radius": "length", "geometry.powder_radius": "length", "geometry.shell_radius": "length",
    "pulse.amplitude": "pressure", "pulse.period": "time", "fem.t_max": "time", "fem.dt": "time",
    "powder.rho_max": "density", "powder.E_s": "pressure", "powder.hardening.tau0_max": "pressure",
}


def factor(unit, dimension):
    """SI factor of ``unit`` (a unit of ``dimension``); ``ValueError`` naming the allowed ones."""
    table = UNITS[dimension]
    unit = ALIASES.get(unit, unit)
    if unit not in table:
        raise ValueError(f"unit must be one of {', '.join(table)} (a {dimension}; got {unit!r})"
                         + did_you_mean(unit, table))
    return table[unit]


def to_human(value, dimension):
    """SI ``value`` in the human unit of ``dimension``, to 15 significant digits (0.5, not
    0.5000000000000001)."""
    return float(f"{value / UNITS[dimension][HUMAN[dimension]]:.15g}")


def parse(text, dimension):
    """``"3.2g/cm3"``, ``"3.2 g/cm^3"`` or a bare SI number (``"3200"``) -> the SI value."""
    m = re.fullmatch(r"\s*([-+0-9.eE]+)\s*([A-Za-z/^0-9]*)\s*", str(text))
    try:
        value = float(m.group(1)) if m else float(text)
    except ValueError:
        raise ValueError(f"expected a number with an optional unit ({', '.join(UNITS[dimension])}); "
                         f"got {text!r}") from None
    return value * factor(m.group(2), dimension) if m and m.group(2) else value
