"""Inverse-distance weights of the nearest points (the interpolation of :mod:`lumped.validity`,
which runs with every lumped result that reads its validity): a k-d tree (scipy's ``cKDTree``,
built with the atlas and kept in its on-disk cache) finds the nearest points, a few numpy
operations weigh them. One search costs some 30 us whatever the atlas's size (a linear search
over the 16453-point atlas took 24 ms interpreted, 0.04 ms compiled)."""
import numpy as np


def nearest(tree, z, k):
    """The ``k`` points of ``tree`` (a ``scipy.spatial.cKDTree``) nearest to ``z`` (``(d,)``),
    nearest first: ``(squared distances (k,), indexes (k,))``, an index -1 (distance inf) where the
    tree has fewer than ``k`` points."""
    d, i = tree.query(z, k=k)
    d, i = np.atleast_1d(d), np.atleast_1d(i)
    missing = i >= tree.n
    return np.where(missing, np.inf, d * d), np.where(missing, -1, i)


def weighted(V, d2, idx):
    """Each row of ``V`` (``(m, n)``) at the points ``idx`` weighted by the inverse squared distance
    ``1 / d2``: the estimates, ``(m,) + d2.shape[:-1]``. ``d2``, ``idx``: ``(..., k)``, nearest
    first (:func:`nearest`, :func:`lumped.validity.nearest_others`); an index -1 weighs nothing; an
    exact hit (``d2 = 0`` nearest) is its point's value."""
    d2, idx = np.asarray(d2, dtype=float), np.asarray(idx)
    valid = idx >= 0
    hit = d2[..., 0] == 0.0
    with np.errstate(divide="ignore"):
        w = np.where(valid & ~hit[..., None], 1.0 / np.where(valid, d2, 1.0), 0.0)
    w[..., 0] = np.where(hit, 1.0, w[..., 0])
    vals = V[:, np.where(valid, idx, 0)]  # (m, ..., k)
    return (vals * w).sum(axis=-1) / w.sum(axis=-1)


def spread(V, rows, idx, total):
    """The largest ``|sum of V[rows, i] - total|`` over the points ``idx`` (``-1``: none): how far
    the points an estimate interpolates lie from it."""
    idx = np.asarray(idx)
    idx = idx[idx >= 0]
    if idx.size == 0:
        return 0.0
    return float(np.max(np.abs(V[rows][:, idx].sum(axis=0) - total)))
