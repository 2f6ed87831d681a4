"""The criterion of the validity atlas: which dimensionless groups (:mod:`lumped.groups`) decide each
cause of the FE-lumped difference, and the boundary of the region where it stays within 1 %.

For each cause, every pair and triple of groups is tried: a logistic boundary, quadratic in the
groups' coordinates (:func:`lumped.groups.features`, :func:`lumped.groups.design`), between the
points where the cause is within :data:`THRESHOLD` and those where it is not, fitted on the training
points; the set with the fewest misclassified points in a cross-validation over the training points
decides the cause (a triple only where it beats the best pair by :data:`THIRD_GROUP`). Its
boundary, refitted on all training points, is the criterion; it is validated on the held-out points
(:func:`held_out`: a fixed quarter of the atlas, never used for any fit). The lumped model is
trusted to 1 % where all three boundaries say so; that combined rule is validated the same way,
with the share of held-out points it would trust wrongly.

The result (:func:`fit`) is plain data, written beside the atlas (``criterion.json``) and read by
:mod:`lumped.validity`.
"""
import hashlib
import itertools
import math

import numpy as np

from lumped.atlas_data import decrement_of
from lumped.groups import GROUPS, design, features, score

CAUSES = ("uniformity", "elastic", "recompaction")
THRESHOLD = 0.01
#: Folds of the cross-validation that picks the groups of a cause.
FOLDS = 4
#: L2 weight of the logistic fit (on standardized coordinates).
RIDGE = 1e-2
#: How much fewer misclassified points (a fraction of the training points) a third group must give.
THIRD_GROUP = 0.02


def _hash(row):
    key = f"{row['powder']}|{float(row['T']):.6e}|{float(row['r_m_R0']):.4f}|{float(row['R_c0_R0']):.4f}|" \
          f"{float(row['fraction']):.4f}"
    dec = decrement_of(row)
    if dec != 1.0:  # a damped train's point (the endless train's keep the quarter they had)
        key += f"|{dec:.4f}"
    return int(hashlib.sha256(key.encode()).hexdigest(), 16)


def held_out(row):
    """A fixed quarter of the points (by a hash of their coordinates): never used for a fit."""
    return _hash(row) % 4 == 0


def fold_of(row):
    """The cross-validation fold of a training point (by the same hash: folds as random as the
    held-out points, not neighbours on the grid)."""
    return (_hash(row) // 4) % FOLDS


def row_groups(row, p_m0_star, R0=10e-3):
    """The groups of an atlas row (its coordinates, SI) for its built-in powder."""
    from lumped.atlas_data import row_groups as groups_of
    from lumped.powders import POWDERS

    return groups_of(row, POWDERS[row["powder"]], p_m0_star[row["powder"]], R0)


def pair_design(X, cols):
    """:func:`lumped.groups.design` of the columns ``cols`` of ``X``."""
    return design(*(X[:, i] for i in cols))


def logistic(D, y, iterations=50):
    """Weights ``(mean, scale, w, b)`` of a ridge logistic fit of labels ``y`` (0/1) on ``D``
    (standardized columns; Newton's method on the penalized log-likelihood, which is convex)."""
    mu, sd = D.mean(axis=0), D.std(axis=0)
    sd[sd == 0] = 1.0
    Z = np.column_stack([(D - mu) / sd, np.ones(len(D))])
    pen = np.r_[np.full(D.shape[1], RIDGE), 0.0]
    p = np.zeros(Z.shape[1])
    for _ in range(iterations):
        s = 0.5 * (1.0 + np.tanh(0.5 * (Z @ p)))
        grad = Z.T @ (s - y) + pen * p
        H = (Z * (s * (1.0 - s))[:, None]).T @ Z + np.diag(pen + 1e-12)
        step = np.linalg.solve(H, grad)
        p -= step
        if np.max(np.abs(step)) < 1e-8:
            break
    return mu, sd, p[:-1], float(p[-1])


def predict(model, X, pair):
    """True where the fitted boundary says the cause exceeds the threshold
    (:func:`lumped.groups.score`, the rule the lumped model applies)."""
    mu, sd, w, b = model
    return score({"mean": mu, "scale": sd, "weights": w, "intercept": b}, *(X[:, i] for i in pair)) > 0.0


def _cv_error(X, y, pair, fold):
    wrong = 0
    for k in range(FOLDS):
        tr, te = fold != k, fold == k
        if y[tr].min() == y[tr].max():  # one class only: predict it
            wrong += int(np.sum(y[te] != y[tr][0]))
            continue
        m = logistic(pair_design(X[tr], pair), y[tr])
        wrong += int(np.sum(predict(m, X[te], pair) != y[te]))
    return wrong / len(y)


def fit(rows, p_m0_star):
    """The criterion from the atlas rows (those with the three parts): JSON-able dict (see the module)."""
    names = list(GROUPS)
    X = np.array([[features(row_groups(r, p_m0_star))[k] for k in names] for r in rows])
    test = np.array([held_out(r) for r in rows])
    fold = np.array([fold_of(r) for r in rows])
    out = {"threshold": THRESHOLD, "groups": names, "p_m0_star": dict(p_m0_star), "causes": {},
           "points": {"train": int((~test).sum()), "test": int(test.sum())}}
    over = {}
    for c in CAUSES:
        v = np.array([abs(float(r[f"rel_diff_{c}"])) for r in rows])
        y = (v > THRESHOLD).astype(float)
        ytr, Xtr, ftr = y[~test], X[~test], fold[~test]
        pairs = [p for n in (2, 3) for p in itertools.combinations(range(len(names)), n)]
        cv = {p: _cv_error(Xtr, ytr, p, ftr) for p in pairs}
        best = min((p for p in pairs if len(p) == 2), key=lambda p: (cv[p], p))
        third = min((p for p in pairs if len(p) == 3), key=lambda p: (cv[p], p))
        if cv[third] < cv[best] - THIRD_GROUP:
            best = third
        m = logistic(pair_design(Xtr, best), ytr)
        pred = predict(m, X, best)
        over[c] = pred
        mu, sd, w, b = m
        out["causes"][c] = {
            "groups": [names[i] for i in best], "mean": mu.tolist(), "scale": sd.tolist(),
            "weights": w.tolist(), "intercept": b, "cv_error": cv[best],
            "cv_error_by_set": {", ".join(names[i] for i in p): cv[p] for p in pairs},
            "misclassified_train": float(np.mean(pred[~test] != (y[~test] > 0))),
            "misclassified_test": float(np.mean(pred[test] != (y[test] > 0))),
            "beyond_threshold": int(y.sum())}
    truth = np.array([max(abs(float(r[f"rel_diff_{c}"])) for c in CAUSES) > THRESHOLD for r in rows])
    pred = np.any([over[c] for c in CAUSES], axis=0)
    out["combined"] = {"misclassified_train": float(np.mean(pred[~test] != truth[~test])),
                       "misclassified_test": float(np.mean(pred[test] != truth[test])),
                       "trusted_test": int(np.sum(~truth[test])),
                       "false_trust_test": int(np.sum(~pred[test] & truth[test]))}
    out["envelopes"] = envelopes(rows, p_m0_star)
    return out


#: The share of points an envelope may leave above their bound, cross-validated on the training
#: points when its groups are chosen: half the share allowed on points the atlas never saw (10 %,
#: the issue's mark), for at 10 % the scenes off the grid exceeded it (13 % and 14 % above their
#: uniformity and recompaction bounds; docs/results.md, "A bound per cause").
ENVELOPE_LEVEL = 0.05
#: The magnitudes at which an envelope's region is summarised (its widest corner, :func:`corner`).
ENVELOPE_LEVELS = (0.01, 0.02, 0.05)


#: The bound at which an envelope's tightness (:func:`envelopes`) counts a point without a bound
#: (100 %) and the least bound it counts (0.01 %: below, all are equally tight).
UNBOUNDED, TIGHTEST = 1.0, 1e-4


def _measured(env_of, X, v, where_fit, where_test, cols, dirs):
    """The envelope of the ``where_fit`` points in the groups ``cols`` and ``dirs`` measured on
    the ``where_test`` points: ``(above, unbounded, certified, tightness, bounds)``: the shares
    above their bound (of the bounded ones), without a bound, bounded within :data:`THRESHOLD`,
    the mean ``log10`` of the bound (:data:`UNBOUNDED`, :data:`TIGHTEST`), and the bounds (nan:
    none)."""
    env = env_of(cols, dirs, X[where_fit][:, cols], v[where_fit])
    b = env.at_each(X[where_test][:, cols])
    has = ~np.isnan(b)
    above = float(np.mean(v[where_test][has] > b[has])) if has.any() else math.nan
    tight = float(np.mean(np.log10(np.clip(np.where(has, b, UNBOUNDED), TIGHTEST, None))))
    return above, float(np.mean(~has)), float(np.mean(has & (b <= THRESHOLD))), tight, b


def envelopes(rows, p_m0_star, level=ENVELOPE_LEVEL):
    """Per cause the envelope (:mod:`lumped.envelope`) that bounds its magnitude: of every pair and
    triple of groups and every choice of their directions, the tightest (the least mean ``log10``
    of the bound, in a cross-validation over the training points, the folds of :func:`fold_of`)
    among those whose cross-validated share of points above their bound is at most ``level``;
    then measured on the held-out points (an envelope of the training points): the share above
    their bound, without one, and its 1 % classification (certified within 1 % against measured
    within 1 %: misclassified, and trusted wrongly). JSON-able dict."""
    from lumped.envelope import envelope

    names = list(GROUPS)
    X = np.array([[features(row_groups(r, p_m0_star))[k] for k in names] for r in rows])
    test = np.array([held_out(r) for r in rows])
    fold = np.array([fold_of(r) for r in rows])
    finite_cols = [i for i in range(len(names)) if np.all(np.isfinite(X[:, i]))]
    out = {}

    def env_of(cols, dirs, P, m):
        return envelope([names[i] for i in cols], dirs, P, m)

    for c in CAUSES:
        v = np.array([abs(float(r[f"rel_diff_{c}"])) for r in rows])
        best = None
        for cols in (list(p) for n in (2, 3) for p in itertools.combinations(finite_cols, n)):
            for dirs in itertools.product((1.0, -1.0), repeat=len(cols)):
                cv = np.array([_measured(env_of, X, v, ~test & (fold != f), ~test & (fold == f), cols,
                                         dirs)[:4] for f in range(FOLDS)])
                above, tight = float(np.nanmean(cv[:, 0])), float(cv[:, 3].mean())
                if above <= level and (best is None or (tight, above) < (best[0], best[1])):
                    best = (tight, above, float(cv[:, 2].mean()), cols, dirs)
        if best is None:
            out[c] = None
            continue
        tight, above, certified, cols, dirs = best
        t_above, t_unbounded, t_certified, _, b = _measured(env_of, X, v, ~test, test, cols, dirs)
        said, truth = b <= THRESHOLD, v[test] <= THRESHOLD  # nan (no bound): not certified
        full = env_of(cols, dirs, X[:, cols], v)
        out[c] = {"groups": [names[i] for i in cols], "directions": list(dirs), "level": level,
                  "cv_above": above, "cv_certified": certified, "cv_mean_log10_bound": tight,
                  "test_above": t_above, "test_unbounded": t_unbounded, "test_certified": t_certified,
                  "test_misclassified": float(np.mean(said != truth)),
                  "test_false_trust": int(np.sum(said & ~truth)), "test_points": int(test.sum()),
                  "corners": {f"{x:g}": corner(full, X[:, cols], x) for x in ENVELOPE_LEVELS}}
    return out


def corner(env, P, x):
    """The widest corner of an envelope's region within ``x``: of the points ``P`` (coordinates in
    its groups) whose bound is at most ``x``, the one whose favourable corner (every point at least
    as favourable in each group) holds the most points; ``{"at": its coordinates, "points": how
    many}``, or None where no point is bounded within ``x``."""
    b = env.at_each(P)
    d = np.asarray(env.directions)
    inside = [i for i in np.flatnonzero(b <= x)]
    if not inside:
        return None
    counts = [int(np.all(P * d >= P[i] * d, axis=1).sum()) for i in inside]
    k = int(np.argmax(counts))
    return {"at": P[inside[k]].tolist(), "points": counts[k]}


def interpolation(rows, prov, crit):
    """How well :func:`lumped.validity.validity` estimates each part at the held-out points from an
    atlas of the training points alone: the share of held-out points it places in the atlas, the
    median and 90th percentile of ``|estimate - measured|`` per cause there, and how many of them it
    puts on the wrong side of :data:`THRESHOLD` (per cause, and for all three within it); and the
    calibration of ``spread`` into an interval (``interval``, :func:`conformal_factor`: the factor on
    the nearest points' spread that covers :data:`INTERVAL_LEVEL` of the held-out totals)."""
    from lumped.validity import build, validity

    from .study import row_scene

    train = [r for r in rows if not held_out(r)]
    atlas = build(prov, train, crit)
    err = {c: [] for c in CAUSES}
    wrong = dict.fromkeys(CAUSES, 0)
    wrong_all = false_trust = n_in = n = 0
    ratios = []
    for r in rows:
        if not held_out(r):
            continue
        n += 1
        v = validity(row_scene(r), atlas=atlas)
        if not v.in_domain:
            continue
        n_in += 1
        measured = {c: float(r[f"rel_diff_{c}"]) for c in CAUSES}
        miss = abs(v.expected_rel_error - sum(measured.values()))
        ratios.append(miss / v.spread if v.spread > 0 else (0.0 if miss == 0 else math.inf))
        for c in CAUSES:
            err[c].append(abs(v.by_cause[c] - measured[c]))
            wrong[c] += (abs(v.by_cause[c]) > THRESHOLD) != (abs(measured[c]) > THRESHOLD)
        said = max(abs(x) for x in v.by_cause.values()) > THRESHOLD
        truth = max(abs(x) for x in measured.values()) > THRESHOLD
        wrong_all += said != truth
        false_trust += truth and not said
    out = {"held_out": n, "in_domain": n_in, "misclassified": wrong_all / max(n_in, 1),
           "false_trust": false_trust}
    for c in CAUSES:
        e = np.array(err[c]) if err[c] else np.array([math.nan])
        out[c] = {"median": float(np.median(e)), "p90": float(np.percentile(e, 90)),
                  "misclassified": wrong[c] / max(n_in, 1)}
    factor = conformal_factor(ratios, INTERVAL_LEVEL)
    # too few held-out points to promise the level (a small map): no interval, the bare spread
    out["interval"] = None if not math.isfinite(factor) else {
        "level": INTERVAL_LEVEL, "factor": factor, "calibration_points": len(ratios),
        "what": "spread = factor x the largest |total - estimate| of the atlas points interpolated; factor: "
                "split-conformal on the held-out quarter (an atlas of the other three)"}
    return out


#: The weights :func:`metric` tries for each group (a ladder of factors of about sqrt(2)).
METRIC_LEVELS = (0.25, 0.35, 0.5, 0.7, 1.0, 1.4, 2.0, 2.8, 4.0, 5.6, 8.0)
#: Sweeps of :func:`metric`'s search over the groups (the second one changed nothing on the shipped
#: atlas).
METRIC_SWEEPS = 2


def metric(rows, prov, crit):
    """The weights of the groups in the validity's distance (``metric``, read by
    :func:`lumped.validity.metric_weights`): each group's standardized coordinate is multiplied by
    its weight before the nearest points are searched and weighted. Chosen on the training points
    alone (the held-out quarter, :func:`held_out`, stays unseen: it calibrates the interval after
    this, :func:`interpolation`): starting from 1 everywhere, one group at a time, in turn, the
    weight of :data:`METRIC_LEVELS` that gives the smallest 90th percentile of the leave-one-out
    miss of the total over the training points (:func:`lumped.validity.leave_one_out`, each point
    predicted by its :data:`lumped.validity.NEIGHBOURS` nearest others), :data:`METRIC_SWEEPS`
    sweeps. A group along which the parts vary fastest gets the larger weight: its neighbours
    count as farther. None where a powder has at most twice ``NEIGHBOURS`` training points."""
    from lumped.validity import NEIGHBOURS, build, leave_one_out, nearest_others

    train = [r for r in rows if not held_out(r)]
    # the metric's own choice: unweighted; the envelopes (their staircases) are not needed for it
    atlas = build(prov, train, {k: v for k, v in crit.items() if k not in ("metric", "envelopes")})
    if any(len(z) <= 2 * NEIGHBOURS for z in atlas.points.values()):  # too few for a leave-one-out
        return None
    z_of = {p: atlas.points[p] for p in atlas.powders}

    def p90(w):
        miss = np.concatenate([leave_one_out(*nearest_others(z * w), atlas.values[p])
                               for p, z in z_of.items()])
        return float(np.percentile(miss, 90))

    w = np.ones(len(GROUPS))
    start = best = p90(w)
    for _ in range(METRIC_SWEEPS):
        for j in range(len(GROUPS)):
            for level in METRIC_LEVELS:
                trial = w.copy()
                trial[j] = level
                f = p90(trial)
                if f < best:
                    best, w = f, trial
    return {"weights": dict(zip(GROUPS, map(float, w), strict=True)),
            "loo_p90_train": {"unweighted": start, "weighted": best},
            "what": "weights of the groups' standardized coordinates in the interpolation's distance, chosen "
                    "on the training points by the 90th percentile of the leave-one-out miss of the total"}


#: The coverage the validity's ``spread`` is calibrated to (:func:`conformal_factor`).
INTERVAL_LEVEL = 0.9


def conformal_factor(ratios, level=INTERVAL_LEVEL):
    """Split conformal calibration of an interval ``factor x width``: ``ratios`` the calibration
    points' ``|estimate - measured| / width``; the factor is their ``ceil((n + 1) level)``-th
    smallest (the finite-sample rule: a new point from the same distribution lies within
    ``factor x width`` with probability at least ``level``); inf where there are too few points
    (``n < 1 / (1 - level) - 1``)."""
    r = np.sort(np.asarray(ratios, dtype=float))
    k = math.ceil((len(r) + 1) * level)
    if k > len(r) or k < 1:
        return math.inf
    return float(r[k - 1])


def finite(x):
    return isinstance(x, (int, float)) and math.isfinite(x)
