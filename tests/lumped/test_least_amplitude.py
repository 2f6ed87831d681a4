"""The threshold search (lumped.threshold.least_amplitude): the least amplitude at which a
monotone yes/no turns to yes, bracketed from either side of the guess, to the tolerance asked;
refused bad arguments; no threshold up to the limit is a failed search."""
import pytest

from base.errors import InputError
from lumped.threshold import NoThreshold, least_amplitude


@pytest.mark.parametrize("guess", [0.1, 3.0, 3.7, 50.0])
@pytest.mark.parametrize("rtol", [1e-2, 1e-6])
def test_the_least_amplitude_from_either_side(guess, rtol):
    calls = []

    def reaches(p):
        calls.append(p)
        return p >= 3.7

    p = least_amplitude(reaches, guess, rtol=rtol, step=1.5)
    assert p == pytest.approx(3.7, rel=rtol)
    assert len(calls) < 60


def test_no_threshold_and_bad_arguments():
    with pytest.raises(NoThreshold, match="up to"):
        least_amplitude(lambda p: False, 1.0, p_max=100.0, what="for a test")
    for kw in ({"rtol": 0.0}, {"step": 1.0}):
        with pytest.raises(InputError):
            least_amplitude(lambda p: True, 1.0, **kw)
    with pytest.raises(InputError):
        least_amplitude(lambda p: True, 0.0)
