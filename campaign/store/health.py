"""The quick health check of a store: what one ``stat`` per file can tell.

``campaign status`` and ``campaign launch`` run it (``campaign verify`` reads and hashes every
file instead): unreadable job records, done jobs whose rows are missing, stored twice, or whose
file has not the recorded size, and visible rows of jobs that are not done. A flipped byte that
keeps the size is only found by ``campaign verify`` and by the reads that hash the file
(:func:`campaign.store.reading.read_job_tables`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from campaign.columns import TABLES, job_parts, part_name
from campaign.errors import StoreError
from campaign.store.checksums import Digest, size_mismatch
from campaign.store.compacted import locate, published_done, read_manifest, visible_files
from campaign.store.layout import compact_records, read_record
from campaign.store.reading import fix_hint

if TYPE_CHECKING:
    from campaign.store.store import Store


@dataclass(frozen=True)
class HealthView:
    """What one look of the health check saw.

    Attributes
    ----------
    damage : list of str
        The problems (see :func:`quick_damage`).
    records : list of dict
        Every readable job record, in file-name order (as :meth:`Store.records` gives them).
    done : set of str
        The done jobs as of this look: a done record and every part's rows visible (as
        :meth:`Store.done_ids` finds them).
    """

    damage: list[str]
    records: list[dict[str, Any]]
    done: set[str]


def quick_damage(store: Store) -> list[str]:
    """Problems found by ``stat`` alone, one line each (``<file>: <problem>``), sorted.

    Safe while a launch writes the store: the files are listed before the records are read
    (a visible file's record is committed before the file is published), and a problem is
    reported only if a second look finds it again.

    Raises
    ------
    StoreError
        ``campaign.json`` or the compaction manifest is unreadable.
    """
    return health_view(store).damage


def health_view(store: Store) -> HealthView:
    """:func:`quick_damage` with the records and done jobs its (last) look saw, for a reader
    that needs them too (:class:`~campaign.store.store.StoreSnapshot`: one listing and one
    read of the records instead of three)."""
    first = _damage(store)
    return _damage(store) if first.damage else first


def _damage(store: Store) -> HealthView:
    """One look: list the files, then read the manifest and the records."""
    store.meta()
    listed = {t: visible_files(store.root, t) for t in TABLES}
    manifest = read_manifest(store.root)
    found = {t: locate(store.root, t, {}, manifest, listed[t]) for t in TABLES}
    out = []
    records, readable = {}, []
    paths = sorted(store.jobs_dir.glob("*.json"), key=str) if store.jobs_dir.is_dir() else []
    for p, rec in zip(paths, compact_records(map(read_record, paths)), strict=True):
        if rec is None:
            out.append(f"jobs/{p.name}: unreadable job record")
            continue
        readable.append(rec)
        if rec.get("status") == "done":
            records[rec["job_id"]] = rec
    done = published_done(records, found)
    for table in TABLES:
        for job_id, places in found[table].items():
            if job_id not in records:
                rel = places[0].path.relative_to(store.root).as_posix()
                out.append(f"{rel}: rows of job {job_id}, which has no done record")
        for job_id, rec in records.items():
            for kind in (k for t, k in job_parts(rec) if t == table):
                out += _job_damage(store, table, kind, rec, found[table].get(job_id, []))
    return HealthView(sorted(set(out)), readable, done)


def _job_damage(store: Store, table: str, kind: str, rec: dict, places: list) -> list[str]:
    """What ``stat`` finds wrong with one done job's rows of ``table`` in partition ``kind``
    (its own kind, or 'static' for its own static)."""
    job_id, part = rec["job_id"], part_name(table, kind, rec["kind"])
    mine = [loc for loc in places if loc.kind == kind]
    if not mine:
        own = store.data_path(table, kind, job_id)
        if store.staged_path(part, job_id).is_file() or own.is_file():
            return []  # committed, published since the listing or by the next launch
        return [f"{own.relative_to(store.root).as_posix()}: missing (the {table} rows of done "
                f"job {job_id})"]
    if len(mine) > 1:
        return [f"{mine[1].path.relative_to(store.root).as_posix()}: rows of job {job_id} "
                "stored twice"]
    loc = mine[0]
    digest = loc.digest if loc.compacted else Digest.from_dict((rec.get("files") or {}).get(part))
    problem = size_mismatch(loc.path, digest)
    return [f"{loc.path.relative_to(store.root).as_posix()}: {problem}"] if problem else []


def damage_line(root: Path, damage: list[str]) -> str:
    """One line for a damaged store: the first problem, how many more, and the fix."""
    more = f" (and {len(damage) - 1} more)" if len(damage) > 1 else ""
    return f"{root}/{damage[0]}{more}; {fix_hint(root)}"


def assert_healthy(store: Store) -> HealthView:
    """Raise a one-line :class:`StoreError` if :func:`quick_damage` finds anything; else what
    the check saw (:func:`health_view`)."""
    view = health_view(store)
    if view.damage:
        raise StoreError(damage_line(store.root, view.damage))
    return view


__all__ = ["HealthView", "assert_healthy", "damage_line", "health_view", "quick_damage"]
