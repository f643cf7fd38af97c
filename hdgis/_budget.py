"""The memory a job may use, checked before the work starts.

Sizes that input controls (a density, an extent, a class id, a beam count, a
``knn``) are turned into a byte estimate by the stage that would allocate, and
:func:`check_memory` refuses an estimate over the budget with a one-line
:class:`~hdgis.errors.InputError` (exit 2) naming what asked for it. The budget
is the memory available to this process (``MemAvailable`` and the address-space
limit, whichever is smaller) times :data:`SAFETY`, or ``HDGIS_MEMORY_BUDGET``
(bytes, or with a K/M/G/T suffix) when set.

>>> format_bytes(3 * 2**40)
'3.0 TiB'
>>> parse_size("512M")
536870912
"""

from __future__ import annotations

import os
import resource

from hdgis.errors import InputError

#: Fraction of the available memory a job may plan to use: estimates are rough and
#: the interpreter, libraries and temporaries need the rest.
SAFETY = 0.5
#: Environment variable that overrides the budget.
BUDGET_ENV = "HDGIS_MEMORY_BUDGET"
_SUFFIXES = {"": 1, "K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}


def parse_size(text: str) -> int:
    """Bytes from ``"4096"``, ``"512M"`` or ``"8G"`` (binary units)."""
    text = text.strip().upper().removesuffix("IB").removesuffix("B")
    unit = text[-1:] if text[-1:] in _SUFFIXES and not text[-1:].isdigit() else ""
    try:
        value = float(text[:len(text) - len(unit)])
    except ValueError:
        raise InputError(f"{BUDGET_ENV}={text!r}: expected a size such as 4096, 512M or 8G") from None
    if not value > 0:
        raise InputError(f"{BUDGET_ENV}={text!r}: the memory budget must be > 0")
    return int(value * _SUFFIXES[unit])


def available_memory() -> int:
    """Bytes this process can still allocate: MemAvailable, capped by RLIMIT_AS."""
    available = None
    try:
        with open("/proc/meminfo") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    available = int(line.split()[1]) * 1024
                    break
    except OSError:
        pass
    if available is None:
        available = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    if soft != resource.RLIM_INFINITY:
        available = min(available, soft)
    return int(available)


def memory_budget() -> int:
    """The bytes a job may plan to allocate (see the module docstring)."""
    override = os.environ.get(BUDGET_ENV)
    if override:
        return parse_size(override)
    return int(available_memory() * SAFETY)


def format_bytes(n: float) -> str:
    """``n`` bytes in binary units, one decimal."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(n) < 1024 or unit == "PiB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{int(n)} B"
        n /= 1024
    raise AssertionError("unreachable")


def check_memory(estimate: float, what: str) -> None:
    """Refuse ``estimate`` bytes for ``what`` (names the option, feature or file) over budget.

    >>> check_memory(1024, "a test")
    >>> try:
    ...     check_memory(2.0**60, "density 1e9 /m²")
    ... except InputError as error:
    ...     print(str(error).split(",")[0])
    density 1e9 /m² would need 1024.0 PiB
    """
    budget = memory_budget()
    if not estimate <= budget:  # also refuses NaN estimates
        raise InputError(f"{what} would need {format_bytes(estimate)}, more than the memory budget of "
                         f"{format_bytes(budget)} ({BUDGET_ENV} sets it)")
