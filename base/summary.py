"""The result contract both models satisfy: the keys of a run's summary."""

#: The JSON keys every model's run summary has (``lumped run --json``, ``fem run --json`` and its
#: ``summary.json``, also of a failed or interrupted run): the FE's ``theta_end`` is
#: ``1 - rho_end / rho_max`` of its unloaded density, the lumped model's counterpart.
SUMMARY_KEYS = ("rho_end", "theta_end", "reached_zero", "t_end", "t_compacted", "ended_by")
