"""What a lumped ``rho_end`` is worth: its expected difference from the field model (the FE of
docs/fem.md), by cause, from the validity atlas shipped with the package (docs/lumped.md, "Validity").

The atlas (``lumped/data/atlas.csv``, made by ``python -m comparisons uniformity --atlas``) holds,
per powder and point, the three parts of ``(fem - lumped) / lumped``: uniformity, elastic,
recompaction; its criterion (``lumped/data/criterion.json``) names the two or three dimensionless
groups of :mod:`lumped.groups` that decide each cause. :func:`validity` interpolates each cause in its
groups (inverse-distance weights of the :data:`NEIGHBOURS` nearest atlas points of the powder, in
the criterion's standardized coordinates) and says whether the scene lies in the atlas
(``in_domain``): a built-in powder with the data the atlas was run with, a ``sin^2`` pulse, and,
per cause, coordinates within the atlas's range and near its points. A one-pulse scene has no
recompaction (0); the atlas's trains are endless.

The atlas is read once per process (:func:`load`); a validity costs a few array operations.
"""
import csv
import functools
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .groups import features, groups

CAUSES = ("uniformity", "elastic", "recompaction")
DATA = Path(__file__).resolve().parent / "data"
ATLAS_FILE, CRITERION_FILE = "atlas.csv", "criterion.json"
#: Atlas points an interpolation weighs.
NEIGHBOURS = 4
#: A scene is near the atlas when its nearest atlas point is at most this many times the atlas's
#: own largest nearest-neighbour spacing away (standardized coordinates).
NEAR = 1.5


@dataclass(frozen=True)
class Validity:
    """``expected_rel_error``: the expected ``(fem - lumped) / lumped`` of this ``rho_end`` (the sum
    of ``by_cause``; None outside the atlas); ``by_cause``: ``{"uniformity", "elastic",
    "recompaction"}`` parts (None each outside); ``in_domain``; ``basis``: what the numbers rest on,
    or why the scene lies outside."""

    expected_rel_error: float | None
    by_cause: dict
    in_domain: bool
    basis: str

    def to_dict(self):
        return {"expected_rel_error": self.expected_rel_error, "by_cause": dict(self.by_cause),
                "in_domain": self.in_domain, "basis": self.basis}


@dataclass(frozen=True)
class Atlas:
    """The shipped atlas, read: per powder and cause the standardized coordinates of its points in
    the cause's groups and the cause's measured part; the criterion; the powders' data and
    ``p_m0*``; the provenance."""

    points: dict  # (powder, cause) -> (n, k) standardized coordinates in the cause's k groups
    values: dict  # (powder, cause) -> (n,) measured parts
    spacing: dict  # (powder, cause) -> largest nearest-neighbour distance
    bounds: dict  # (powder, cause) -> (lo, hi): the coordinates' range, with a 5 % margin
    criterion: dict
    powders: dict  # powder name -> Powder.to_dict() the atlas was run with
    provenance: dict

    def describe(self):
        n = sum(len(v) for (p, c), v in self.values.items() if c == CAUSES[0])
        return (f"the validity atlas ({n} FE points, {', '.join(sorted(self.powders))}; "
                f"made {self.provenance.get('date', '?')}, commit {self.provenance.get('commit', '?')})")


def read_table(path):
    """(provenance, rows) of a table whose first line is ``# provenance: {json}``."""
    with open(path, newline="") as f:
        first = f.readline()
        if not first.startswith("# provenance: "):
            raise ValueError(f"'{path}' has no provenance line")
        return json.loads(first[len("# provenance: "):]), list(csv.DictReader(f))


@functools.lru_cache(maxsize=4)
def load(directory=DATA):
    """The atlas in ``directory`` (default the package's data), or None where there is none."""
    directory = Path(directory)
    if not (directory / ATLAS_FILE).exists() or not (directory / CRITERION_FILE).exists():
        return None
    prov, rows = read_table(directory / ATLAS_FILE)
    return build(prov, rows, json.loads((directory / CRITERION_FILE).read_text()))


def build(prov, rows, crit):
    """The :class:`Atlas` of atlas rows (dicts of the table's columns), their provenance and the
    criterion (e.g. of some rows only, to measure the interpolation on the others)."""
    R0 = float(prov.get("R0", 10e-3))
    from .powders import powder_from_dict

    powders = prov["powders"]
    pts, vals, spacing, bounds = {}, {}, {}, {}
    for name, pdata in powders.items():
        pw = powder_from_dict(pdata)
        mine = [r for r in rows if r["powder"] == name and r["status"] == "ok"
                and all(_num(r.get(f"rel_diff_{c}")) is not None for c in CAUSES)]
        feats = [features(groups(float(r["r_m_R0"]) * R0, R0, float(r["R_c0_R0"]) * R0, pw, float(r["p_m"]),
                                 float(r["T"]), crit["p_m0_star"][name])) for r in mine]
        for c in CAUSES:
            b = crit["causes"][c]
            z = _standard(b, np.array([[f[g] for g in b["groups"]] for f in feats]))
            pts[name, c] = z
            vals[name, c] = np.array([float(r[f"rel_diff_{c}"]) for r in mine])
            d = np.sqrt(((z[:, None, :] - z[None, :, :]) ** 2).sum(-1))
            np.fill_diagonal(d, np.inf)
            spacing[name, c] = float(d.min(axis=1).max()) if len(z) > 1 else math.inf
            lo, hi = z.min(axis=0), z.max(axis=0)
            bounds[name, c] = (lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo))
    return Atlas(pts, vals, spacing, bounds, crit, powders, prov)


def _num(x):
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _standard(boundary, xy):
    """Coordinates in a cause's groups, standardized as its criterion's linear terms."""
    k = len(boundary["groups"])
    return (xy - np.asarray(boundary["mean"][:k])) / np.asarray(boundary["scale"][:k])


def outside(reason):
    return Validity(None, dict.fromkeys(CAUSES), False, reason)


def validity(scene, p_m=None, T=None, atlas=None, ended_by=None):
    """The :class:`Validity` of the lumped ``rho_end`` of ``scene`` (at ``p_m``, ``T`` if given:
    a prepared run at another amplitude or period); ``atlas``: default the shipped one (:func:`load`);
    ``ended_by``: how the lumped run ended (``"creep"``: the basis says what the atlas compared)."""
    atlas = atlas if atlas is not None else load()
    if atlas is None:
        return outside("no validity atlas is installed (lumped/data/atlas.csv)")
    pw, pu, g = scene.powder, scene.pulse, scene.geometry
    p_m = pu.amplitude if p_m is None else p_m
    T = pu.period if T is None else T
    if pw.name not in atlas.powders or pw.to_dict() != atlas.powders[pw.name]:
        return outside(f"the powder '{pw.name}' is not one the atlas covers as it was run "
                       f"({', '.join(sorted(atlas.powders))}, built in, unchanged)")
    if pu.shape != "sin2":
        return outside(f"the atlas covers sin^2 pulse trains, not a '{pu.shape}' pulse")
    f = features(groups(g.rod_radius, g.powder_radius, g.shell_radius, pw, p_m, T,
                        atlas.criterion["p_m0_star"][pw.name]))
    by_cause, why = {}, []
    for c in CAUSES:
        if c == "recompaction" and pu.cycles == 1:
            by_cause[c] = 0.0  # one pulse: nothing to recompact
            continue
        b = atlas.criterion["causes"][c]
        z = _standard(b, np.array([f[g] for g in b["groups"]]))
        P, V = atlas.points[pw.name, c], atlas.values[pw.name, c]
        lo, hi = atlas.bounds[pw.name, c]
        d2 = ((P - z) ** 2).sum(axis=1)
        near = np.argpartition(d2, NEIGHBOURS)[:NEIGHBOURS] if len(d2) > NEIGHBOURS else np.arange(len(d2))
        near = near[np.argsort(d2[near])]
        far = math.sqrt(d2[near[0]]) > NEAR * atlas.spacing[pw.name, c]
        if far or np.any(z < lo) or np.any(z > hi):
            why.append(f"{c}: ({', '.join(b['groups'])}) = ("
                       + ", ".join(f"{_group(f, g):.3g}" for g in b["groups"])
                       + ") lies outside the atlas's points")
            continue
        if d2[near[0]] == 0.0:
            by_cause[c] = float(V[near[0]])
            continue
        w = 1.0 / d2[near]
        by_cause[c] = float(w @ V[near] / w.sum())
    if why:
        return outside("; ".join(why))
    basis = (f"interpolated in {atlas.describe()}, each cause in its groups: "
             + "; ".join(f"{c} in ({', '.join(atlas.criterion['causes'][c]['groups'])})" for c in CAUSES))
    basis += (". One pulse: no recompaction." if pu.cycles == 1 else
              ". Recompaction: of the atlas's endless train" + (f" (this scene: {pu.cycles} pulses)."
                                                                if pu.cycles else "."))
    if ended_by == "creep":
        basis += (" This run ends by creep (the limit of infinitely many pulses), which the field model "
                  "cannot follow: the atlas compares a finite train of up to 5 pulses there.")
    return Validity(float(sum(by_cause.values())), by_cause, True, basis)


def _group(feats, name):
    """A group's value from its coordinate (:func:`lumped.groups.features`)."""
    x = 10.0 ** feats[name]
    return x - 1.0 if name in ("shell_transit", "mass_ratio") else x
