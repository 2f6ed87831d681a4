"""The paper's qualitative conclusions (docs/model.md, "Figures of the paper"), each with the
function that decides it from one model's curves, and :func:`judge`.

Tolerances: a value's is its numerical error (the FE: the change between its two meshes; the
lumped model: between two integration tolerances); an extremum's location's is the sampling
uncertainty of its vertex (3-point against 5-point parabola) plus the change of the location
between the two computations; an exponent's is its standard error from the errors of the
locations (and the scatter about the fit).
"""
from dataclasses import dataclass

from . import rods, scaling, shells
from .verdict import Part, decide

#: The models each claim is judged for: the lumped model (the paper's endless train), the FE under
#: the paper's endless train, the FE on one pulse; and the lumped model on one pulse (its
#: like-for-like counterpart; where the lumped endless train ends by creep, the finite train is
#: what the two models compare on).
MODELS = ("lumped", "fem", "fem_one_pulse", "lumped_one_pulse")


@dataclass(frozen=True)
class Claim:
    id: str
    figures: tuple
    statement: str
    check: object  # cs -> (parts, evidence)
    tolerance: str


CLAIMS = (
    Claim("fig4-no-rod-best", (4,),
          "without a rod the highest density over T is reached (at T*); a rod lowers the maximum of "
          "rho_end(T) and moves it to shorter T and lower density", rods.no_rod_best,
          "maxima: their values' errors; locations: vertex sampling + numerical change"),
    Claim("fig4-falls-with-rod", (4,), "for T >= T*, rho_end falls monotonically as r_m grows",
          rods.falls_with_rod, "each step between rods: the two values' errors"),
    Claim("fig3-weak-small-rod", (3,), "for small r_m, rho_end hardly depends on the rod (no linear term)",
          rods.weak_small_rod, "changes: the two values' errors; exponent: 2 sigma from 1.5, between a "
                               "linear term (1) and none (2)"),
    Claim("fig3-short-period-max", (3,),
          "at the short periods rho_end(r_m) has a maximum at an intermediate rod, then falls fast as "
          "r_m/R0 -> 1 (curves 1, 1')", rods.short_period_max,
          "maximum above both ends: the values' errors; slopes: the rise's and fall's errors"),
    Claim("fig4-thin-layer-scaling", (4,),
          "as the layer thins, the curves rho_end(T) become similar and the optimal period scales as the "
          "square root of the layer thickness (eq. (13))", scaling.thin_layer_scaling,
          "exponent: 2 sigma from the locations' uncertainties; distances: values' + interpolation errors"),
    Claim("fig5-thick-shell-similarity", (5,),
          "for thick shells the curves rho_end(T) collapse in T (ln R_c0/R0)^(-1/2) (eq. (14))",
          scaling.thick_shell_similarity,
          "exponent: 2 sigma from the locations' uncertainties; distances: values' + interpolation errors"),
    Claim("fig6-thin-shell-best", (6,),
          "the densest compact is reached with an infinitely thin shell; for T <= T* a thicker shell lowers "
          "rho_end sharply (curves 1, 1')", shells.thin_shell_best, "the values' errors"),
    Claim("fig6-slight-max", (6,),
          "for T > T*, rho_end(Delta0) has a slight maximum near Delta0 = 0.2 R0 (curves 2, 2')",
          shells.slight_max, "location: vertex sampling + numerical change, against 0.15..0.25 R0"),
    Claim("fig1-threshold-minimum", (1,),
          "p_m0(T) has a minimum near 29 us (AM) and 21 us (alpha-AM); the FE with its own threshold",
          shells.threshold_minimum, "location: vertex sampling + numerical change, against the published "
                                    "period +- 1.5 us"),
)
IDS = tuple(c.id for c in CLAIMS)


def point_ends(cs, figures):
    """``{"points": n, "points_<end>": k, ...}``: how the claim's points ended where not plainly
    (the FE ``recompacting`` or at its ``time_cap``, ``refused``, ``failed``; the lumped ``creep``)."""
    out = {"points": 0}
    for (n, _), (_, c) in cs.items():
        if n not in figures:
            continue
        out["points"] += c.x.size
        for f in c.flags:
            if f:
                key = "points_" + f.split(":")[0].split(" ")[0]
                out[key] = out.get(key, 0) + 1
    return out


def judge(data):
    """The verdicts of every claim for every model in ``data`` (``{model: {(figure, index):
    (PaperCurve, Curve)}}``): ``{claim id: {model: Verdict}}``."""
    out = {}
    for claim in CLAIMS:
        out[claim.id] = {}
        for model, cs in data.items():
            missing = [n for n in claim.figures if not any(k[0] == n for k in cs)]
            parts, ev = ([Part(f"no curves of Fig. {missing[0]}", None)], {}) if missing else claim.check(cs)
            ev.update(point_ends(cs, claim.figures))
            out[claim.id][model] = decide(claim.id, model, parts, ev, claim.tolerance)
    return out
