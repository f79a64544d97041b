"""Keep Python's cyclic garbage collector off the rows a sweep has finished.

A sweep keeps every finished row (a dict of about 300 values) until it writes the results. Python's collector
walks every live container object in each full collection, and it runs full collections as the heap grows, so a
sweep's later chunks pay for all the rows before them: on a 10,000-point sweep of the batched steps, 59 full
collections took 5.2 s of 32 s. After each finished chunk :meth:`FinishedRows.keep` collects what the chunk left
(the cyclic garbage of its steps; with a frozen rest, only the objects made since the last call are visited) and
freezes the survivors (``gc.freeze``): later collections skip them. Leaving the block unfreezes them all again.
Nothing unreachable is ever frozen, so no memory is held beyond the sweep.
"""

from __future__ import annotations

import gc

__all__ = ["FinishedRows"]


class FinishedRows:
    """Context manager around a sweep's evaluation: :meth:`keep` after each chunk's rows are stored.

    It does nothing when the collector is disabled or something else in the process has frozen objects (leaving
    the block would unfreeze theirs too).
    """

    def __init__(self) -> None:
        self.active = False

    def __enter__(self) -> FinishedRows:
        self.active = gc.isenabled() and gc.get_freeze_count() == 0
        return self

    def keep(self) -> None:
        """Collect the garbage made since the last call, then hide the survivors from later collections."""
        if self.active:
            gc.collect()
            gc.freeze()

    def __exit__(self, *exc) -> None:
        if self.active:
            gc.unfreeze()
            self.active = False
