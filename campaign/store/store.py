"""The campaign store: a directory of Parquet datasets and a job table, written atomically.

:class:`Store` is the store's API: the stage, commit, publish protocol for the launcher
(:mod:`campaign.store.writing`), its lock (one writer at a time), and pandas, Arrow and xarray
reads for users. The format on disk (layout, columns, job records, compaction manifest,
``stats/``) is described once, in ``docs/store.md``. The store knows nothing of physics.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa

from campaign.columns import TABLES
from campaign.errors import StoreError
from campaign.store.atomic import atomic_write_bytes
from campaign.store.compacted import locate_all, published_done
from campaign.store.health import assert_healthy
from campaign.store.jobtable import JobTable, fault_counts, job_frame, status_table
from campaign.store.layout import (
    FORMAT,
    INTERNAL,
    JOB_TABLE,
    LOCK,
    META,
    TMP,
    compact_records,
    read_record,
    swept_columns,
    table_schema,
    why,
)
from campaign.store.lean import planes_mode
from campaign.store.lock import hold_lock, is_locked, lock_holder
from campaign.store.reading import read_dataset, read_job_tables
from campaign.store.writing import EncodedPart, clean, write_done, write_failed


class Store:
    """A campaign store directory: atomic writes for the launcher, pandas reads for users.

    Parameters
    ----------
    root : path
        The store directory.
    """

    def __init__(self, root: str | os.PathLike[str]):
        self.root = Path(root)
        self.jobs_dir = self.root / "jobs"
        self.tmp_dir = self.root / TMP
        self.lock_path = self.root / LOCK
        self._swept: dict[str, str] | None = None
        self._planes: str | None = None

    def __repr__(self) -> str:
        return f"Store({str(self.root)!r})"

    # --- metadata --------------------------------------------------------------------------

    @property
    def meta_path(self) -> Path:
        """The ``campaign.json`` file."""
        return self.root / META

    def exists(self) -> bool:
        """True when the directory holds a campaign store."""
        return self.meta_path.is_file()

    def meta(self) -> dict[str, Any]:
        """Contents of ``campaign.json``.

        Raises
        ------
        StoreError
            Not a store, or its ``campaign.json`` cannot be read.
        """
        if not self.exists():
            raise StoreError(f"{self.root}: not a campaign store (no {META})")
        try:
            meta = json.loads(self.meta_path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise StoreError(
                f"{self.meta_path}: unreadable ({why(exc)}); see `campaign verify {self.root}`"
            ) from None
        if not isinstance(meta, dict) or not isinstance(meta.get("planned"), list):
            raise StoreError(f"{self.meta_path}: not a campaign description")
        return meta

    def swept(self) -> dict[str, str]:
        """The store's swept columns (dotted key -> type name, :func:`swept_columns`), read
        once from ``campaign.json``; empty for a campaign without sweeps."""
        if self._swept is None:
            self._swept = swept_columns(self.meta())
        return self._swept

    def planes_mode(self) -> str:
        """'full' or 'lean' (:mod:`campaign.store.lean`), read once from ``campaign.json``."""
        if self._planes is None:
            self._planes = planes_mode(self.meta())
        return self._planes

    def schema(self, table: str) -> pa.Schema:
        """The schema of this store's files of ``table`` (its swept columns included)."""
        return table_schema(table, self.swept())

    def is_empty(self) -> bool:
        """True when the directory is missing or holds nothing but the lock and temporaries."""
        if not self.root.is_dir():
            return not self.root.exists()
        return all(p.name in INTERNAL for p in self.root.iterdir())

    def check(self, config_hash: str, *, new_store: bool = False) -> bool:
        """Read-only check that the directory can hold the campaign of ``config_hash``.

        Returns
        -------
        bool
            True when an existing store of another campaign is to be replaced (``new_store``).

        Raises
        ------
        StoreError
            A file, a non-empty directory that is not a store, another campaign's store (unless
            ``new_store``), or an unreadable store.
        """
        if self.root.exists() and not self.root.is_dir():
            raise StoreError(f"{self.root} is a file, not a store directory")
        if not self.exists():
            if not self.is_empty():
                raise StoreError(
                    f"{self.root} exists and is not a campaign store; choose another --store"
                )
            return False
        old = self.meta()
        if old.get("config_hash") == config_hash:
            return False
        if not new_store:
            raise StoreError(
                f"{self.root} holds another campaign ('{old.get('name')}', config hash "
                f"{old.get('config_hash')}, not {config_hash}); use --new-store "
                "(new_store=True) to replace it or --store to choose another directory"
            )
        return True

    def prepare(self, meta: dict[str, Any], *, new_store: bool = False) -> None:
        """Make the directory a store for the campaign described by ``meta``.

        An existing store of the same config hash is kept (its metadata updated); one of another
        hash is refused unless ``new_store``, which empties it first (the lock file stays). A
        non-empty directory that is not a store is always refused.

        Raises
        ------
        StoreError
        """
        if self.check(meta["config_hash"], new_store=new_store):
            for p in self.root.iterdir():
                if p.name != LOCK:
                    shutil.rmtree(p) if p.is_dir() and not p.is_symlink() else p.unlink()
        elif self.exists():
            meta = {**meta, "created": self.meta().get("created", meta.get("created"))}
        self.tmp_dir.mkdir(parents=True, exist_ok=True)
        # campaign.json first: until it exists the directory holds only internal names, so a
        # launch starting at the same moment sees an empty directory, not a foreign one.
        text = json.dumps({"format": FORMAT, **meta}, indent=1).encode()
        atomic_write_bytes(self.meta_path, text, self.tmp_dir)
        self._swept = swept_columns(meta)
        self._planes = planes_mode({"config": meta.get("config")})
        for d in (self.jobs_dir, *(self.root / t for t in TABLES)):
            d.mkdir(parents=True, exist_ok=True)

    # --- the lock --------------------------------------------------------------------------

    def lock(self) -> contextlib.AbstractContextManager[None]:
        """Hold the store's lock for the whole write (see :mod:`campaign.store.lock`).

        Raises
        ------
        StoreLockedError
            Another process holds the lock.
        """
        return hold_lock(self.lock_path)

    def lock_holder(self) -> str:
        """Who holds (or last held) the lock, as text."""
        return lock_holder(self.lock_path)

    def is_locked(self) -> bool:
        """True when a launch holds the lock now (a read-only probe)."""
        return is_locked(self.lock_path)

    # --- writing ---------------------------------------------------------------------------

    def data_path(self, table: str, kind: str, job_id: str) -> Path:
        """Where a job's (published) file of ``table`` lives."""
        return self.root / table / f"kind={kind}" / f"{job_id}.parquet"

    def staged_path(self, part: str, job_id: str) -> Path:
        """Where a job's whole file of ``part`` (a table, or ``static_<table>`` for a job's own
        static, :func:`campaign.columns.part_name`) waits to be published."""
        return self.tmp_dir / f"{job_id}.{part}.parquet"

    def write_done(
        self,
        record: dict[str, Any],
        keys: dict[str, Any] | None = None,
        frames: dict[str, pd.DataFrame] | None = None,
        *,
        encoded: dict[str, EncodedPart] | None = None,
    ) -> dict[str, Any]:
        """Store a finished job: stage its files (from ``keys`` and ``frames``, or already
        ``encoded``), commit its record, publish the files; the record written
        (:func:`campaign.store.writing.write_done`)."""
        return write_done(self, record, keys, frames, encoded=encoded)

    def write_failed(self, record: dict[str, Any]) -> None:
        """Store a failed job: remove any data files it left, then write its record."""
        write_failed(self, record)

    def clean(self) -> None:
        """Finish or undo what an interrupted launch left (call it holding :meth:`lock`;
        :func:`campaign.store.writing.clean`)."""
        clean(self)

    def tidy(self) -> None:
        """Remove the temporary directory if nothing is left in it (end of a launch)."""
        if self.tmp_dir.is_dir() and not any(self.tmp_dir.iterdir()):
            self.tmp_dir.rmdir()

    # --- reading ---------------------------------------------------------------------------

    def records(self) -> list[dict[str, Any]]:
        """All readable job-table records (see ``campaign verify`` for unreadable ones)."""
        if not self.jobs_dir.is_dir():
            return []
        recs = (read_record(p) for p in sorted(self.jobs_dir.glob("*.json"), key=str))
        return list(compact_records(r for r in recs if r is not None))

    def done_records(self) -> dict[str, dict[str, Any]]:
        """The records that say 'done', by job id."""
        return {r["job_id"]: r for r in self.records() if r.get("status") == "done"}

    def done_ids(self) -> set[str]:
        """Ids of the jobs that are done: record 'done' and rows of every table published (in
        the job's own files or in compacted files; its own static rows too, if it has them)."""
        records = self.done_records()
        return published_done(records, locate_all(self.root, records))

    def results_key(self, **params: Any) -> str:
        """Hash of the finished job ids and ``params``: derived tables (statistics) computed
        from these results with these parameters carry it, so a stale table is recognised.

        Raises
        ------
        StoreError
            The quick health check (:func:`campaign.store.health.quick_damage`) finds damage:
            no statistics vouch for a damaged store (one line naming the file and the fix).
        """
        self.assert_healthy()
        text = json.dumps({"done": sorted(self.done_ids()), **params}, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def assert_healthy(self) -> None:
        """Raise a one-line :class:`StoreError` naming the first damaged file and the fix if the
        quick health check (one ``stat`` per file, :mod:`campaign.store.health`) finds damage."""
        assert_healthy(self)

    def fault_counts(self) -> dict[str, dict[str, int]]:
        """``{"failed": {fault: n}, "flagged": {flag: n}}``, largest counts first."""
        return fault_counts(self.records(), self.done_ids())

    def envelopes(
        self, filters: list | None = None, columns: list[str] | None = None
    ) -> pd.DataFrame:
        """Per-node envelopes (x, y in m; moments in kN m/m), as ``pandas.read_parquet`` reads
        them; ``filters`` as pyarrow's, e.g. ``[("path", "==", "1"), ("kind", "==", "static")]``.
        A damaged file is a one-line StoreError naming it and the fix."""
        return read_dataset(self, "envelopes", filters, columns)

    def planes(self, filters: list | None = None, columns: list[str] | None = None) -> pd.DataFrame:
        """Per-node, per-plane envelopes (theta in degrees; m_n, m_nt in kN m/m)."""
        return read_dataset(self, "planes", filters, columns)

    def read_job_tables(self, table: str, job_ids: Iterable[str],
                        columns: list[str] | None = None, kind: str | None = None,
                        shared: Iterable[str] = ()) -> dict[str, pa.Table]:
        """Done jobs' rows, one Arrow table per job, whatever the layout, checksums checked
        (:func:`campaign.store.reading.read_job_tables`); ``kind`` 'static' reads the own
        static rows of total jobs that have them; ``shared`` columns (the grid) are decoded
        once where the files' bytes agree."""
        return read_job_tables(self, table, job_ids, columns, kind, shared)

    def to_xarray(self, kind: str, table: str = "envelopes", **select: Any) -> Any:
        """One kind's rows as xarray (:func:`campaign.store.xarray.to_xarray`)."""
        from campaign.store.xarray import to_xarray

        return to_xarray(self, kind, table, **select)

    def jobs(self, params: bool = False) -> pd.DataFrame:
        """The job table: one row per finished job (identity, keys, status, reason, timings, ...).

        Parameters
        ----------
        params : bool
            Also give the full physical parameters as columns ``bridge.*``, ``vehicle.*``,
            ``solver.*``, ``road.*``.
        """
        return job_frame(self.records(), params)

    def status(self) -> pd.DataFrame:
        """Per scenario: planned, done, failed, remaining and flagged job counts."""
        return status_table(self.meta()["planned"], self.records(), self.done_ids())

    def job_table(self) -> JobTable:
        """The writer of ``jobs.parquet``, holding the present records."""
        return JobTable(self.root / JOB_TABLE, self.tmp_dir, self.records())


class StoreSnapshot(Store):
    """A store read as of one moment: its job records and done ids are read once.

    For a reader that asks for them many times over one piece of work (a report reads the
    records for the statistics' key, the status line, the faults and the parameter tables);
    records published after the first read are not seen. Writers use :class:`Store`.
    """

    def __init__(self, root: str | os.PathLike[str]):
        super().__init__(root)
        self._records: list[dict[str, Any]] | None = None
        self._done: set[str] | None = None
        self._healthy = False

    def records(self) -> list[dict[str, Any]]:
        """The records of the first call (shallow copies: callers may change them)."""
        if self._records is None:
            self._records = super().records()
        return [dict(r) for r in self._records]

    def done_ids(self) -> set[str]:
        """The done ids of the first call."""
        if self._done is None:
            self._done = super().done_ids()
        return set(self._done)

    def assert_healthy(self) -> None:
        """The health check (as :meth:`Store.assert_healthy`), whose look at the store also
        gives the snapshot's records and done ids when they have not been read yet; once
        passed, it holds for the snapshot (a report's key is taken twice when it recomputes
        the statistics, and one look at thousands of records costs seconds)."""
        if self._healthy:
            return
        view = assert_healthy(self)
        self._healthy = True
        if self._records is None:
            self._records = view.records
        if self._done is None:
            self._done = view.done


def open_store(path: str | os.PathLike[str]) -> Store:
    """Open an existing campaign store for reading.

    Raises
    ------
    StoreError
        The directory is not a campaign store.
    """
    store = Store(path)
    if not store.exists():
        raise StoreError(f"{store.root}: not a campaign store (no {META})")
    return store

