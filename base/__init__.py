"""What every layer of the project uses (lumped, fem and comparisons stand on it; it imports none of
them): :mod:`base.errors` (the one exception tree), :mod:`base.cli` (the CLIs' one convention: the
parser, the shared options, the exit-code runner), :mod:`base.argtypes` (argparse number types),
:mod:`base.progress`, :mod:`base.warning_policy`, :mod:`base.extras` (optional packages),
:mod:`base.strict_json`, :mod:`base.summary` (the run summary both models give),
:mod:`base.checks` (names and numbers: did-you-mean), :mod:`base.units`, :mod:`base.outputs` (the
``--out`` rule, files written whole), :mod:`base.provenance` and :mod:`base.versions`,
:mod:`base.interrupt`, :mod:`base.startup` (what every CLI does first), :mod:`base.jitcache` and
:mod:`base.compiled` (compiled functions that import numba when first needed)."""
