"""Giving freed memory back to the system between scenarios.

A statistics worker frees a scenario's arrays when it is done with it, but the C allocator
keeps the freed pages for reuse, so a long-lived process holds the high-water mark of every
scenario it has computed (about 0.1 GB more per worker on the nine-scenario store). After each
scenario, :func:`give_back` returns them: Arrow's pool, and glibc's ``malloc_trim`` where the C
library is glibc (elsewhere the allocator's own policy applies).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import sys

import pyarrow as pa


@functools.cache
def _trim():  # noqa: ANN202 - a ctypes function or None
    """glibc's ``malloc_trim``, or None on another C library."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        return libc.malloc_trim
    except (OSError, AttributeError):
        return None


def give_back() -> None:
    """Return the freed memory of Arrow's pool and of the C heap to the system."""
    pa.default_memory_pool().release_unused()
    trim = _trim()
    if trim is not None:
        trim(0)
