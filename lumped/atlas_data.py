"""The shipped data of the validity (``lumped/data``): the atlas (``atlas.csv``), its criterion
(``criterion.json``) and their checksums (``checksums.json``), read and checked in one place
(:func:`read`), so that a damaged file is a reason, never a traceback or a silently wrong validity.

:func:`read` refuses (:class:`AtlasDamaged`, naming the file and what is wrong):

- a table cut or edited even with matching checksums: a row with fewer or more fields than the
  header, or fewer or more rows than its provenance's ``rows``;
- a file that does not match the SHA-256 recorded for it in ``checksums.json`` (written with the
  data by ``python -m comparisons uniformity --atlas``, :func:`write_checksums`): a truncated,
  emptied, binary or edited file, or a missing or damaged ``checksums.json``;
- data that do not hold what the validity reads, even with matching checksums (a writer's bug, or
  checksums recomputed over damaged data): the provenance line (JSON, the powders the atlas ran
  with, ``R0``), the columns (:data:`COLUMNS`), and each row's numbers in their range: periods and
  amplitudes finite and positive, ``0 <= r_m/R0 < 1``, ``R_c0/R0 >= 1``, a train's decrement
  (column ``decrement``, where given; 1 where empty) in ``pulse.decrement``'s range, and each measured part a
  difference of two densities between the powder's loose and full densities, so within
  ``[rho0/rho_max - 1, rho_max/rho0 - 1]`` (an edited cause column x100, or 1e300, lies outside);
  at least :data:`MIN_POINTS` usable points per powder; the criterion a JSON table whose
  ``p_m0_star`` gives every powder a finite positive amplitude and whose calibration of the spread
  (``interpolation.interval``, where given) has a finite positive factor and a level in (0, 1),
  whose envelopes (``envelopes``, where given) name two or three groups and their directions
  per cause, and whose metric (``metric.weights``, where given) gives groups finite positive
  weights.

:mod:`lumped.validity` builds its interpolation on what :func:`read` returns and answers
``in_domain`` false with the reason where it raises.
"""
import csv
import hashlib
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path

from base.errors import InputError
from base.inputs import read_bounded

from .sections import (
    AMPLITUDE_MAX,
    AMPLITUDE_MIN,
    DECREMENT_MIN,
    LAYER_MIN,
    PERIOD_RATIO_MAX,
    PERIOD_RATIO_MIN,
    RADIUS_MAX,
    inertial_time,
)


def decrement_of(row):
    """A row's train decrement (its column ``decrement``; 1, the endless train, where it has none:
    an atlas of before the damped trains)."""
    d = row.get("decrement")
    return 1.0 if d is None or d == "" else float(d)


def row_groups(row, powder, p_m0_star, R0):
    """The dimensionless groups (:func:`lumped.groups.groups`) of an atlas row (its coordinates,
    SI, as numbers or strings) for the :class:`lumped.powders.Powder` ``powder`` it was run with;
    ``p_m0_star``: that powder's lowest threshold amplitude (Pa); ``R0``: the atlas's powder
    radius (m)."""
    from .groups import groups

    return groups(float(row["r_m_R0"]) * R0, R0, float(row["R_c0_R0"]) * R0, powder, float(row["p_m"]),
                  float(row["T"]), p_m0_star, decrement_of(row))


ATLAS_FILE, CRITERION_FILE, CHECKSUMS_FILE = "atlas.csv", "criterion.json", "checksums.json"
PREFIX = "# provenance: "
#: The atlas's parts, by cause (columns ``rel_diff_<cause>``).
CAUSES = ("uniformity", "elastic", "recompaction")
#: The columns the validity reads.
COLUMNS = ("powder", "T", "r_m_R0", "R_c0_R0", "p_m", "status",
           *(f"rel_diff_{c}" for c in CAUSES))
#: The fewest usable points of a powder (the interpolation weighs the four nearest).
MIN_POINTS = 8
#: The largest file read (bytes): the shipped atlas is some 300 kB.
MAX_BYTES = 64 * 2 ** 20


class AtlasDamaged(InputError):
    """The shipped data cannot be used; the message names the file and what is wrong."""


@dataclass(frozen=True)
class AtlasData:
    """The checked data: the atlas's provenance (a dict), its usable rows (dicts of strings, status
    ok, every part a number) and the criterion (a dict)."""

    provenance: dict
    rows: list
    criterion: dict


def sha256(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def write_checksums(directory):
    """Record the SHA-256 of the atlas and its criterion in ``directory/checksums.json`` (the atlas
    writer calls it after writing both); returns its path."""
    directory = Path(directory)
    sums = {name: sha256(directory / name) for name in (ATLAS_FILE, CRITERION_FILE)}
    path = directory / CHECKSUMS_FILE
    path.write_text(json.dumps({"sha256": sums}, indent=1, sort_keys=True) + "\n")
    return path


def _bytes(path):
    data = read_bounded(path, MAX_BYTES)
    if len(data) > MAX_BYTES:
        raise AtlasDamaged(f"'{path}' is larger than {MAX_BYTES // 2 ** 20} MiB")
    return data


def read(directory):
    """The checked :class:`AtlasData` in ``directory``, or None where there is no atlas (neither
    file); :class:`AtlasDamaged` naming what is wrong (see the module)."""
    directory = Path(directory)
    atlas, crit = directory / ATLAS_FILE, directory / CRITERION_FILE
    if not atlas.exists() and not crit.exists():
        return None
    data = {}
    for path in (atlas, crit):
        try:
            data[path.name] = _bytes(path)
        except OSError as err:
            raise AtlasDamaged(f"cannot read '{path}': {err.strerror or err}") from None
    _check_sums(directory, data)
    prov, rows = _atlas(atlas, data[ATLAS_FILE])
    criterion = _criterion(crit, data[CRITERION_FILE], prov["powders"])
    return AtlasData(prov, rows, criterion)


def _check_sums(directory, data):
    path = directory / CHECKSUMS_FILE
    try:
        sums = json.loads(_bytes(path))["sha256"]
    except FileNotFoundError:
        raise AtlasDamaged(f"'{path}' is missing: the shipped data cannot be checked") from None
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise AtlasDamaged(f"'{path}' is damaged ({type(err).__name__}: {err})") from None
    for name, raw in data.items():
        want = sums.get(name) if isinstance(sums, dict) else None
        if hashlib.sha256(raw).hexdigest() != want:
            raise AtlasDamaged(f"'{directory / name}' does not match its checksum in '{path}': it was "
                               f"changed after it was made ({len(raw)} bytes now); reinstall the package, "
                               "or make the atlas again (python -m comparisons uniformity --atlas)")


def _atlas(path, raw):
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise AtlasDamaged(f"'{path}' is not UTF-8 text") from None
    first, _, body = text.partition("\n")
    if not first.startswith(PREFIX):
        raise AtlasDamaged(f"'{path}' has no provenance line (its first line must start with "
                           f"'{PREFIX.strip()}')")
    try:
        prov = json.loads(first[len(PREFIX):])
    except ValueError as err:
        raise AtlasDamaged(f"'{path}': the provenance line is not JSON ({err})") from None
    powders = prov.get("powders") if isinstance(prov, dict) else None
    if not isinstance(powders, dict) or not powders:
        raise AtlasDamaged(f"'{path}': the provenance names no powders the atlas ran with")
    bounds = {}
    for name, d in powders.items():
        try:
            rho_max, theta0 = float(d["rho_max"]), float(d["theta0"])
        except (KeyError, TypeError, ValueError):
            raise AtlasDamaged(f"'{path}': the provenance's powder '{name}' has no rho_max, theta0") from None
        if not (math.isfinite(rho_max) and rho_max > 0 and 0 < theta0 < 1):
            raise AtlasDamaged(f"'{path}': the provenance's powder '{name}' has rho_max {rho_max!r}, "
                               f"theta0 {theta0!r}")
        bounds[name] = (-theta0, 1.0 / (1.0 - theta0) - 1.0)  # rho0/rho_max - 1, rho_max/rho0 - 1
    R0 = prov.get("R0", 10e-3)
    if not (isinstance(R0, (int, float)) and math.isfinite(R0) and R0 > 0):
        raise AtlasDamaged(f"'{path}': the provenance's R0 is {R0!r}")
    try:
        reader = csv.DictReader(io.StringIO(body))
        header = reader.fieldnames or []
        missing = [c for c in COLUMNS if c not in header]
        if missing:
            raise AtlasDamaged(f"'{path}' lacks the column(s) {', '.join(missing)}"
                               + (f" (its header: {', '.join(header[:12])})" if header else " (no header)"))
        every = list(reader)
    except csv.Error as err:
        raise AtlasDamaged(f"'{path}' is not a readable CSV ({err})") from None
    for i, r in enumerate(every):
        if None in r or None in r.values():  # fewer or more fields than the header: cut or edited
            fields = sum(v is not None for k, v in r.items() if k is not None) + len(r.get(None) or ())
            raise AtlasDamaged(f"'{path}', row {i + 1}: {fields} fields where the header has {len(header)}: "
                               f"the file was cut or edited")
    n = prov.get("rows")
    if n is not None and n != len(every):
        raise AtlasDamaged(f"'{path}' holds {len(every)} rows where its provenance says {n}: the file was "
                           f"cut or edited")
    rows = [r for r in every if r.get("status") == "ok"]
    usable = []
    for i, r in enumerate(rows):
        where = f"'{path}', point {i + 1} ({r.get('powder')!r})"
        if r["powder"] not in powders:
            raise AtlasDamaged(f"{where}: the powder is not one of the provenance's "
                               f"({', '.join(powders)})")
        x = {c: finite_or_none(r[c]) for c in ("T", "r_m_R0", "R_c0_R0", "p_m")}
        if x["p_m"] is None or not AMPLITUDE_MIN <= x["p_m"] <= AMPLITUDE_MAX:
            raise AtlasDamaged(f"{where}: the amplitude p_m = {r['p_m']!r} Pa must lie in "
                               f"[{AMPLITUDE_MIN:g}, {AMPLITUDE_MAX:g}] (a scene's range)")
        d = powders[r["powder"]]
        t_in = inertial_time(R0, float(d["rho_max"]) * (1.0 - float(d["theta0"])), x["p_m"])
        if x["T"] is None or not PERIOD_RATIO_MIN * t_in <= x["T"] <= PERIOD_RATIO_MAX * t_in:
            raise AtlasDamaged(f"{where}: the period T = {r['T']!r} s must lie within a scene's range, "
                               f"[{PERIOD_RATIO_MIN:g}, {PERIOD_RATIO_MAX:g}] inertial times ({t_in:.3g} s)")
        if x["r_m_R0"] is None or not 0.0 <= x["r_m_R0"] <= 1.0 - LAYER_MIN or x["R_c0_R0"] is None \
                or not 1.0 <= x["R_c0_R0"] <= RADIUS_MAX / R0:
            raise AtlasDamaged(f"{where}: r_m/R0 = {r['r_m_R0']!r} must lie in [0, {1 - LAYER_MIN:g}] and "
                               f"R_c0/R0 = {r['R_c0_R0']!r} in [1, {RADIUS_MAX / R0:g}] (a scene's range)")
        dec = r.get("decrement")
        if dec not in (None, "") and not (finite_or_none(dec) is not None
                                          and DECREMENT_MIN <= float(dec) <= 1.0):
            raise AtlasDamaged(f"{where}: the decrement {dec!r} must lie in [{DECREMENT_MIN:g}, 1] (a "
                               f"scene's range)")
        parts = [finite_or_none(r[f"rel_diff_{c}"]) for c in CAUSES]
        if any(v is None for v in parts):
            continue  # a point whose split failed: not used (the writer leaves it empty)
        lo, hi = bounds[r["powder"]]
        for c, v in zip(CAUSES, parts, strict=True):
            if not lo <= v <= hi:
                raise AtlasDamaged(f"{where}: rel_diff_{c} = {v!r} is not a relative difference of two "
                                   f"densities of the powder (those lie in [{lo:.3g}, {hi:.3g}])")
        usable.append(r)
    for name in powders:
        n = sum(r["powder"] == name for r in usable)
        if n < MIN_POINTS:
            raise AtlasDamaged(f"'{path}' holds {n} usable point(s) of the powder '{name}' its provenance "
                               f"names (at least {MIN_POINTS} needed)")
    return prov, usable


def _criterion(path, raw, powders):
    try:
        crit = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as err:
        raise AtlasDamaged(f"'{path}' is not JSON ({type(err).__name__}: {err})") from None
    star = crit.get("p_m0_star") if isinstance(crit, dict) else None
    if not isinstance(star, dict):
        raise AtlasDamaged(f"'{path}' has no table 'p_m0_star' (the powders' lowest threshold amplitudes)")
    for name in powders:
        v = star.get(name)
        if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0):
            raise AtlasDamaged(f"'{path}': p_m0_star of '{name}' must be a positive amplitude in Pa "
                               f"(got {v!r})")
    interp = crit.get("interpolation")
    interval = interp.get("interval") if isinstance(interp, dict) else None
    if interval is not None:
        f, q = (interval.get("factor"), interval.get("level")) if isinstance(interval, dict) else (None, None)
        if not (_number(f) and _number(q) and f > 0 and 0 < q < 1):
            raise AtlasDamaged(f"'{path}': the calibration of the validity's spread (interpolation.interval) "
                               f"must have a finite positive factor and a level in (0, 1) (got {interval!r})")
    envelopes = crit.get("envelopes")
    if envelopes is not None:
        _envelopes(path, envelopes)
    metric = crit.get("metric")
    if metric is not None:
        from .groups import GROUPS

        weights = metric.get("weights") if isinstance(metric, dict) else None
        if not (isinstance(weights, dict) and set(weights) <= set(GROUPS)
                and all(_number(w) and w > 0 for w in weights.values())):
            raise AtlasDamaged(f"'{path}': the interpolation's metric (metric.weights) must give groups of "
                               f"{', '.join(GROUPS)} finite positive weights (got {metric!r})")
    return crit


def _envelopes(path, envelopes):
    """The criterion's ``envelopes`` (where given): per cause None or two or three distinct groups
    of :data:`lumped.groups.GROUPS` with a direction +1 or -1 each."""
    from .groups import GROUPS

    if not isinstance(envelopes, dict):
        raise AtlasDamaged(f"'{path}': envelopes must be a table of the causes (got {envelopes!r})")
    for cause, e in envelopes.items():
        if e is None:
            continue
        gs, ds = (e.get("groups"), e.get("directions")) if isinstance(e, dict) else (None, None)
        if not (cause in CAUSES and isinstance(gs, list) and isinstance(ds, list) and len(gs) == len(ds)
                and len(gs) in (2, 3) and len(set(map(str, gs))) == len(gs) and all(g in GROUPS for g in gs)
                and all(_number(d) and abs(d) == 1 for d in ds)):
            raise AtlasDamaged(f"'{path}': the envelope of '{cause}' must name a cause and two or three "
                               f"groups of {', '.join(GROUPS)} with a direction +1 or -1 each (got {e!r})")


def _number(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def finite_or_none(text):
    """``text`` as a finite float, or None (empty, not a number, NaN, infinite)."""
    try:
        v = float(text)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None
