"""How a job's results enter the store, so that a SIGKILL at any instant leaves it consistent.

Writing a done job: (1) *stage*: each data file is written to ``.tmp`` under a temporary name,
fsynced, renamed to ``.tmp/<job_id>.<part>.parquet``, and its size and hash taken (a launch's
workers encode the files, :func:`encode_parts`; this process writes them); (2)
*commit*: the job record, with those digests, is written the same way into ``jobs/``; (3)
*publish*: the staged files are renamed into the datasets. A data file is visible only once its
job's record says 'done', and a job is done exactly when its record says so *and* its rows are
published (:meth:`campaign.store.Store.done_ids`). :func:`clean` (start of a launch) publishes
the staged files of committed jobs and drops temporary files and data files without a done
record. One file per job and part, named by the job id, so a rerun replaces and never
duplicates. The caller holds the store's lock.
"""

from __future__ import annotations

import io
import json
import shutil
from typing import TYPE_CHECKING, Any, NamedTuple

from campaign.columns import KINDS, TABLES, job_parts, own_static_part, part_name
from campaign.store.atomic import atomic_write_bytes, fsync_dir
from campaign.store.checksums import digest_bytes
from campaign.store.compacted import read_manifest, visible_files
from campaign.store.layout import Columns, json_default, to_arrow, write_parquet

if TYPE_CHECKING:
    import pandas as pd
    import pyarrow as pa

    from campaign.store.store import Store


class EncodedPart(NamedTuple):
    """One data file of a done job, Parquet-encoded: its bytes and number of rows."""

    data: bytes
    rows: int


def encode_parts(record: dict[str, Any], keys: dict[str, Any],
                 frames: dict[str, Columns], schemas: dict[str, pa.Schema]
                 ) -> dict[str, EncodedPart]:
    """The Parquet files of a done job, encoded in memory (no I/O: any process may do it, e.g.
    the worker that ran the job).

    Parameters
    ----------
    record : dict
        Needs ``job_id`` and ``kind`` (and ``own_static`` True for a total job that stores its
        own static envelopes).
    keys, frames
        As for :func:`write_done` (a frame may also be a mapping of column name -> array).
    schemas : dict
        Table -> the store's schema of its files (:meth:`campaign.store.Store.schema`).

    Returns
    -------
    dict
        Part name -> :class:`EncodedPart`, in the order of :func:`campaign.columns.job_parts`.
    """
    job_id, kind = record["job_id"], record["kind"]
    parts = {}
    for table, part_kind in job_parts(record):
        part = part_name(table, part_kind, kind)
        arrow = to_arrow(frames[part], {**keys, "job_id": job_id}, schemas[table])
        buffer = io.BytesIO()
        write_parquet(arrow, buffer)
        parts[part] = EncodedPart(buffer.getvalue(), arrow.num_rows)
    return parts


def write_done(
    store: Store, record: dict[str, Any], keys: dict[str, Any] | None = None,
    frames: dict[str, pd.DataFrame] | None = None, *,
    encoded: dict[str, EncodedPart] | None = None,
) -> dict[str, Any]:
    """Stage a finished job's files, commit its record, publish the files.

    Parameters
    ----------
    store : Store
        The store (its lock held).
    record : dict
        Job-table record; needs ``job_id`` and ``kind`` (and ``own_static`` True for a
        total job that stores its own static envelopes).
    keys : dict
        Values of the key columns (path, speed, seed, road_class, damping_ratio and the
        store's swept keys; a swept key left out is null).
    frames : dict
        Part name (:func:`campaign.columns.part_name`: the table, or ``static_<table>``
        for a job's own static) -> values frame (x, y[, theta] and the moment columns).
    encoded : dict, optional
        The files already encoded (:func:`encode_parts`, with this store's schemas), instead
        of ``keys`` and ``frames``.

    Returns
    -------
    dict
        The record written: ``record`` with ``rows_<part>`` and the ``files`` digests.
    """
    if encoded is None:
        encoded = encode_parts(record, keys or {}, frames or {},
                               {t: store.schema(t) for t in TABLES})
    expected = [part_name(t, k, record["kind"]) for t, k in job_parts(record)]
    if list(encoded) != expected:
        raise ValueError(f"job {record['job_id']}: encoded parts {list(encoded)} are not "
                         f"the parts its record says it has, {expected}")
    rows: dict[str, Any] = {}
    files = {}
    for part, enc in encoded.items():
        rows[f"rows_{part}"] = enc.rows
        atomic_write_bytes(store.staged_path(part, record["job_id"]), enc.data, store.tmp_dir)
        files[part] = digest_bytes(enc.data).as_dict()
    fsync_dir(store.tmp_dir)
    written = {**record, **rows, "files": files}
    write_record(store, written)  # the commit
    fsync_dir(store.jobs_dir)
    publish(store, written)
    return written


def publish(store: Store, record: dict[str, Any]) -> None:
    """Rename a committed job's staged files into the datasets (those still staged)."""
    job_id = record["job_id"]
    for table, kind in job_parts(record):
        staged = store.staged_path(part_name(table, kind, record["kind"]), job_id)
        if staged.is_file():
            dest = store.data_path(table, kind, job_id)
            dest.parent.mkdir(parents=True, exist_ok=True)
            staged.replace(dest)


def write_failed(store: Store, record: dict[str, Any]) -> None:
    """Store a failed job: remove any data files it left, then write its record."""
    for table in TABLES:
        for part in (table, own_static_part(table)):
            store.staged_path(part, record["job_id"]).unlink(missing_ok=True)
        for kind in KINDS:
            store.data_path(table, kind, record["job_id"]).unlink(missing_ok=True)
    write_record(store, record)


def write_record(store: Store, record: dict[str, Any]) -> None:
    """Atomically write a job-table record (``jobs/<job_id>.json``)."""
    text = json.dumps(record, indent=1, default=json_default)
    atomic_write_bytes(store.jobs_dir / f"{record['job_id']}.json", text.encode(), store.tmp_dir)


def clean(store: Store) -> None:
    """Finish or undo what an interrupted launch left.

    Publishes the staged files of committed (done) jobs, then drops temporary files and the
    data files of jobs that are not done. Compacted files are left to
    :func:`campaign.store.repair.heal_compacted`.
    """
    done_records = [r for r in store.records() if r.get("status") == "done"]
    for r in done_records:
        publish(store, r)
    shutil.rmtree(store.tmp_dir, ignore_errors=True)
    published = store.done_ids()
    done = {(kind, r["job_id"]) for r in done_records if r["job_id"] in published
            for _, kind in job_parts(r)}
    compacted = set(read_manifest(store.root)["files"])
    for table in TABLES:
        for f in visible_files(store.root, table):
            if f.relative_to(store.root).as_posix() in compacted:
                continue
            if (f.parent.name.removeprefix("kind="), f.stem) not in done:
                f.unlink()
