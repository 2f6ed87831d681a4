"""The validity's surrogate chosen by measurement (issue 28): the shipped estimate (inverse-distance
weights of the 4 nearest atlas points, :mod:`lumped.nearest`) against scipy's ``RBFInterpolator``
(linear and thin-plate kernels, exact and smoothed) and scikit-learn's ``GaussianProcessRegressor``
(an anisotropic Matern kernel with a noise term, fitted per powder and cause; scikit-learn is not a
project dependency: ``pip install scikit-learn`` to run that part), all in the atlas's own
coordinates (the seven groups of :mod:`lumped.groups`, standardized over the atlas and weighted by
the shipped criterion's ``metric``, as :func:`lumped.validity.build` makes them), per powder, on
the shipped atlas alone (no FE run):

1. leave-one-out over the grid's points: each point predicted from all the others of its powder;
2. the atlas's own held-out points (:func:`comparisons.atlas.criterion.held_out`: a fixed quarter,
   never used for a fit) predicted from the other three quarters (the GP's hyperparameters fitted on
   those too);
   and, where ``benchmarks/data/heldout_points.csv`` exists (``benchmarks/heldout_points.py``), the
   held-out scenes off the grid predicted from the whole atlas;
3. the cost of one estimate (one scene, the three parts): the best of repeated calls in this process,
   against the shipped estimate (a k-d tree search, lumped.nearest); and
   ``lumped.validity.validity`` end to end.

Errors are ``|estimate - measured|`` of each part and of their sum (the ``expected_rel_error``), as
the median and the 90th percentile, with the share of points put on the wrong side of 1 % (the sum,
the criterion's threshold); an interval where the method has one: the shipped ``spread`` and the
GP's 90 % interval (1.645 standard deviations of the sum), with its coverage of the measured sum.

Run: python benchmarks/bench_surrogate.py [--skip gp,rbf,loo] [--repeats 2000] (``loo``: no
leave-one-out but the shipped estimate's: an exact RBF refitted per point takes hours on the
atlas's 14011 points)
"""
import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from comparisons.atlas.criterion import held_out  # noqa: E402
from lumped.atlas_data import read, row_groups  # noqa: E402
from lumped.groups import GROUPS, features  # noqa: E402
from lumped.nearest import nearest, spread, weighted  # noqa: E402
from lumped.powders import powder_from_dict  # noqa: E402
from lumped.validity import ALL_ROWS, CAUSES, DATA, NEIGHBOURS, SPREAD_NEIGHBOURS, load, metric_weights  # noqa: E402

THRESHOLD = 0.01


def atlas_arrays():
    """Per powder: ``(F (n, 6) group coordinates, V (3, n) parts, held (n,) bool)`` of the shipped
    atlas, and its provenance."""
    data = read(DATA)
    prov, crit = data.provenance, data.criterion
    R0 = float(prov.get("R0", 10e-3))
    out = {}
    for name, d in prov["powders"].items():
        pw = powder_from_dict(d)
        mine = [r for r in data.rows if r["powder"] == name]
        g_of = [row_groups(r, pw, crit["p_m0_star"][name], R0) for r in mine]
        F = np.array([[features(g)[k] for k in GROUPS] for g in g_of])
        V = np.array([[float(r[f"rel_diff_{c}"]) for r in mine] for c in CAUSES])
        out[name] = (F, V, np.array([held_out(r) for r in mine]))
    return out


#: The shipped criterion's weights of the groups in the distance (:func:`lumped.validity.metric_weights`).
WEIGHTS = metric_weights(read(DATA).criterion)


def standardize(fit_F, *others):
    """Coordinates standardized by the mean and deviation of ``fit_F`` (all powders' training
    points) and weighted by the shipped metric (:data:`WEIGHTS`), as :func:`lumped.validity.build`
    makes them: every method is measured in the shipped estimate's coordinates."""
    mean, scale = fit_F.mean(axis=0), fit_F.std(axis=0)
    scale[scale == 0] = 1.0
    scale = scale / WEIGHTS
    return [(x - mean) / scale for x in (fit_F, *others)]


# -- the methods: fit(P (n, d), V (3, n)) -> predict(Z (m, d)) -> (estimates (3, m), interval (m,) or None)

def fit_idw(P, V):
    from scipy.spatial import cKDTree

    tree, V = cKDTree(P), np.ascontiguousarray(V)

    def predict(Z):
        est = np.empty((V.shape[0], len(Z)))
        width = np.empty(len(Z))
        for i, z in enumerate(Z):
            # the estimate of the 4 nearest, the spread over more, as lumped.validity
            d2, idx = nearest(tree, z, SPREAD_NEIGHBOURS)
            e = weighted(V, d2[:NEIGHBOURS], idx[:NEIGHBOURS])
            est[:, i] = e
            width[i] = spread(V, ALL_ROWS, idx, float(e.sum()))
        return est, width

    return predict


def rbf(kernel, smoothing=0.0, neighbors=None):
    def fit(P, V):
        from scipy.interpolate import RBFInterpolator

        f = RBFInterpolator(P, V.T, kernel=kernel, smoothing=smoothing, neighbors=neighbors)

        def predict(Z):
            return f(Z).T, None

        predict.model = f
        return predict

    return fit


def fit_gp(P, V, restarts=0):
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel

    models = []
    for y in V:
        k = (ConstantKernel(1.0, (1e-3, 1e3)) * Matern(np.ones(P.shape[1]), (1e-2, 1e3), nu=1.5)
             + WhiteKernel(1e-4, (1e-10, 1.0)))  # on the normalized values
        gp = GaussianProcessRegressor(k, normalize_y=True, n_restarts_optimizer=restarts, random_state=0)
        models.append(gp.fit(P, y))

    def predict(Z):
        mu, sd = zip(*(m.predict(Z, return_std=True) for m in models), strict=True)
        # the sum's 90 % interval, the parts taken as independent
        return np.array(mu), 1.645 * np.sqrt(np.sum(np.square(sd), axis=0))

    predict.models = models
    return predict


METHODS = {"IDW, 4 nearest (shipped)": fit_idw,
           "RBF linear": rbf("linear"),
           "RBF thin-plate": rbf("thin_plate_spline"),
           "RBF thin-plate, smoothed 1e-3": rbf("thin_plate_spline", smoothing=1e-3),
           "RBF linear, 30 neighbours": rbf("linear", neighbors=30),
           "GP (Matern 3/2 + noise)": fit_gp}


def scores(est, V, width=None):
    """Median and 90th percentile of ``|est - V|`` per part and of the sum, the share on the wrong
    side of 1 % (the sum), and the interval's coverage of the measured sum."""
    out = {}
    for j, c in enumerate(CAUSES):
        e = np.abs(est[j] - V[j])
        out[c] = (float(np.median(e)), float(np.percentile(e, 90)))
    s, m = est.sum(axis=0), V.sum(axis=0)
    e = np.abs(s - m)
    out["total"] = (float(np.median(e)), float(np.percentile(e, 90)))
    out["wrong_side"] = float(np.mean((np.abs(s) > THRESHOLD) != (np.abs(m) > THRESHOLD)))
    out["coverage"] = None if width is None else float(np.mean(e <= width))
    return out


def leave_one_out(arrays, method, fast_gp=None):
    """Each point predicted from the other points of its powder (the standardization of the whole
    atlas). The GP: its hyperparameters fitted once on all the points of the powder (``fast_gp``),
    then each point predicted by the exact leave-one-out formula of a GP with fixed hyperparameters
    (the mean ``y_i - [K^-1 y]_i / [K^-1]_ii``, the variance ``1 / [K^-1]_ii``)."""
    allF = np.vstack([F for F, _, _ in arrays.values()])
    est, meas, widths = [], [], []
    for F, V, _ in arrays.values():
        _, Z = standardize(allF, F)
        if fast_gp is not None:
            e, w = gp_loo(Z, V)
        else:
            e, w = np.empty_like(V), np.empty(V.shape[1])
            for i in range(len(Z)):
                keep = np.arange(len(Z)) != i
                ei, wi = method(Z[keep], V[:, keep])(Z[i:i + 1])
                e[:, i] = ei[:, 0]
                w[i] = np.nan if wi is None else wi[0]
        est.append(e)
        meas.append(V)
        widths.append(w)
    w = np.concatenate(widths)
    return scores(np.hstack(est), np.hstack(meas), None if np.isnan(w).all() else w)


def gp_loo(Z, V):
    """The exact leave-one-out of a GP fitted on all of ``Z`` (hyperparameters then fixed)."""
    predict = fit_gp(Z, V)
    est, var = np.empty_like(V), np.zeros(V.shape[1])
    for j, m in enumerate(predict.models):
        K = m.kernel_(Z)
        Kinv = np.linalg.inv(K)
        y = (V[j] - m._y_train_mean) / m._y_train_std
        alpha = Kinv @ y
        d = np.diag(Kinv)
        est[j] = (y - alpha / d) * m._y_train_std + m._y_train_mean
        var += (1.0 / d) * m._y_train_std ** 2
    return est, 1.645 * np.sqrt(var)


def held_out_test(arrays, method):
    """The held-out quarter predicted from the other three (standardized over those)."""
    trainF = np.vstack([F[~h] for F, _, h in arrays.values()])
    est, meas, widths = [], [], []
    for F, V, h in arrays.values():
        _, P, Z = standardize(trainF, F[~h], F[h])
        e, w = method(P, V[:, ~h])(Z)
        est.append(e)
        meas.append(V[:, h])
        widths.append(np.full(h.sum(), np.nan) if w is None else w)
    w = np.concatenate(widths)
    return scores(np.hstack(est), np.hstack(meas), None if np.isnan(w).all() else w)


HELD_OUT_CSV = ROOT / "benchmarks" / "data" / "heldout_points.csv"


def offgrid_arrays(path=HELD_OUT_CSV):
    """Per powder ``(F, V)`` of the held-out scenes off the grid run as atlas points
    (``benchmarks/heldout_points.py``; None where that file is missing)."""
    import csv

    if not Path(path).exists():
        return None
    data = read(DATA)
    prov, crit = data.provenance, data.criterion
    R0 = float(prov.get("R0", 10e-3))
    with open(path, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["status"] == "ok"]
    out = {}
    for name, d in prov["powders"].items():
        pw = powder_from_dict(d)
        mine = [r for r in rows if r["powder"] == name]
        F = np.array([[features(row_groups(r, pw, crit["p_m0_star"][name], R0))[k] for k in GROUPS]
                      for r in mine])
        out[name] = (F, np.array([[float(r[f"rel_diff_{c}"]) for r in mine] for c in CAUSES]))
    return out


def offgrid_test(arrays, off, method):
    """The held-out scenes off the grid predicted from the whole atlas (standardized over it)."""
    allF = np.vstack([F for F, _, _ in arrays.values()])
    est, meas, widths = [], [], []
    for name, (F, V, _) in arrays.items():
        Fo, Vo = off[name]
        _, P, Z = standardize(allF, F, Fo)
        e, w = method(P, V)(Z)
        est.append(e)
        meas.append(Vo)
        widths.append(np.full(len(Z), np.nan) if w is None else w)
    w = np.concatenate(widths)
    return scores(np.hstack(est), np.hstack(meas), None if np.isnan(w).all() else w)


def calibrated_spread(arrays, off, levels=(0.9, 0.95)):
    """The shipped ``spread`` made an interval of stated coverage (split conformal): the ratios
    ``|estimate - measured| / spread`` of the total at the held-out quarter (from an atlas of the
    other three), their quantile at each level the factor; ``[(level, factor, coverage off the
    grid of factor x spread from the whole atlas)]``."""
    trainF = np.vstack([F[~h] for F, _, h in arrays.values()])
    allF = np.vstack([F for F, _, _ in arrays.values()])
    r_cal, r_off = [], []
    for name, (F, V, h) in arrays.items():
        _, P, Z = standardize(trainF, F[~h], F[h])
        e, w = fit_idw(P, V[:, ~h])(Z)
        r_cal += list(np.abs(e.sum(axis=0) - V[:, h].sum(axis=0)) / np.maximum(w, 1e-12))
        Fo, Vo = off[name]
        _, P, Z = standardize(allF, F, Fo)
        e, w = fit_idw(P, V)(Z)
        r_off += list(np.abs(e.sum(axis=0) - Vo.sum(axis=0)) / np.maximum(w, 1e-12))
    out = []
    for q in levels:
        c = float(np.quantile(r_cal, q))
        out.append((q, c, float(np.mean(np.array(r_off) <= c))))
    return out


def cost(arrays, method, repeats):
    """The best time of one estimate (one point, the three parts) of a method fitted on a powder."""
    F, V, _ = next(iter(arrays.values()))
    _, Z = standardize(np.vstack([a[0] for a in arrays.values()]), F)
    predict = method(Z, V)
    zz = ((Z[0] + Z[1]) / 2)[None, :]
    return best_time(lambda: predict(zz), repeats)


def best_time(call, repeats):
    """The best of ``repeats`` timings of ``call()`` (after one call not timed)."""
    call()
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        call()
        best = min(best, time.perf_counter() - t0)
    return best


def validity_call(repeats):
    """``lumped.validity.validity`` of the default scene, end to end (the shipped estimate)."""
    from lumped.scene import load_scene
    from lumped.validity import load, validity

    scene = load_scene(ROOT / "scenes" / "default.toml")
    load()
    return best_time(lambda: validity(scene), repeats)


def fmt(s):
    part = "  ".join(f"{100 * s[c][0]:.2f}/{100 * s[c][1]:.2f}" for c in (*CAUSES, "total"))
    cov = "-" if s["coverage"] is None else f"{100 * s['coverage']:.0f} %"
    return f"{part}  {100 * s['wrong_side']:5.1f} %  {cov:>5s}"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skip", default="",
                    help="what to skip: gp, rbf (methods), loo (the others' leave-one-out)")
    ap.add_argument("--repeats", type=int, default=2000)
    args = ap.parse_args(argv)
    skip = set(args.skip.split(","))
    methods = {k: f for k, f in METHODS.items()
               if not ("gp" in skip and k.startswith("GP")) and not ("rbf" in skip and k.startswith("RBF"))}
    arrays = atlas_arrays()
    off = offgrid_arrays()
    n_off = 0 if off is None else sum(V.shape[1] for _, V in off.values())
    n = sum(V.shape[1] for _, V, _ in arrays.values())
    nh = sum(int(h.sum()) for _, _, h in arrays.values())
    print(f"the shipped atlas: {n} points ({', '.join(arrays)}), {nh} held out; coordinates: the six groups, "
          "standardized")
    head = ("  errors in %, median/90th percentile: uniformity  elastic  recompaction  total;  total on the "
            "wrong side of 1 %;  the interval's coverage")
    base = None
    for name, f in methods.items():
        c0 = time.process_time()
        loo = (None if "loo" in skip and name != next(iter(methods)) else
               leave_one_out(arrays, f, fast_gp=True if name.startswith("GP") else None))
        t_loo = time.process_time() - c0
        c0 = time.process_time()
        test = held_out_test(arrays, f)
        t_test = time.process_time() - c0
        off_s = None if off is None else offgrid_test(arrays, off, f)
        t1 = cost(arrays, f, args.repeats if not name.startswith("GP") else max(20, args.repeats // 20))
        base = t1 if base is None else base
        print(f"{name}")
        if name == next(iter(methods)):
            print(head)
        if loo is not None:
            print(f"  leave-one-out ({n}):  {fmt(loo)}   ({t_loo:.1f} s CPU)")
        print(f"  held-out ({nh}):      {fmt(test)}   ({t_test:.1f} s CPU)")
        if off_s is not None:
            print(f"  off the grid ({n_off}):   {fmt(off_s)}")
        print(f"  one estimate: {1e3 * t1:.4f} ms (x{t1 / base:.1f} the shipped one)")
    if off is not None:
        at = load()
        print(f"the shipped interval: {at.spread_level} x{at.spread_factor:.3f} on the spread over the "
              f"{SPREAD_NEIGHBOURS} nearest points (criterion.json, interpolation.interval)")
        for q, c, cov in calibrated_spread(arrays, off):
            print(f"the shipped spread calibrated on the held-out quarter at {100 * q:.0f} %: x{c:.2f}; it "
                  f"covers {100 * cov:.1f} % of the {n_off} scenes off the grid")
    t_v = validity_call(args.repeats)
    print(f"lumped.validity.validity, end to end (default scene, shipped estimate): {1e3 * t_v:.4f} ms")


if __name__ == "__main__":
    main()
