"""The claims' outputs as data: the JSON list, the verdicts CSV (one row per deciding number), the
table claims x models, and the FE's convergence and end states over the points.
"""
import math

import numpy as np

from .catalog import CLAIMS, MODELS


def _clean(v):
    if isinstance(v, (bool, str)) or v is None:
        return v
    if isinstance(v, (int, np.integer)):
        return int(v)
    v = float(v)
    return v if math.isfinite(v) else None


def to_json(verdicts):
    """``[{"id", "lumped", "fem", "fem_one_pulse", "lumped_one_pulse", "evidence": {model: {...}}}]``;
    each model's evidence: ``holds_for``, ``parts`` (label, holds, why), ``tolerance`` and the
    deciding numbers."""
    out = []
    for claim in CLAIMS:
        vs = verdicts[claim.id]
        item = {"id": claim.id, **{m: vs[m].verdict for m in MODELS if m in vs}, "evidence": {}}
        for m in MODELS:
            if m not in vs:
                continue
            v = vs[m]
            parts = [{"label": p.label, "holds": p.holds, "why": p.why} for p in v.parts]
            item["evidence"][m] = {"holds_for": v.holds_for, "tolerance": v.tolerance, "parts": parts,
                                   **{k: _clean(x) for k, x in v.evidence.items()}}
        out.append(item)
    return out


CSV_COLUMNS = ("claim", "model", "verdict", "holds_for", "item", "value", "note")


def csv_rows(verdicts):
    """One row per claim, model and deciding number or part (``item`` ``part: <label>``, value
    ``yes``/``no``/``n/a``, ``note`` the part's numbers)."""
    rows = []
    for claim in CLAIMS:
        for m in MODELS:
            v = verdicts[claim.id].get(m)
            if v is None:
                continue
            base = {"claim": claim.id, "model": m, "verdict": v.verdict, "holds_for": v.holds_for}
            for p in v.parts:
                yes = "yes" if p.holds else "no" if p.holds is False else "n/a"
                rows.append({**base, "item": f"part: {p.label}", "value": yes, "note": p.why})
            for k, x in v.evidence.items():
                rows.append({**base, "item": k, "value": _clean(x)})
    return rows


SHORT = {"holds": "holds", "fails": "fails", "holds_partly": "partly", "undecided": "undecided"}


def verdict_table(verdicts):
    """``(header, rows)`` of the claims x models table (markdown cells)."""
    header = ["claim"] + list(MODELS)
    rows = []
    for claim in CLAIMS:
        cells = [f"`{claim.id}`"]
        for m in MODELS:
            v = verdicts[claim.id].get(m)
            where = f" ({v.holds_for})" if v and v.holds_for else ""
            cells.append("-" if v is None else (SHORT[v.verdict] + where).replace("|", "/"))
        rows.append(cells)
    return header, rows


def convergence(rows):
    """Per FE model: points with a value, the median and largest relative mesh change
    ``err / y`` (and where), and the counts of each end state or refusal."""
    out = {}
    for model in ("fem", "fem_one_pulse"):
        rs = [r for r in rows if r["model"] == model]
        ok = [r for r in rs if r["y"] is not None and math.isfinite(r["y"])]
        rel = np.array([r["err"] / r["y"] for r in ok]) if ok else np.array([])
        worst = ok[int(np.argmax(rel))] if ok else None
        ends = {}
        for r in rs:
            flag = r["flag"] or r["ended_by"] or "rest"
            k = flag.split(":")[0].split(" ")[0] if flag else "rest"
            ends[k] = ends.get(k, 0) + 1
        out[model] = {"points": len(rs), "with_value": len(ok),
                      "median_rel_change": float(np.median(rel)) if rel.size else math.nan,
                      "max_rel_change": float(rel.max()) if rel.size else math.nan,
                      "max_at": None if worst is None else f"Fig. {worst['figure']}, {worst['curve']}, "
                                                           f"{worst['key']} = {worst['value']:.4g}",
                      "ends": ends, "runs": int(sum(r.get("runs") or 0 for r in ok)),
                      "steps": int(sum(r.get("steps") or 0 for r in ok)),
                      "fem_runtime_s": float(sum(r.get("fem_runtime_s") or 0.0 for r in ok))}
    return out
