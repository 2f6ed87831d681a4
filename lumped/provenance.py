"""What produced a result file: the package versions and the time (one definition for the design
chart's CSV, :mod:`lumped.design_chart`, and the comparison scripts' files, :mod:`comparisons.report`)."""
import datetime
import importlib.metadata
import platform

#: The packages whose versions a result file records.
PACKAGES = ("pulsecompact", "numpy", "scipy", "numba", "scikit-fem", "matplotlib")


def versions():
    """``{"python": ..., package: version or None}`` of :data:`PACKAGES`."""
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = None
    return out


def utc_now():
    """The current time, UTC, ISO 8601 to the second (``...Z``)."""
    return datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
