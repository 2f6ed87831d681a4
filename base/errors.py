"""The project's one exception tree: every error the project raises on purpose is a
:class:`PulsecompactError`, either bad input (:class:`InputError`, exit code 2) or a run that failed
(:class:`RunFailed`, exit code 1); each layer's own errors are subclasses of these two
(``lumped.keys.SceneError``, ``fem.solver.FemRunError``, the sweep engine's errors, ...).

``InputError`` is also a ``ValueError`` and ``RunFailed`` a ``RuntimeError``, so that callers that
catch those keep working.
"""


class PulsecompactError(Exception):
    """The root of every error the project raises on purpose."""


class InputError(PulsecompactError, ValueError):
    """Bad input: the message names the key or argument and what is allowed (exit code 2)."""


class RunFailed(PulsecompactError, RuntimeError):
    """A run that failed: the message names the time, the element or the case (exit code 1)."""


class WriteFailed(RunFailed):
    """A result file could not be written: the disk (or the user's quota, or the file-size limit,
    ``ulimit -f``) is full. The message names the file; nothing half-written is left (exit code 1)."""
