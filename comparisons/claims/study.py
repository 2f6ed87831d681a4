"""The claims audit as one call (:func:`claims`, what ``python -m comparisons claims`` runs before
it writes its report): the curves of both models on a grid, and every claim's verdict for every
model (:data:`comparisons.claims.catalog.MODELS`)."""
import tempfile
from dataclasses import dataclass
from pathlib import Path

from base.checks import Number
from base.errors import InputError

#: ``decrement``: a damped train's (each hump's envelope over the previous one's); the lower bound
#: is pulse.decrement's (:data:`lumped.sections.DECREMENT_MIN`, written here so that the command
#: line stays light to start; a test holds them equal).
DECREMENT = Number("decrement", 1e-6, 1.0)
#: ``elements``: powder elements of the finer FE mesh across a layer of R0.
ELEMENTS = Number("elements", 4, 1e6, integer=True)


@dataclass(frozen=True)
class Claims:
    """What :func:`claims` returns: ``grid`` (its name), ``decrement``, ``computed``
    (:class:`comparisons.claims.compute.Computed`: the curves, each model's points, the points'
    rows), ``verdicts`` (``{claim id: {model: Verdict}}``, :class:`comparisons.claims.verdict.Verdict`)."""

    grid: str
    decrement: float
    computed: object
    verdicts: dict

    def verdict(self, claim: str, model: str) -> str:
        """The verdict (``holds``, ``holds_partly``, ``fails``, ``undecided``) of ``claim`` for
        ``model``."""
        return self.verdicts[claim][model].verdict

    def to_json(self) -> list:
        """The verdicts and their evidence as JSON (what ``--json`` prints,
        :func:`comparisons.claims.table.to_json`)."""
        from .table import to_json

        return to_json(self.verdicts)


def claims(grid: str = "full", store: str | Path | None = None, elements: int | None = None,
           decrement: float = 1.0, workers: int | None = 1, progress: bool = False,
           scheduler: str | None = None, allow_mixed_versions: bool = False) -> Claims:
    """Check the paper's claims by both models (see the module docstring): the FE points on the
    sweep runner (kept in ``store``), the lumped model on the same points, the verdicts.

    Parameters
    ----------
    grid : str
        ``"full"`` (the audit) or ``"quick"`` (a small grid and coarse meshes: a smoke test of the
        pipeline, not a result; :data:`comparisons.claims.cases.GRIDS`).
    store : str or Path, optional
        The sweep store of the FE points (resumable: a second call takes them from it); default a
        temporary store, removed afterwards.
    elements : int, optional
        Powder elements of the finer FE mesh across a layer of R0 (default the grid's: 40, quick 8).
    decrement : float
        Every curve under a damped train of this decrement (to rest; its one pulse its first hump)
        in place of the paper's endless train (1, the default).
    workers : int, optional
        Worker processes of the FE points (default 1; ``None``: the sweep runner's default).
    progress : bool
        A progress bar of the FE points on stderr.
    scheduler : str, optional
        A Dask scheduler's address for the FE points (:func:`comparisons.sweeps.run_sweep`).
    allow_mixed_versions : bool
        Take stored FE points of another version of the code too (the sweep runner's option).

    Returns
    -------
    Claims
        ``verdicts`` (``{claim id: {model: Verdict}}``), ``verdict(claim, model)``, ``computed``
        (the curves and points), ``to_json()``; :func:`comparisons.claims.report.write` writes the
        report from them as the command line does.

    Examples
    --------
    The quick grid (about 15 s on two cores; its verdicts are the pipeline's, not the audit's):
    every model judges each claim; on this grid the FE breaks the thick shells' similarity that
    the lumped model keeps:

    >>> from comparisons.claims import claims
    >>> c = claims("quick", workers=2)
    >>> {m: c.verdict("fig4-falls-with-rod", m) for m in sorted(c.verdicts["fig4-falls-with-rod"])}
    {'fem': 'holds', 'fem_one_pulse': 'holds', 'lumped': 'holds', 'lumped_one_pulse': 'holds'}
    >>> c.verdict("fig5-thick-shell-similarity", "lumped"), c.verdict("fig5-thick-shell-similarity", "fem")
    ('holds', 'fails')
    """
    from .cases import GRIDS
    from .catalog import judge
    from .compute import compute

    if grid not in GRIDS:
        raise InputError(f"grid {grid!r}: must be one of {', '.join(map(repr, GRIDS))}")
    elements, decrement = ELEMENTS.optional(elements), DECREMENT(decrement)
    def run(path):
        return compute(grid, path, elements, workers, scheduler, progress, allow_mixed_versions,
                       decrement=decrement)

    if store is None:
        with tempfile.TemporaryDirectory(prefix="claims-") as tmp:
            computed = run(Path(tmp) / "store.sqlite")
    else:
        computed = run(Path(store))
    return Claims(grid, decrement, computed, judge(computed.data))
