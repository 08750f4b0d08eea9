"""How a job's results enter the store, so that a SIGKILL at any instant leaves it consistent.

Writing a done job: (1) *stage*: each data file is written to ``.tmp`` under a temporary name,
fsynced, renamed to ``.tmp/<job_id>.<part>.parquet``, and its size and hash taken; (2)
*commit*: the job record, with those digests, is written the same way into ``jobs/``; (3)
*publish*: the staged files are renamed into the datasets. A data file is visible only once its
job's record says 'done', and a job is done exactly when its record says so *and* its rows are
published (:meth:`campaign.store.Store.done_ids`). :func:`clean` (start of a launch) publishes
the staged files of committed jobs and drops temporary files and data files without a done
record. One file per job and part, named by the job id, so a rerun replaces and never
duplicates. The caller holds the store's lock.
"""

from __future__ import annotations

import json
import shutil
from typing import TYPE_CHECKING, Any

from campaign.columns import KINDS, TABLES, job_parts, own_static_part, part_name
from campaign.store.atomic import atomic_write, atomic_write_bytes, fsync_dir
from campaign.store.checksums import digest_file
from campaign.store.compacted import read_manifest, visible_files
from campaign.store.layout import json_default, to_arrow, write_parquet

if TYPE_CHECKING:
    import pandas as pd

    from campaign.store.store import Store


def write_done(
    store: Store, record: dict[str, Any], keys: dict[str, Any], frames: dict[str, pd.DataFrame]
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

    Returns
    -------
    dict
        The record written: ``record`` with ``rows_<part>`` and the ``files`` digests.
    """
    job_id, kind = record["job_id"], record["kind"]
    rows: dict[str, Any] = {}
    files = {}
    for table, part_kind in job_parts(record):
        part = part_name(table, part_kind, kind)
        arrow = to_arrow(frames[part], {**keys, "job_id": job_id}, store.schema(table))
        rows[f"rows_{part}"] = arrow.num_rows
        staged = store.staged_path(part, job_id)
        atomic_write(staged, lambda fh, t=arrow: write_parquet(t, fh), store.tmp_dir)
        files[part] = digest_file(staged).as_dict()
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
