"""Worker processes end with the process that started them.

A pool's workers are children of a forkserver (or of the parent itself); a parent killed with SIGKILL runs no
clean-up, and a worker busy with a long chunk would compute on for minutes. :func:`end_with` (called in a
worker's initializer) makes the worker exit as soon as the parent is gone: the kernel's parent-death signal
where there is one (Linux ``prctl(PR_SET_PDEATHSIG)``, for the direct parent), and a watch thread that checks the
original parent process once a second (it may be a grandparent, behind a forkserver).
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
import time

__all__ = ["end_with"]

_PR_SET_PDEATHSIG = 1
_POLL_SECONDS = 1.0


def end_with(parent_pid: int) -> None:
    """Exit this process when ``parent_pid`` (the process that made the pool) no longer runs."""
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
        except (OSError, AttributeError):  # no prctl: the watch thread alone
            pass
    if parent_pid == os.getpid():
        return

    def watch() -> None:
        while True:
            time.sleep(_POLL_SECONDS)
            try:
                os.kill(parent_pid, 0)  # signal 0: only asks whether the process exists
            except ProcessLookupError:
                os._exit(1)  # the parent is gone: no result of ours will be read
            except PermissionError:  # a process of another user took the pid: ours is gone
                os._exit(1)

    threading.Thread(target=watch, name="inpipe-end-with-parent", daemon=True).start()
