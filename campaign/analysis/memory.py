"""The C heap of a statistics process: freed pages kept within a scenario, given back after it.

Within a scenario, every block of crossings allocates and frees arrays of the same sizes.
glibc serves arrays above its mmap threshold (128 KiB at first) with fresh pages from the
kernel, which zeroes each one on first touch, and trims the top of its heap on every large
free: a fifth of a scenario's time (1.2-1.7 s of 6.3-8.5 s at 400 seeds) went to faulting and
zeroing pages. :func:`freed_pages_reused` makes the heap keep them for the next block while a
scenario's blocks are read (3.9-4.8 s instead), and gives them back after the last, so a
long-lived process does not hold the high-water mark of every scenario it has computed (about
0.1 GB more per worker on the nine-scenario store). :func:`give_back` returns the freed memory
of Arrow's pool (after every block: a compacted store's reads leave the most there) and of
glibc's heap (``malloc_trim``). Elsewhere than on glibc the heap is left to the allocator's
own policy.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import sys
from collections.abc import Iterator
from contextlib import contextmanager

import pyarrow as pa

M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
"""glibc's ``mallopt`` parameters (malloc.h)."""

REUSE = {M_MMAP_THRESHOLD: 32 * 2**20, M_TRIM_THRESHOLD: 128 * 2**20}
"""Within :func:`freed_pages_reused`: arrays up to 32 MiB (glibc's largest mmap threshold) come
from the heap, whose top may hold 128 MiB of free memory before a free trims it."""

DEFAULT = {M_MMAP_THRESHOLD: 128 * 2**10, M_TRIM_THRESHOLD: 128 * 2**10}
"""After it: glibc's initial thresholds (arrays over 128 KiB mapped, freed to the system), now
fixed (glibc no longer raises them as it frees large arrays)."""


@functools.cache
def _glibc() -> ctypes.CDLL | None:
    """The C library if it is glibc (it has ``malloc_trim`` and ``mallopt``), else None."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        libc.malloc_trim, libc.mallopt  # noqa: B018 - both must exist
    except (OSError, AttributeError):
        return None
    return libc


@contextmanager
def freed_pages_reused() -> Iterator[bool]:
    """Within the block: freed pages stay in the C heap for reuse (:data:`REUSE`); after it,
    :data:`DEFAULT` and :func:`give_back`, so the process holds no more than before it.

    Yields whether the C library took the settings (False elsewhere than on glibc). They are
    the process's: in a process that runs several scenarios at once on threads (a Dask worker),
    the first to finish ends them for the others, which changes their speed, not their results.
    """
    took = _set(REUSE)
    try:
        yield took
    finally:
        _set(DEFAULT)
        give_back()


def _set(options: dict[int, int]) -> bool:
    """``mallopt`` each option; whether glibc took them all."""
    libc = _glibc()
    return libc is not None and all([libc.mallopt(k, v) == 1 for k, v in options.items()])


def give_back(heap: bool = True) -> None:
    """Return the freed memory of Arrow's pool and (``heap``) of the C heap to the system."""
    pa.default_memory_pool().release_unused()
    libc = _glibc()
    if heap and libc is not None:
        libc.malloc_trim(0)
