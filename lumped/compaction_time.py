"""When compaction ended: one definition for both models (docs/fem.md, "What every run must report").

``t_compacted`` is the first time at which the density has made 99.9 % of its whole increase
(from its initial to its final value). The lumped model applies it to ``rho_max (1 - theta(t))``
along its trajectory, the FE model to the powder's unloaded density along its history.
"""
import numpy as np

#: Fraction of the final density increase that marks the end of compaction.
FRACTION = 0.999


def t_compacted(t, rho, fraction=FRACTION):
    """First time at which ``rho`` reaches ``rho[0] + fraction (rho[-1] - rho[0])``.

    ``t``, ``rho``: samples of a density history (s, kg/m^3), ``t`` increasing. Linear
    interpolation between samples; 0.0 when the density did not rise (nothing compacted)."""
    t = np.asarray(t, dtype=float)
    rho = np.asarray(rho, dtype=float)
    if t.ndim != 1 or t.shape != rho.shape or t.size == 0:
        raise ValueError("t_compacted: t and rho must be 1-D arrays of the same, non-zero length")
    if not 0.0 < fraction <= 1.0:
        raise ValueError(f"t_compacted: fraction must lie in (0, 1], got {fraction}")
    rise = rho[-1] - rho[0]
    if not rise > 0.0:
        return 0.0
    target = rho[0] + fraction * rise
    k = int(np.argmax(rho >= target))  # first sample at or above the target (exists: rho[-1])
    if k == 0:
        return float(t[0])
    r0, r1 = rho[k - 1], rho[k]
    w = (target - r0) / (r1 - r0) if r1 > r0 else 1.0
    return float(t[k - 1] + w * (t[k] - t[k - 1]))
