"""Which entries of an integrator description (``BatchTrace.integrator``) describe the batch, not one run.

The fastest mode of the batch, its size, its counts of right-hand-side and Jacobian evaluations and of runs lost
depend on which runs were integrated together: a sweep point's row leaves them out, so that a point's row does not
depend on the chunk it ran in (``sweep.evaluate``).
"""

from __future__ import annotations

__all__ = ["BATCH_FACTS"]

BATCH_FACTS = frozenset({"fastest_mode_per_s", "batch_size", "rhs_evaluations", "jacobian_evaluations",
                         "jacobian_reuses", "runs_lost", "stacked_batch_size"})
