"""The sweep engine: a spec of cases (:mod:`.spec`, its axes :mod:`.axes`, or a
:class:`.caselist.CaseList` that a study builds), run by a model of the registry (:mod:`.registry`)
on local processes or a Dask cluster (:mod:`.backends`, driven by :mod:`.runner`) into a resumable
SQLite store (:mod:`.store`, its tables :mod:`.schema`), exported as CSV (:mod:`.export`) or plotted
(:mod:`.plot`); :mod:`.cli` holds the ``sweep``, ``sweep-export`` and ``sweep-plot`` subcommands of
``python -m comparisons``. The studies of :mod:`comparisons` run on it; it knows none of them."""
