"""The warning policy: a numerical warning (``RuntimeWarning``: overflow, invalid value, division by
zero) raised in this project's code is a failed run, never a warning printed beside a result
(:func:`base.cli.run_command`; the tests' ``filterwarnings`` in ``pyproject.toml`` says the same)."""
import contextlib
import warnings
from pathlib import Path

#: The project's packages, whose numerical warnings are failures.
PACKAGES = ("base", "lumped", "fem", "comparisons")
#: The modules whose numerical warnings are failures under :func:`numerical_warnings_fail` (a regex
#: of module names).
OWN_MODULES = rf"({'|'.join(PACKAGES)})(\.|$)"


@contextlib.contextmanager
def numerical_warnings_fail():
    """Within the block, a ``RuntimeWarning`` raised in the project's own modules is raised as an
    exception (:func:`warning_text` says what and where)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("error", category=RuntimeWarning, module=OWN_MODULES)
        yield


def warning_text(err):
    """``"overflow encountered in power (lumped/hardening.py:42)"``: the warning and our line it came from."""
    import traceback

    own = [f for f in traceback.extract_tb(err.__traceback__)
           if any(f"/{p}/" in f.filename for p in PACKAGES)]
    where = f" ({'/'.join(Path(own[-1].filename).parts[-2:])}:{own[-1].lineno})" if own else ""
    return f"numerical trouble: {err}{where}; the result would not be trustworthy"
