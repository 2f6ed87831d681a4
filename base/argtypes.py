"""argparse ``type=`` checkers for numbers: the message names what is allowed (argparse adds the
argument), as the CLIs' convention asks (:mod:`base.cli`). Each is :meth:`base.checks.Number.arg`
of a range; an option that a public function also takes defines its :class:`base.checks.Number`
once and passes ``.arg`` here and ``.read`` there."""
from .checks import Number

positive_float = Number("value", lo=0.0, lo_open=True).arg
positive_int = Number("value", lo=1, integer=True).arg


def float_in(lo, hi, *, lo_open=False, hi_open=False):
    """A ``type=`` checker for a finite float in ``[lo, hi]`` (ends open if asked)."""
    return Number("value", lo, hi, lo_open, hi_open).arg
