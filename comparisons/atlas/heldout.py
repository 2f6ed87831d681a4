"""Held-out scenes for the validity atlas: a seeded sample of random scenes inside the atlas's
domain and off its grid, never used to build it (issue 28: the atlas's interpolation, its interval
and its criterion are measured on them).

The domain is the atlas's (:mod:`comparisons.atlas`): per powder, its five panels, each a plane of
the period and one panel variable (``r_m/R0``, ``R_c0/R0`` or ``p_m/p_m0*``) with the other scene
parameters fixed. A scene draws its powder, its panel and, in the panel, the period
log-uniformly over the atlas's periods and the panel variable over its grid's span (``r_m/R0``
and ``p_m/p_m0*`` uniformly, ``R_c0/R0 - 1`` log-uniformly from :data:`SHELL_MIN`: thin shells are
as varied as thick ones), and is redrawn while a coordinate lies within
:data:`OFF_GRID` of a grid spacing from one of the atlas's grid values (in the coordinate in which
it is drawn): every held-out scene lies between the grid's lines, not on one of them. With
``decrement`` the pulse train's decrement is drawn too (uniformly in ``[0, 1]``, off the decrement
axis's grid), for the atlas's decrement axis.

:func:`sample` returns plain records (:class:`HeldOut`); :func:`raw_scene` makes the scene of one
(plain data, SI; the caller validates it), so that the same scenes are run by any tool. The
sample depends on ``seed`` and ``n`` only: the same call gives the same scenes on every machine.
"""
import math
from dataclasses import asdict, dataclass

import numpy as np

from . import study as at

#: The grid values per coordinate the sample is drawn off: the 2026-12 atlas's (10 periods, 8 shells;
#: the atlas's documented domain is the span of each, unchanged since). Frozen, so that the sample
#: stays the same scenes (and their shipped measurements, benchmarks/data/heldout_points.csv, stay
#: theirs) as the atlas is refined: they were drawn before the denser atlas and never used to build it.
GRID = {"T_us": at.PERIODS_US_2026_12, "r_m_R0": at.RODS, "R_c0_R0": at.SHELLS_2026_12,
        "fraction": at.FRACTIONS, "decrement": (0.0, 0.3, 0.6, 0.9, 1.0)}
POWDERS = ("AM", "alpha-AM")
#: A held-out coordinate lies at least this fraction of the local grid spacing from every grid value.
OFF_GRID = 0.15
#: The least shell thickness drawn, ``R_c0/R0 - 1`` (log-uniform from here to the grid's largest).
SHELL_MIN = 0.01


@dataclass(frozen=True)
class HeldOut:
    """One held-out scene: ``index`` in the sample, ``powder``, ``panel`` (its name), ``T`` (s),
    ``r_m_R0``, ``R_c0_R0``, ``fraction`` (``p_m / p_m0*``), ``decrement`` (None: the endless train
    the atlas's grid runs; else the damped train's, drawn off the grid of ``GRID["decrement"]``, whose
    0 is only the end of the range drawn: a train's decrement tends to 0 as its pulse vanishes)."""

    index: int
    powder: str
    panel: str
    T: float
    r_m_R0: float
    R_c0_R0: float
    fraction: float
    decrement: float | None = None

    def to_dict(self):
        return asdict(self)


def _scaled(key, x):
    """The coordinate in which ``key`` is drawn and judged off the grid."""
    if key == "T_us":
        return math.log(x)
    if key == "R_c0_R0":
        return math.log(max(x - 1.0, SHELL_MIN))
    return x


def off_grid(key, x, margin=OFF_GRID):
    """True where ``x`` lies at least ``margin`` times the local grid spacing from every grid value
    of ``key`` (in the coordinate it is drawn in)."""
    g = sorted({_scaled(key, v) for v in GRID[key]})
    z = _scaled(key, x)
    for a, b in zip(g[:-1], g[1:], strict=True):
        if a - 1e-12 <= z <= b + 1e-12:
            return min(z - a, b - z) >= margin * (b - a)
    return False  # outside the grid's span: not between its lines


def _draw(rng, key):
    """A value of ``key`` drawn uniformly in its scaled coordinate (:func:`_scaled`) over the grid's span."""
    lo, hi = _scaled(key, GRID[key][0]), _scaled(key, GRID[key][-1])
    z = rng.uniform(lo, hi)
    if key == "T_us":
        return math.exp(z)
    if key == "R_c0_R0":
        return 1.0 + math.exp(z)
    return z


def _off(rng, key, margin):
    for _ in range(10_000):
        x = _draw(rng, key)
        if off_grid(key, x, margin):
            return x
    raise RuntimeError(f"no value of {key} off the grid by {margin:g} of its spacing")


def sample(n=120, seed=28, decrement=False, powders=POWDERS, margin=OFF_GRID):
    """``n`` held-out scenes (:class:`HeldOut`), seeded: the powder and the panel in turn (so that
    every powder and panel is drawn about equally often, in a seeded random order), the period and
    the panel variable at random off the grid; ``decrement``: also the train's decrement, uniformly
    in ``[0, 1]`` off the grid of the atlas's decrement axis (``GRID["decrement"]``)."""
    if n < 1:
        raise ValueError(f"n must be >= 1 (got {n})")
    rng = np.random.default_rng(seed)
    rng_dec = np.random.default_rng([seed, 1])  # its own stream: the scenes are the same with or without it
    combos = [(p, k) for p in powders for k in range(len(at.PANELS))]
    order = [combos[i % len(combos)] for i in range(n)]
    order = [order[i] for i in rng.permutation(n)]
    out = []
    for i, (powder, k) in enumerate(order):
        name, ykey, fixed = at.PANELS[k]
        coords = {**fixed, "T_us": _off(rng, "T_us", margin), ykey: _off(rng, ykey, margin)}
        dec = _off(rng_dec, "decrement", margin) if decrement else None
        out.append(HeldOut(i, powder, name, coords["T_us"] * 1e-6, float(coords["r_m_R0"]),
                           float(coords["R_c0_R0"]), float(coords["fraction"]), dec))
    return out


def raw_scene(h, p_m0_star, fem=None):
    """The scene of a held-out record ``h`` (plain data, SI): the atlas's point scene
    (:func:`comparisons.atlas.study.raw_scene`: ``R0`` of the atlas, the endless train, damped by
    the record's decrement where it has one) at ``p_m = fraction * p_m0_star[powder]`` (Pa); ``fem``:
    its ``[fem]`` table (default none: the FE's own mesh and integrator, as ``comparisons
    crosscheck`` runs it)."""
    raw = at.raw_scene(h.powder, h.T, h.r_m_R0, h.R_c0_R0, h.fraction * p_m0_star[h.powder],
                       decrement=1.0 if h.decrement is None else h.decrement)
    del raw["fem"]
    if fem:
        raw["fem"] = dict(fem)
    return raw
