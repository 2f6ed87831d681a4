"""The sweep engine: a spec of cases (:mod:`.spec`, its axes :mod:`.axes`, or a
:class:`.caselist.CaseList` that a study builds), run by a model of the registry (:mod:`.registry`)
on local processes or a Dask cluster (:mod:`.backends`, driven by :mod:`.runner`) into a resumable
SQLite store (:mod:`.store`, its tables :mod:`.schema`), exported as CSV (:mod:`.export`) or plotted
(:mod:`.plot`); :mod:`.cli` holds the ``sweep``, ``sweep-export`` and ``sweep-plot`` subcommands of
``python -m comparisons``. The studies of :mod:`comparisons` run on it; it knows none of them.

The public face (:data:`__all__`, loaded when first used): :func:`load_spec` (a spec file) and
:func:`run_sweep` (its cases into a :class:`.store.Store`).
"""
from base.face import lazy_face

#: Each public name and the module that defines it.
_EXPORTS = {"load_spec": "spec", "run_sweep": "runner"}
__all__ = list(_EXPORTS)

__getattr__, __dir__ = lazy_face(__name__, _EXPORTS, globals())
