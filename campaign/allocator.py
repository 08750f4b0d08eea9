"""Settings of Arrow's memory allocator, made before pyarrow is first imported.

pyarrow allocates its buffers (Parquet pages read and written, Arrow tables) with its bundled
mimalloc, whose defaults keep freed pages committed for a while and commit whole arenas
eagerly: after the statistics have streamed a store's tables through a process, its resident
memory stays tens of MB above what it holds (60 MB for the report of the 900-crossing store,
summed over its processes; the time is unchanged). With these settings freed pages go back to
the system at once. They are environment variables that mimalloc reads when pyarrow loads, so
the worker processes started later inherit them; a value the user has set is kept.
"""

from __future__ import annotations

import os

MIMALLOC_ENV = {"MIMALLOC_PURGE_DELAY": "0", "MIMALLOC_ARENA_EAGER_COMMIT": "0"}
"""mimalloc's options: purge freed pages at once (ms), no eager commit of arenas."""


def set_allocator_defaults() -> None:
    """Set :data:`MIMALLOC_ENV` where the environment does not already; effective in this
    process only when pyarrow is not imported yet (``import campaign`` first)."""
    for name, value in MIMALLOC_ENV.items():
        os.environ.setdefault(name, value)
