"""argparse ``type=`` checkers for numbers: the message names what is allowed (argparse adds the
argument), as the CLIs' convention asks (:mod:`base.cli`)."""
import argparse
import math


def positive_float(text):
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number > 0 (got {text!r})") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0 (got {text!r})")
    return v


def positive_int(text):
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1 (got {text!r})") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1 (got {text!r})")
    return v


def float_in(lo, hi, *, lo_open=False, hi_open=False):
    """A ``type=`` checker for a finite float in ``[lo, hi]`` (ends open if asked)."""
    left, right = "(" if lo_open else "[", ")" if hi_open else "]"

    def check(text):
        try:
            v = float(text)
        except ValueError:
            v = math.nan
        ok = math.isfinite(v) and (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
        if not ok:
            raise argparse.ArgumentTypeError(f"must lie in {left}{lo:g}, {hi:g}{right} (got {text!r})")
        return v

    return check
