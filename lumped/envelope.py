"""A bound per cause (docs/lumped.md, "Validity"): the largest magnitude of a cause's part of the
FE-lumped difference to expect at a scene, from its governing dimensionless groups
(:mod:`lumped.groups`).

A cause's envelope is written in two or three groups, each with the direction in which the cause
weakens (``+1``: it weakens as the group grows, a longer period over the layer's transit; ``-1``:
as it shrinks, a thinner layer). At a scene, the bound is the largest ``|part|`` the atlas measured
at the points at least as favourable in every one of the groups (:meth:`Envelope.at`): where the
atlas saw nothing larger in the whole corner beyond the scene, the scene is not expected to do
worse. The groups and directions are chosen per cause on the atlas's training points (the tightest
envelope whose cross-validated share of points above their bound is at most a stated level:
:func:`comparisons.atlas.criterion.envelopes`) and validated on points the atlas never saw; they
are in the criterion (``criterion.json``, ``envelopes``). A scene more favourable than every atlas
point in all the groups has no bound (None): the atlas holds no evidence there.
"""
from dataclasses import dataclass

import numpy as np

from base.compiled import njit

#: How far (in the coordinates, :func:`lumped.groups.features`: decades) a point may lie on the
#: unfavourable side and still count as at least as favourable: a scene on an atlas point's grid
#: line (a shell of 1.1 R0 given in metres) lands a rounding error to either side of it.
TOL = 1e-9


@dataclass(frozen=True)
class Envelope:
    """One cause's envelope: its ``groups`` (names of :data:`lumped.groups.GROUPS`), their
    ``directions`` (+1, -1: the direction in which the cause weakens), and the atlas points it
    bounds by: their coordinates times the directions (``signed``, ``(k, n)``, one row per group)
    and the magnitudes of the cause's part there (``magnitudes``, ``(n,)``), sorted by magnitude,
    falling (the first point of the corner is its largest). Built by :func:`envelope`; evaluated by
    :meth:`at`."""

    groups: tuple
    directions: tuple
    signed: np.ndarray
    magnitudes: np.ndarray

    def at(self, query):
        """The bound at ``query`` (the ``k`` coordinates of the groups, :func:`lumped.groups.features`):
        the largest magnitude over the points at least as favourable in every group
        (``direction * point >= direction * query``, to :data:`TOL`), or None where no point is."""
        d = self.directions
        b = corner_max(self.signed, self.magnitudes, np.array([d[k] * query[k] for k in range(len(d))]))
        return None if b < 0.0 else float(b)

    def at_each(self, queries):
        """:meth:`at` for each row of ``queries`` (``(m, k)``): an ``(m,)`` array, nan where no
        point bounds the query (one compiled loop: the criterion's cross-validation evaluates some
        4000 envelopes at 3000 points each)."""
        q = np.ascontiguousarray(np.asarray(queries, dtype=float).reshape(-1, len(self.directions))
                                 * np.array(self.directions))
        b = corner_max_each(self.signed, self.magnitudes, q)
        return np.where(b < 0.0, np.nan, b)


def envelope(groups, directions, points, magnitudes, reduced=False):
    """The :class:`Envelope` of the cause whose governing ``groups`` weaken it in ``directions``,
    from the atlas ``points`` (``(n, k)`` coordinates in those groups) and the magnitudes of its
    part there (``(n,)``). ``reduced``: keep only the points that can set a bound (:func:`staircase`;
    the same bounds everywhere, a tenth of the points to search on the shipped atlas: what
    :mod:`lumped.validity` evaluates with every result)."""
    d = np.asarray(directions, dtype=float)
    if d.shape != (len(groups),) or not np.all(np.abs(d) == 1.0):
        raise ValueError(f"an envelope's directions are one +1 or -1 per group (got {directions!r})")
    signed = (np.asarray(points, dtype=float) * d).T
    magnitudes = np.abs(np.asarray(magnitudes, dtype=float))
    if reduced:
        keep = staircase(signed, magnitudes)
        signed, magnitudes = signed[:, keep], magnitudes[keep]
    order = np.argsort(-magnitudes, kind="stable")
    signed = np.ascontiguousarray(signed[:, order])
    return Envelope(tuple(groups), tuple(float(x) for x in d), signed,
                    np.ascontiguousarray(magnitudes[order]))


@njit(cache=True)
def corner_max(signed, magnitudes, q):
    """The largest of ``magnitudes`` (``(n,)``, >= 0, falling) over the points whose ``signed``
    coordinates (``(k, n)``) are all at least ``q`` (``(k,)``, the query's signed coordinates), to
    :data:`TOL`: the first such point's; -1 where no point is. Compiled (it runs with every result
    that reads its validity), interpreted before numba is loaded (:mod:`base.compiled`). The search
    ends at the first point in the corner: a few points for most queries, all of them only for a
    query beyond every point."""
    k, n = signed.shape
    for i in range(n):
        ok = True
        for j in range(k):
            if signed[j, i] < q[j] - TOL:
                ok = False
                break
        if ok:
            return magnitudes[i]
    return -1.0


@njit(cache=True)
def corner_max_each(signed, magnitudes, Q):
    """:func:`corner_max` at each row of ``Q`` (``(m, k)``, signed coordinates)."""
    out = np.empty(Q.shape[0])
    for a in range(Q.shape[0]):
        out[a] = corner_max(signed, magnitudes, Q[a])
    return out


def staircase(signed, magnitudes):
    """The indexes of the points that can set a bound: a point at least as favourable as another
    in every group (``signed``, ``(k, n)``) and at least as large in magnitude lies in every corner
    the other lies in, so the other never sets a bound. Taken in falling magnitude, a point is kept
    unless a point kept before it is at least as favourable (a point it would be redundant to is
    itself redundant to one kept, or kept)."""
    kept = []
    for i in np.argsort(-magnitudes, kind="stable"):
        if not kept or not np.any(np.all(signed[:, kept] >= signed[:, i:i + 1], axis=0)):
            kept.append(i)
    return np.array(sorted(kept), dtype=np.int64)
