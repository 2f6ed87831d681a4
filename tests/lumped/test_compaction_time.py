"""The one definition of when compaction ended (lumped.compaction_time), used by both models."""
import numpy as np
import pytest

from lumped.compaction_time import t_compacted


def test_linear_ramp_is_hit_at_the_fraction_of_its_duration():
    t = np.linspace(0.0, 10e-6, 11)
    rho = np.minimum(2000.0 + 100.0 * t / 8e-6, 2100.0)  # ramps for 8 us, then flat
    assert t_compacted(t, rho) == pytest.approx(0.999 * 8e-6, rel=1e-12)


def test_exponential_approach_matches_the_log_time():
    tau = 3e-6
    t = np.linspace(0.0, 40 * tau, 400001)
    rho = 3000.0 - 500.0 * np.exp(-t / tau)
    # 99.9 % of the increase 500 (1 - exp(-40)) is reached at t = -tau ln(1 - 0.999 (1 - e^-40))
    expect = -tau * np.log(1.0 - 0.999 * (1.0 - np.exp(-40.0)))
    assert t_compacted(t, rho) == pytest.approx(expect, rel=1e-6)


def test_no_rise_is_time_zero_and_bad_input_is_refused():
    assert t_compacted([0.0, 1.0], [5.0, 5.0]) == 0.0
    with pytest.raises(ValueError, match="same"):
        t_compacted([0.0, 1.0], [1.0])
    with pytest.raises(ValueError, match="fraction"):
        t_compacted([0.0, 1.0], [1.0, 2.0], fraction=0.0)
