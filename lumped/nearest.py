"""Inverse-distance weights of the nearest points, compiled (the interpolation of
:mod:`lumped.validity`, which runs with every lumped result that reads its validity)."""
import numpy as np

from base.compiled import njit


@njit(cache=True, error_model="numpy")
def weighted_nearest(P, V, z, k, weighed):
    """The ``k`` points of ``P`` (``(n, d)``) nearest to ``z`` (``(d,)``), nearest first: each row
    of ``V`` (``(m, n)``) at the ``weighed`` (<= ``k``) nearest of them, weighted by the inverse
    squared distance (an exact hit: its value); returns ``(estimates (m,), squared distance of the
    nearest, indexes of the k nearest (k,))`` (an index -1 where ``P`` has fewer than ``k``
    points). One search gives the estimate and the points its spread runs over."""
    n, d = P.shape
    bd = np.full(k, np.inf)
    bi = np.full(k, -1, dtype=np.int64)
    for i in range(n):
        s = 0.0
        for q in range(d):
            s += (P[i, q] - z[q]) ** 2
        if s < bd[k - 1]:
            p = k - 1
            while p > 0 and bd[p - 1] > s:
                bd[p] = bd[p - 1]
                bi[p] = bi[p - 1]
                p -= 1
            bd[p] = s
            bi[p] = i
    m = V.shape[0]
    est = np.zeros(m)
    if bd[0] == 0.0:
        for j in range(m):
            est[j] = V[j, bi[0]]
        return est, 0.0, bi
    w_sum = 0.0
    for p in range(min(weighed, k)):
        if np.isfinite(bd[p]):
            w = 1.0 / bd[p]
            w_sum += w
            for j in range(m):
                est[j] += w * V[j, bi[p]]
    for j in range(m):
        est[j] /= w_sum
    return est, bd[0], bi


@njit(cache=True, error_model="numpy")
def spread(V, rows, idx, total):
    """The largest ``|sum of V[rows, i] - total|`` over the points ``idx`` (``-1``: none): how far
    the points an estimate interpolates lie from it."""
    out = 0.0
    for i in idx:
        if i < 0:
            continue
        s = 0.0
        for j in rows:
            s += V[j, i]
        out = max(out, abs(s - total))
    return out
