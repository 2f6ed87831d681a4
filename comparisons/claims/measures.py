"""Plain measures of a curve that the claims' verdicts are decided by.

A :class:`Curve` is one model's numbers along one of the paper's curves, each value with its
numerical error (the FE: the change between its two meshes; the lumped model: between two
integration tolerances) and the values of the cruder computation (``y_alt``), from which the
error of a derived number (an extremum's location, an exponent) is measured the same way: the
number from ``y`` against the number from ``y_alt``.

- :func:`peak`: the extremum, its location (vertex of the parabola through the discrete extremum
  and its neighbours) with an uncertainty (sampling: 3-point against 5-point vertex; numerical:
  ``y`` against ``y_alt``), and the points that could be the extremum within the errors;
- :func:`rises`: where a curve that should fall rises beyond the errors;
- :func:`power_fit`: an exponent fitted in log-log with its uncertainty;
- :func:`distance`: how far two curves lie apart on their common abscissas, beyond the errors.
"""
import math
from dataclasses import dataclass, replace

import numpy as np


@dataclass(frozen=True)
class Curve:
    """``x`` (SI, increasing), ``y`` (nan: no value), ``err`` (absolute numerical error of ``y``),
    ``y_alt`` (the cruder computation's values, or None), ``flags`` (per point: ``""`` or what
    the point is, e.g. ``"refused"``, ``"recompacting"``, ``"creep"``), ``log``: whether the
    abscissa is naturally logarithmic (periods)."""

    x: np.ndarray
    y: np.ndarray
    err: np.ndarray
    y_alt: np.ndarray | None = None
    flags: tuple = ()
    log: bool = False

    def __post_init__(self):
        for name in ("x", "y", "err"):
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=float))
        if self.y_alt is not None:
            object.__setattr__(self, "y_alt", np.asarray(self.y_alt, dtype=float))
        if not self.flags:
            object.__setattr__(self, "flags", ("",) * self.x.size)

    def valid(self):
        """The curve at its points with a value (and a finite error)."""
        ok = np.isfinite(self.y) & np.isfinite(self.err)
        return Curve(self.x[ok], self.y[ok], self.err[ok], None if self.y_alt is None else self.y_alt[ok],
                     tuple(f for f, k in zip(self.flags, ok, strict=True) if k), self.log)

    def alt(self):
        """The curve of the cruder computation (None without one)."""
        if self.y_alt is None:
            return None
        return replace(self, y=self.y_alt, y_alt=None)

    def at(self, x):
        """``(y, err)`` at the grid point nearest ``x``."""
        k = int(np.argmin(np.abs(self.x - x)))
        return float(self.y[k]), float(self.err[k])

    def scaled(self, factor):
        """The curve with its abscissa divided by ``factor``."""
        return replace(self, x=self.x / factor)


@dataclass(frozen=True)
class Peak:
    """An extremum: ``x`` (vertex), ``y`` (the extreme grid value), ``index``; ``u``: the location's
    uncertainty (sampling plus numerical); ``x_lo``, ``x_hi``: the grid points that could be the
    extremum within the errors, widened by ``u`` about ``x``; ``interior``: the extremum exceeds
    both ends of the curve beyond the errors; ``rise_left``, ``rise_right``: how far it exceeds the
    first and last points (signed towards the extremum), ``tol_left``, ``tol_right``: their errors."""

    x: float
    y: float
    index: int
    u: float
    x_lo: float
    x_hi: float
    interior: bool
    rise_left: float
    rise_right: float
    tol_left: float
    tol_right: float


def _vertex(x, y, k, half, log):
    """Abscissa of the extremum of the least-squares parabola through the points ``k - half ..
    k + half`` (in ``log x`` if ``log``); None if there are too few points or no curvature."""
    lo, hi = k - half, k + half + 1
    if lo < 0 or hi > x.size:
        return None
    xs = np.log(x[lo:hi]) if log else x[lo:hi]
    a, b, _ = np.polyfit(xs - xs[half], y[lo:hi], 2)
    if a == 0:
        return None
    v = -b / (2 * a) + xs[half]
    v = min(max(v, xs[0]), xs[-1])
    return float(math.exp(v) if log else v)


def _locate(c, k):
    """Vertex location at index ``k`` and its sampling uncertainty (3-point against 5-point)."""
    v3 = _vertex(c.x, c.y, k, 1, c.log)
    if v3 is None:
        return float(c.x[k]), 0.0
    v5 = _vertex(c.x, c.y, k, 2, c.log)
    return v3, (abs(v3 - v5) if v5 is not None else 0.5 * min(c.x[k + 1] - c.x[k], c.x[k] - c.x[k - 1]))


def peak(curve, kind="max"):
    """The extremum of ``curve`` (``kind``: ``"max"`` or ``"min"``); None with fewer than 3 points.
    Its location's uncertainty: the sampling one (:func:`_locate`) plus the change of the location
    in the cruder computation (``y_alt``)."""
    c = curve.valid()
    if c.x.size < 3:
        return None
    sign = 1.0 if kind == "max" else -1.0
    s = replace(c, y=sign * c.y, y_alt=None if c.y_alt is None else sign * c.y_alt)
    k = int(np.argmax(s.y))
    x, u = _locate(s, k)
    alt = s.alt()
    if alt is not None:
        ka = int(np.argmax(alt.y))
        u += abs(_locate(alt, ka)[0] - x)
    could = s.y + s.err >= s.y[k] - s.err[k]
    xs = s.x[could]
    rl, rr = s.y[k] - s.y[0], s.y[k] - s.y[-1]
    tl, tr = s.err[k] + s.err[0], s.err[k] + s.err[-1]
    return Peak(x=x, y=float(c.y[k]), index=k, u=u, x_lo=float(min(xs.min(), x - u)),
                x_hi=float(max(xs.max(), x + u)), interior=bool(0 < k < s.x.size - 1 and rl > tl and rr > tr),
                rise_left=float(rl), rise_right=float(rr), tol_left=float(tl), tol_right=float(tr))


def rises(x, y, err):
    """The steps ``(x_i, x_{i+1}, rise)`` along which ``y`` rises by more than the two errors
    together (a curve that should fall does not); nan values are skipped."""
    x, y, err = (np.asarray(a, dtype=float) for a in (x, y, err))
    ok = np.isfinite(y)
    x, y, err = x[ok], y[ok], err[ok]
    return [(float(x[i]), float(x[i + 1]), float(y[i + 1] - y[i])) for i in range(y.size - 1)
            if y[i + 1] - y[i] > err[i] + err[i + 1]]


@dataclass(frozen=True)
class Fit:
    """``y ~ A x^n``: ``n`` with its uncertainty ``sigma`` (standard), ``points`` used."""

    n: float
    sigma: float
    points: int


def power_fit(x, y, y_err, y_alt=None):
    """The exponent of ``y ~ A x^n`` fitted in log-log (least squares), with ``sigma``: the
    standard error from the scatter about the line (more than two points), plus the propagated
    errors of ``y`` (``y_err``, relative in log), plus the change of ``n`` fitted to ``y_alt``
    (the cruder computation) if given. None with fewer than two positive points."""
    x, y, e = (np.asarray(a, dtype=float) for a in (x, y, y_err))
    ok = (x > 0) & (y > 0) & np.isfinite(y)
    if ok.sum() < 2:
        return None
    lx, ly, le = np.log(x[ok]), np.log(y[ok]), e[ok] / y[ok]
    n, _ = np.polyfit(lx, ly, 1)
    sxx = float(np.sum((lx - lx.mean()) ** 2))
    prop = math.sqrt(float(np.sum(((lx - lx.mean()) / sxx) ** 2 * le ** 2)))
    scatter = 0.0
    if ok.sum() > 2:
        res = ly - np.polyval(np.polyfit(lx, ly, 1), lx)
        scatter = math.sqrt(float(np.sum(res ** 2)) / (ok.sum() - 2) / sxx)
    change = 0.0
    if y_alt is not None:
        alt = power_fit(x, y_alt, np.zeros_like(x))
        change = abs(alt.n - n) if alt is not None else 0.0
    return Fit(float(n), math.sqrt(prop ** 2 + scatter ** 2) + change, int(ok.sum()))


@dataclass(frozen=True)
class Distance:
    """How far two curves lie apart where their abscissas overlap: ``max_diff`` (the largest
    ``|y_a - y_b|``), ``tol`` (the errors there: both curves' and the interpolation's), ``excess``
    (the largest difference beyond its own tolerance; <= 0: they coincide within the errors),
    ``points`` compared, ``x_lo``, ``x_hi`` the overlap."""

    max_diff: float
    tol: float
    excess: float
    points: int
    x_lo: float
    x_hi: float


def _interp(c, x):
    """``(y, err)`` of curve ``c`` at ``x`` (inside its range): PCHIP in ``log x`` (or ``x``); the
    interpolation's error is taken as its difference from linear interpolation."""
    from scipy.interpolate import PchipInterpolator

    t = np.log(c.x) if c.log else c.x
    tx = np.log(x) if c.log else x
    y = PchipInterpolator(t, c.y)(tx) if c.x.size > 2 else np.interp(tx, t, c.y)
    lin = np.interp(tx, t, c.y)
    return y, np.interp(tx, t, c.err) + np.abs(y - lin)


def distance(a, b):
    """:class:`Distance` of curves ``a`` and ``b`` (their abscissas already rescaled as the claim
    needs): each curve's points inside the other's range, against the other interpolated there
    (exact where the abscissas coincide). None if they do not overlap in two points."""
    a, b = a.valid(), b.valid()
    if a.x.size < 2 or b.x.size < 2:
        return None
    lo, hi = max(a.x.min(), b.x.min()), min(a.x.max(), b.x.max())
    diffs, tols = [], []
    for p, q in ((a, b), (b, a)):
        inside = (p.x >= lo * (1 - 1e-9)) & (p.x <= hi * (1 + 1e-9))
        if not inside.any():
            continue
        xq = np.clip(p.x[inside], q.x.min(), q.x.max())
        yq, eq = _interp(q, xq)
        diffs.append(np.abs(p.y[inside] - yq))
        tols.append(p.err[inside] + eq)
    if not diffs or sum(d.size for d in diffs) < 2:
        return None
    d, t = np.concatenate(diffs), np.concatenate(tols)
    k = int(np.argmax(d))
    return Distance(float(d[k]), float(t[k]), float(np.max(d - t)), int(d.size), float(lo), float(hi))
