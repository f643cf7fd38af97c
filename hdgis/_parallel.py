"""How many threads a stage uses when the caller does not say (one rule for all stages)."""

from __future__ import annotations

import os

#: Threads used by default: more rarely pays on the machines hdgis runs on (the stages
#: are memory-bound, and a laptop's other work needs cores too).
DEFAULT_MAX_THREADS = 4


def thread_count(requested: int | None = None) -> int:
    """``requested`` (at least 1), or the CPUs this process may run on, at most
    :data:`DEFAULT_MAX_THREADS`, when it is None.

    >>> thread_count(3), thread_count(0), 1 <= thread_count() <= DEFAULT_MAX_THREADS
    (3, 1, True)
    """
    if requested is not None:
        return max(1, int(requested))
    available = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return max(1, min(DEFAULT_MAX_THREADS, available))
