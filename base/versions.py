"""What a result records of the software that made it: the package versions and the time (the
provenance of result files, :mod:`base.provenance`, and the marker of result directories,
:mod:`base.outputs`)."""
import datetime
import importlib.metadata
import platform

#: The packages whose versions a result records.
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
