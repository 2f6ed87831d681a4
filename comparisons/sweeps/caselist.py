"""A fixed list of cases that the sweep runner runs like the product of a spec's axes.

The comparison scripts build their cases themselves (an amplitude from each point's threshold,
named extreme cases), then hand them to :func:`comparisons.sweeps.runner.run_sweep` as this spec-like
object: same store, resume, workers and scheduler as any sweep.
"""
from dataclasses import dataclass

MAX_CASES = 100_000


@dataclass(frozen=True)
class CaseList:
    path: str  # what the store's run log names as the spec
    items: tuple  # of comparisons.sweeps.spec.Case, index = position
    model: str | None = None
    description: str = ""

    @property
    def n_cases(self):
        return len(self.items)

    @property
    def shape(self):
        return str(len(self.items))

    def check_size(self, max_cases=MAX_CASES):
        from .spec import SpecError

        if self.n_cases > max_cases:
            raise SpecError(f"'{self.path}' has {self.n_cases:,} cases, more than the limit of {max_cases:,}")

    def iter_cases(self, inner=()):
        yield from self.items

    def cases(self):
        return list(self.items)
