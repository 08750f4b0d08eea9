"""One writer at a time: an exclusive ``flock`` on the store's ``.lock`` file.

The kernel releases the lock when the process ends, however it ends (SIGKILL included), so a
killed launch never leaves a stale lock. The file holds the holder's pid, host, start time and
command line, for the message another launch gets.
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
import sys
from collections.abc import Iterator
from datetime import datetime, timezone
from pathlib import Path

from campaign.errors import StoreLockedError

try:
    import fcntl
except ImportError:  # not POSIX: concurrent launches are not detected
    fcntl = None  # type: ignore[assignment]


@contextlib.contextmanager
def hold_lock(lock_path: Path, busy: str | None = None) -> Iterator[None]:
    """Hold the lock of the store whose ``.lock`` is ``lock_path`` (creates its folder).

    Parameters
    ----------
    lock_path : Path
    busy : str, optional
        The error's text when another process holds it (its holder is appended); default:
        the store is being written by another launch.

    Raises
    ------
    StoreLockedError
        Another process holds the lock.
    """
    root = lock_path.parent
    root.mkdir(parents=True, exist_ok=True)
    fd = os.open(lock_path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        if fcntl is not None:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = lock_holder(lock_path)
                raise StoreLockedError(
                    f"{busy} ({holder})" if busy else
                    f"{root} is being written by another launch ({holder});"
                    " wait for it to finish, or choose another --store"
                ) from None
        holder = {"pid": os.getpid(), "host": socket.gethostname(),
                  "since": datetime.now(timezone.utc).isoformat(timespec="seconds"),
                  "command": " ".join(sys.argv)[:200]}
        os.ftruncate(fd, 0)
        os.pwrite(fd, json.dumps(holder).encode(), 0)
        yield
    finally:
        os.close(fd)  # releases the flock


def lock_holder(lock_path: Path) -> str:
    """Who holds (or last held) the lock, as text ('holder unknown' if the file says nothing)."""
    try:
        h = json.loads(lock_path.read_text(encoding="utf-8"))
        return f"pid {h['pid']} on {h['host']}, since {h['since']}"
    except (OSError, ValueError, KeyError, TypeError):
        return "holder unknown"


def is_locked(lock_path: Path) -> bool:
    """True when a launch holds the lock now (a read-only probe; False without fcntl)."""
    if fcntl is None or not lock_path.is_file():
        return False
    fd = os.open(lock_path, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(fd)
    return False
