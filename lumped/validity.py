"""What a lumped ``rho_end`` is worth: its expected difference from the field model (the FE of
docs/fem.md), by cause, from the validity atlas shipped with the package (docs/lumped.md, "Validity").

The atlas (``lumped/data/atlas.csv``, made by ``python -m comparisons atlas --refine 2``) holds,
per powder and point, the three parts of ``(fem - lumped) / lumped``: uniformity, elastic,
recompaction; its criterion (``lumped/data/criterion.json``) names the two or three dimensionless
groups of :mod:`lumped.groups` that decide each cause. :func:`validity` interpolates the three parts
(inverse-distance weights of the :data:`NEIGHBOURS` nearest atlas points of the powder, in the
coordinates of all the groups, standardized over the atlas and weighted by the criterion's
``metric``: the points nearest in every group that may matter, the groups along which the parts vary
fastest counting most) and says whether the scene lies in the atlas (``in_domain``): a built-in
powder with the data the atlas was run with, a ``sin^2`` pulse train (a trace is not the atlas's;
a damped train's decrement is the group ``period_damping``: the atlas runs its grid at the
decrements of ``comparisons.atlas.study.DECREMENTS`` too, and a decrement below those lies outside
its range), coordinates within the atlas's range and near its points. A one-pulse scene has no
recompaction (0); the atlas's trains are endless or damped at its decrements.

The atlas is read once per process (:func:`load`); a validity is a search of its k-d tree
(:mod:`lumped.nearest`) and a few array operations.
"""
import csv
import functools
import hashlib
import json
import math
import os
import pickle
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from base.compiled import interpreted, numba_loaded

from . import atlas_data
from .atlas_data import AtlasDamaged, finite_or_none, row_groups
from .envelope import envelope
from .groups import GROUPS, VANISHING, features, groups
from .nearest import nearest, spread, weighted

CAUSES = ("uniformity", "elastic", "recompaction")
#: The rows of the atlas's parts a total sums: all three, or (one pulse) all but recompaction.
ALL_ROWS = np.arange(len(CAUSES))
ONE_PULSE_ROWS = np.array([j for j, c in enumerate(CAUSES) if c != "recompaction"])
DATA = Path(__file__).resolve().parent / "data"
ATLAS_FILE, CRITERION_FILE = "atlas.csv", "criterion.json"
#: Atlas points an interpolation weighs.
NEIGHBOURS = 4
#: Atlas points the spread runs over (more than the estimate weighs: on the denser period axis the
#: four nearest points of a scene between two rods often lie on one of them; docs/results.md).
SPREAD_NEIGHBOURS = 12
#: The atlas is resolved at a scene where each of the points its estimate weighs is predicted by its
#: own neighbours (leave-one-out, :func:`leave_one_out`) within this (the issue's mark for a refined atlas).
RESOLVED = 0.003
#: A scene is near the atlas when its nearest atlas point is at most this many times the atlas's
#: own largest nearest-neighbour spacing away (standardized coordinates).
NEAR = 1.5


@dataclass(frozen=True)
class Validity:
    """``expected_rel_error``: the expected ``(fem - lumped) / lumped`` of this ``rho_end`` (the sum
    of ``by_cause``; None outside the atlas); ``by_cause``: ``{"uniformity", "elastic",
    "recompaction"}`` parts (None each outside); ``spread``: the half-width of an interval about
    ``expected_rel_error`` that holds the field model's difference with the stated coverage (90 %,
    the criterion's ``interpolation.interval``): the largest ``|their total - expected_rel_error|``
    of the atlas points interpolated times the factor calibrated on the atlas's held-out points
    (split conformal; factor 1, the bare roughness, for an atlas without one; None outside);
    ``spread_level``: that coverage (None: an atlas without a calibration, or outside);
    ``resolved``: whether the atlas resolves itself where the scene lies (each of the points the
    estimate weighs predicted by its own neighbours within :data:`RESOLVED`, 0.3 %; where not, the
    basis says so and the estimate may be off by per cents even inside the domain; None outside);
    ``bound_by_cause``: per cause the largest magnitude of its part to expect here, from its
    governing groups (:mod:`lumped.envelope`: the largest the atlas measured at points at least as
    favourable in each of them; exceeded at 3-6 % of the points the atlas never saw; 0 for the
    recompaction of one pulse; None where the atlas has no envelope or no point as favourable, and
    outside); ``in_domain``; ``basis``: what the numbers rest on, or why the scene lies outside."""

    expected_rel_error: float | None
    by_cause: dict
    in_domain: bool
    basis: str
    spread: float | None = None
    spread_level: float | None = None
    resolved: bool | None = None
    bound_by_cause: dict | None = None

    def to_dict(self):
        bounds = self.bound_by_cause if self.bound_by_cause is not None else dict.fromkeys(self.by_cause)
        return {"expected_rel_error": self.expected_rel_error, "spread": self.spread,
                "spread_level": self.spread_level, "resolved": self.resolved,
                "by_cause": dict(self.by_cause), "bound_by_cause": dict(bounds), "in_domain": self.in_domain,
                "basis": self.basis}


@dataclass(frozen=True)
class Atlas:
    """The shipped atlas, read: per powder the coordinates of its points in all the groups
    (:func:`lumped.groups.features`, standardized over the atlas), the three measured parts
    (rows in the order of :data:`CAUSES`), the largest nearest-neighbour distance and the
    coordinates' range (a 5 % margin); the criterion; the powders the atlas was run with; the
    provenance; per cause its envelope (:mod:`lumped.envelope`, in the groups the criterion names
    for it, over the points of every powder: the groups are dimensionless)."""

    points: dict  # powder -> (n, len(GROUPS)) standardized coordinates
    values: dict  # powder -> (3, n) measured parts
    spacing: dict  # powder -> largest nearest-neighbour distance
    lo: dict  # powder -> (len(GROUPS),)
    hi: dict  # powder -> (len(GROUPS),)
    mean: np.ndarray  # the standardization of the coordinates
    scale: np.ndarray
    criterion: dict
    powders: dict  # powder name -> lumped.powders.Powder as the atlas ran it
    provenance: dict
    description: str
    loo: dict = None  # powder -> (n,) |leave-one-out estimate - measured| of each point's total
    spread_factor: float = 1.0  # the criterion's interpolation.interval.factor (1: none)
    spread_level: float | None = None  # its coverage (None: not calibrated)
    envelopes: dict = None  # cause -> lumped.envelope.Envelope over all powders' points (or None)
    trees: dict = None  # powder -> scipy.spatial.cKDTree over its points (lumped.nearest)

    def describe(self):
        return self.description


def read_table(path):
    """(provenance, rows) of a table whose first line is ``# provenance: {json}``."""
    with open(path, newline="") as f:
        first = f.readline()
        if not first.startswith("# provenance: "):
            raise ValueError(f"'{path}' has no provenance line")
        return json.loads(first[len("# provenance: "):]), list(csv.DictReader(f))


def load(directory=None):
    """The atlas in ``directory`` (default the package's data, :data:`DATA`), or None where there
    is none; :class:`lumped.atlas_data.AtlasDamaged` naming what is damaged (read and checked by
    :func:`lumped.atlas_data.read`). Read once per process and directory."""
    # the package's own data (DATA, already absolute) is not resolved again on every call: a validity is
    # some 0.05 ms, resolving a path some 0.04 ms
    d = DATA if directory is None else directory
    atlas, damage = _load(d if isinstance(d, Path) and d.is_absolute() else Path(d).resolve())
    if damage is not None:
        raise AtlasDamaged(damage)
    return atlas


@functools.lru_cache(maxsize=4)
def _load(directory):
    """``(Atlas or None, None)``, or ``(None, why it is damaged)`` (an outcome cached either way).
    A built atlas is also kept on disk (:func:`_cached`): reading and checking the table and
    working out its groups take 50-100 ms, a start-up's largest part after the imports."""
    try:
        return _cached(directory, lambda: _read_and_build(directory)), None
    except AtlasDamaged as err:
        return None, str(err)
    except (ValueError, KeyError, TypeError, ZeroDivisionError, FloatingPointError) as err:
        return None, f"the atlas in '{directory}' cannot be built ({type(err).__name__}: {err})"


def _read_and_build(directory):
    data = atlas_data.read(directory)
    return None if data is None else build(data.provenance, data.rows, data.criterion)


#: The built atlas kept on disk: ``atlas-<key>.pickle`` in the package's compiled-code cache
#: (:func:`base.jitcache.cache_dir`), the key the SHA-256 of the atlas's files as they are read
#: and of the sources of ``lumped`` and ``base`` (what reads, checks and builds it): any change of
#: either makes another key, and the old file is removed when the new one is written.
CACHE_PREFIX = "atlas-"


def _cached(directory, make):
    """``make()`` (the built atlas, or None), kept in the cache under the key of ``directory``'s
    atlas files and this code; a cache that cannot be read or written is worked around (built
    again), never an error. Only a built atlas is kept: damaged data is checked, and refused,
    every time."""
    from base.jitcache import cache_dir

    here = Path(__file__).resolve().parent
    try:
        cache = cache_dir(here)
        raw = [(directory / name).read_bytes() for name in (atlas_data.ATLAS_FILE, atlas_data.CRITERION_FILE,
                                                             atlas_data.CHECKSUMS_FILE)]
    except OSError:
        cache = None
    if cache is None:
        return make()
    code = [p.read_bytes() for root in (here, here.parent / "base") for p in sorted(root.glob("*.py"))]
    key = hashlib.sha256(b"\0".join([str(directory).encode(), *raw, *code])).hexdigest()[:32]
    path = cache / f"{CACHE_PREFIX}{key}.pickle"
    try:
        with open(path, "rb") as f:
            atlas = pickle.load(f)
        if isinstance(atlas, Atlas):
            return atlas
    except (OSError, EOFError, pickle.UnpicklingError, AttributeError, ImportError, TypeError, ValueError):
        pass
    atlas = make()
    if atlas is not None:
        try:
            cache.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
            tmp.write_bytes(pickle.dumps(atlas, protocol=pickle.HIGHEST_PROTOCOL))
            os.replace(tmp, path)
            for old in cache.glob(f"{CACHE_PREFIX}*.pickle"):
                if old != path:
                    old.unlink(missing_ok=True)
        except OSError:  # an unwritable cache: built again next time
            pass
    return atlas


def build(prov, rows, crit):
    """The :class:`Atlas` of atlas rows (dicts of the table's columns), their provenance and the
    criterion (e.g. of some rows only, to measure the interpolation on the others)."""
    R0 = float(prov.get("R0", 10e-3))
    from .powders import powder_from_dict

    powders = {name: powder_from_dict(d) for name, d in prov["powders"].items()}
    feats, vals = {}, {}
    for name, pw in powders.items():
        mine = usable(rows, name)
        feats[name] = np.array([_coords(features(row_groups(r, pw, crit["p_m0_star"][name], R0)))
                                for r in mine])
        vals[name] = np.array([[float(r[f"rel_diff_{c}"]) for r in mine] for c in CAUSES])
    allf = np.vstack(list(feats.values()))
    mean, scale = allf.mean(axis=0), allf.std(axis=0)
    scale[scale == 0] = 1.0
    scale = scale / metric_weights(crit)
    pts, spacing, lo, hi, loo, trees = {}, {}, {}, {}, {}, {}
    for name, F in feats.items():
        z = (F - mean) / scale
        pts[name] = np.ascontiguousarray(z)
        trees[name] = _tree(pts[name])
        d2, idx = nearest_others(z, trees[name])
        spacing[name] = float(np.sqrt(d2[:, 0].max())) if len(z) > 1 else math.inf
        loo[name] = leave_one_out(d2, idx, vals[name])
        zl, zh = z.min(axis=0), z.max(axis=0)
        lo[name], hi[name] = zl - 0.05 * (zh - zl), zh + 0.05 * (zh - zl)
    description = (f"the validity atlas ({sum(v.shape[1] for v in vals.values())} FE points, "
                   f"{', '.join(sorted(powders))}; made {prov.get('date', '?')}, "
                   f"commit {prov.get('commit', '?')})")
    interval = (crit.get("interpolation") or {}).get("interval") or {}
    factor, level = float(interval.get("factor", 1.0)), interval.get("level")
    if not (math.isfinite(factor) and factor > 0):
        raise ValueError(f"the criterion's interval factor is {factor!r}")
    return Atlas(pts, vals, spacing, lo, hi, mean, scale, crit, powders, prov, description, loo, factor,
                 None if level is None else float(level), _envelopes(crit, feats, vals), trees)


def metric_weights(crit):
    """The weights of the standardized coordinates in the interpolation's distance, in the order of
    :data:`lumped.groups.GROUPS`: the criterion's ``metric.weights`` (chosen on the atlas's training
    points by :func:`comparisons.atlas.criterion.metric`), 1 for a group it does not name (and
    every group of a criterion without one)."""
    given = ((crit.get("metric") or {}).get("weights")) or {}
    return np.array([float(given.get(g, 1.0)) for g in GROUPS])


def _envelopes(crit, feats, vals):
    """Per cause the :class:`lumped.envelope.Envelope` the criterion names (``envelopes``), over the
    points of every powder (None for a cause without one)."""
    F = np.vstack(list(feats.values()))
    V = np.hstack(list(vals.values()))
    given = crit.get("envelopes") or {}
    out = {}
    for j, c in enumerate(CAUSES):
        e = given.get(c)
        if e is not None:
            cols = [GROUPS.index(g) for g in e["groups"]]
            e = envelope(e["groups"], e["directions"], F[:, cols], V[j], reduced=True)
        out[c] = e
    return out


def usable(rows, powder):
    """The rows of ``powder`` the atlas is built on (status ok, the three parts finite), in order."""
    return [r for r in rows if r["powder"] == powder and r["status"] == "ok"
            and all(finite_or_none(r.get(f"rel_diff_{c}")) is not None for c in CAUSES)]


def _tree(z):
    from scipy.spatial import cKDTree

    return cKDTree(z)


def nearest_others(z, tree=None):
    """For each point of ``z`` (``(n, d)``) the squared distances to its :data:`NEIGHBOURS` nearest
    others, nearest first, and their indexes (``(n, k)`` each; ``k`` fewer where ``n`` is small): a
    k-d tree (scipy's; ``tree``: one over ``z`` already built), so that the atlas's build grows as
    ``n log n``, not ``n^2`` in memory."""
    n = len(z)
    k = min(NEIGHBOURS, n - 1)
    if k < 1:
        return np.full((n, 1), np.inf), np.zeros((n, 1), dtype=np.int64)
    dist, idx = (tree if tree is not None else _tree(z)).query(z, k=k + 1)
    others = idx != np.arange(n)[:, None]  # each point's own row is dropped (the last where a twin ties it)
    others[others.sum(axis=1) > k, -1] = False
    return (dist[others] ** 2).reshape(n, k), idx[others].reshape(n, k)


def leave_one_out(d2, idx, V):
    """``|estimate - measured|`` of each atlas point's total (the sum of ``V``'s rows), the estimate
    from the others (the :data:`NEIGHBOURS` nearest, :func:`nearest_others`: ``d2`` their squared
    distances, ``idx`` their indexes; inverse squared distances as weights): how well the atlas
    resolves itself there."""
    n = len(idx)
    if n <= NEIGHBOURS:
        return np.full(n, np.inf)
    tot = V.sum(axis=0)
    return np.abs(weighted(tot[None, :], d2, idx)[0] - tot)


def _coords(f):
    return [f[g] for g in GROUPS]


def outside(reason):
    return Validity(None, dict.fromkeys(CAUSES), False, reason)


def validity(scene, p_m=None, T=None, atlas=None, ended_by=None):
    """The :class:`Validity` of the lumped ``rho_end`` of ``scene`` (at ``p_m``, ``T`` if given:
    a prepared run at another amplitude or period); ``atlas``: default the shipped one (:func:`load`);
    ``ended_by``: how the lumped run ended (``"creep"``: the basis says what the atlas compared).
    Its search of the nearest points is the atlas's k-d tree (:mod:`lumped.nearest`: some 30 us);
    the envelopes' compiled corner search runs compiled once numba is loaded in the process (a sweep
    reading thousands), interpreted before (a single run: no numba to load)."""
    with interpreted(not numba_loaded()):  # the envelopes' corner search (lumped.envelope)
        return _validity(scene, p_m, T, atlas, ended_by)


def _validity(scene, p_m, T, atlas, ended_by):
    if atlas is None:
        try:
            atlas = load()
        except AtlasDamaged as err:
            return outside(f"the shipped validity atlas is damaged, so this density has no validity "
                           f"estimate: {err}")
    if atlas is None:
        return outside("no validity atlas is installed (lumped/data/atlas.csv)")
    pw, pu, g = scene.powder, scene.pulse, scene.geometry
    p_m = pu.amplitude if p_m is None else p_m
    T = pu.period if T is None else T
    if atlas.powders.get(pw.name) != pw:
        return outside(f"the powder '{pw.name}' is not one the atlas covers as it was run "
                       f"({', '.join(sorted(atlas.powders))}, built in, unchanged)")
    if pu.shape != "sin2":
        return outside(f"the atlas covers sin^2 pulse trains, not a '{pu.shape}' pulse")
    # a damped train: its decrement is a group (period_damping); an atlas without damped trains has
    # none in its range, and says so
    f = features(groups(g.rod_radius, g.powder_radius, g.shell_radius, pw, p_m, T,
                        atlas.criterion["p_m0_star"][pw.name], pu.decrement))
    z = (np.array(_coords(f)) - atlas.mean) / atlas.scale
    values = atlas.values[pw.name]
    d2, near = nearest(atlas.trees[pw.name], z, SPREAD_NEIGHBOURS)
    est, nearest_d2 = weighted(values, d2[:NEIGHBOURS], near[:NEIGHBOURS]), float(d2[0])
    off = (z < atlas.lo[pw.name]) | (z > atlas.hi[pw.name])
    if off.any() or math.sqrt(nearest_d2) > NEAR * atlas.spacing[pw.name]:
        gs = [g for g, o in zip(GROUPS, off, strict=True) if o] or list(GROUPS)
        where = "outside the atlas's range" if off.any() else "too far from the atlas's points"
        return outside(f"the scene's groups lie {where}: "
                       + ", ".join(f"{x} = {_group(f, x):.3g}" for x in gs))
    by_cause, none = {}, {c: c == "recompaction" and pu.cycles == 1 for c in CAUSES}  # one pulse: none
    for j, c in enumerate(CAUSES):
        by_cause[c] = 0.0 if none[c] else float(est[j])
    basis = f"interpolated in {atlas.describe()} in the groups {', '.join(GROUPS)} (lumped.groups)"
    train = "endless train" if pu.decrement == 1.0 else f"damped train at this decrement ({pu.decrement:g})"
    basis += (". One pulse: no recompaction." if pu.cycles == 1 else
              f". Recompaction: of the atlas's {train}" + (f" (this scene: {pu.cycles} pulses)."
                                                           if pu.cycles else "."))
    if ended_by == "creep":
        basis += (" This run ends by creep (the limit of infinitely many pulses), which the field model "
                  "cannot follow: the atlas compares a finite train of up to 5 pulses there.")
    total = float(sum(by_cause.values()))
    rows = ONE_PULSE_ROWS if pu.cycles == 1 else ALL_ROWS
    width = atlas.spread_factor * float(spread(values, rows, near, total))
    if atlas.spread_level is not None:
        basis += (f" spread: a {100 * atlas.spread_level:.0f} % interval (the nearest atlas points' "
                  f"spread x {atlas.spread_factor:.3g}, calibrated on the atlas's held-out points).")
    if not (math.isfinite(total) and math.isfinite(width)):  # never a silent inf or NaN
        return outside(f"the atlas's interpolation gave no finite estimate here (expected {total!r}, spread "
                       f"{width!r}): the atlas data are damaged")
    weighed = near[:NEIGHBOURS]
    loo = atlas.loo[pw.name][weighed[weighed >= 0]]
    resolved = bool(nearest_d2 == 0.0 or loo.max() <= RESOLVED)  # an atlas point: its own value
    if not resolved:
        basis += (f" Not resolved here: the atlas points the estimate weighs are predicted by their own "
                  f"neighbours only to within {100 * loo.max():.2g} % (leave-one-out; resolved: "
                  f"{100 * RESOLVED:g} %), so the estimate may be off by per cents.")
    bound = {}
    for c, env in (atlas.envelopes or dict.fromkeys(CAUSES)).items():
        bound[c] = 0.0 if none[c] else None if env is None else env.at([f[g] for g in env.groups])
    return Validity(total, by_cause, True, basis, width, atlas.spread_level, resolved, bound)


def _group(feats, name):
    """A group's value from its coordinate (:func:`lumped.groups.features`)."""
    x = 10.0 ** feats[name]
    return x - 1.0 if name in VANISHING else x
