"""``campaign compact``: merge the finished jobs' files into one file per table, kind and
scenario, so that a store of thousands of jobs is a few dozen files.

Each merged file holds the rows of its scenario's jobs one job after the other (by seed), in row
groups of at most ``ROW_GROUP_ROWS`` rows, written like the jobs' own files (same columns, zstd,
page checksums). The manifest ``compaction.json`` (:mod:`campaign.store.compacted`) gives each
merged file's size, hash and the row range of every job in it. Every source file's hash
is checked before its rows are copied: nothing damaged is ever merged.

Crash safety: a partition directory (``<table>/kind=<kind>``) is rebuilt whole in ``.tmp``
(merged files, and hard links of merged files that do not change), then (1) the manifest is
rewritten listing the old and the new files (the commit), (2) the new directory and the old are
swapped in one atomic step (:func:`campaign.store.atomic.exchange_dirs`), (3) the old one is
removed and (4) the manifest loses the entries of files no longer there. Readers see the old
rows or the same rows merged, never both nor neither, whatever kills the compaction; leftovers
are notes for ``campaign verify`` and removed by the next launch or compaction. It holds the
store's lock, like a launch.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from campaign.columns import KINDS, SCENARIO_KEYS, TABLES, job_parts
from campaign.errors import StoreError, StoreWriteError
from campaign.store import atomic
from campaign.store.checksums import digest_file
from campaign.store.compacted import (
    Location,
    locate,
    read_manifest,
    visible_files,
    write_manifest,
)
from campaign.store.health import damage_line, quick_damage
from campaign.store.layout import parquet_options
from campaign.store.reading import read_checked
from campaign.store.store import Store, open_store

ROW_GROUP_ROWS = 1 << 16
"""Rows per row group of a merged file, at most (65536)."""


@dataclass(frozen=True)
class CompactSummary:
    """What a compaction did: data files and bytes of the datasets before and after.

    Attributes
    ----------
    root : Path
    jobs : int
        Done jobs in the store.
    files_before, files_after : int
        Visible data files of both tables.
    bytes_before, bytes_after : int
        Their total size (bytes).
    written : int
        Merged files written by this compaction.
    """

    root: Path
    jobs: int
    files_before: int
    files_after: int
    bytes_before: int
    bytes_after: int
    written: int

    def __str__(self) -> str:
        return (f"{self.root}: {self.jobs} done jobs; data files {self.files_before} -> "
                f"{self.files_after} ({self.written} written), {_mib(self.bytes_before)} -> "
                f"{_mib(self.bytes_after)}")


def _mib(n: int) -> str:
    """Bytes as MiB."""
    return f"{n / 2**20:.1f} MiB"


def _data_size(st: Store) -> tuple[int, int]:
    """Visible data files of both tables and their total bytes."""
    files = [p for t in TABLES for p in visible_files(st.root, t)]
    return len(files), sum(p.stat().st_size for p in files)


def compact_store(path: str | os.PathLike[str]) -> CompactSummary:
    """Merge every done job's rows into one file per table, kind and scenario.

    Raises
    ------
    StoreError
        Not a store, another launch holds its lock, a damaged store (nothing is merged from it:
        ``campaign verify --repair`` first), or a file system without atomic exchange.
    """
    st = open_store(path)
    with st.lock():
        st.clean()
        damage = quick_damage(st)
        if damage:
            raise StoreError(f"not compacted: {damage_line(st.root, damage)}")
        files_before, bytes_before = _data_size(st)
        try:
            written = sum(_compact_partition(st, t, k) for t in TABLES for k in KINDS)
        except OSError as exc:
            where = f" ({exc.filename})" if exc.filename else ""
            raise StoreWriteError(
                f"{st.root}: compaction stopped: {exc.strerror or type(exc).__name__}{where}; "
                "the store reads the same rows (partitions not yet swapped are unchanged)"
            ) from None
        st.job_table().write()
        st.tidy()
        files_after, bytes_after = _data_size(st)
    return CompactSummary(st.root, len(st.done_ids()), files_before, files_after, bytes_before,
                          bytes_after, written)


def _scenario_keys(st: Store) -> tuple[str, ...]:
    """The keys of a scenario: the fixed ones, then the store's swept keys."""
    return (*SCENARIO_KEYS, *st.swept())


def _scenario_of(rec: dict[str, Any], keys: tuple[str, ...]) -> tuple:
    """The scenario of a job (its merged file): fixed keys from the record, swept keys from
    its ``scenario`` (None for a key the job does not sweep)."""
    cell = rec.get("scenario") or {}
    return tuple(rec.get(k) if k in SCENARIO_KEYS else cell.get(k) for k in keys)


def _scenario_name(scenario: dict[str, Any]) -> str:
    """A short stable name of a scenario (hash of its keys)."""
    text = json.dumps(scenario, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:8]


def _groups(st: Store, table: str, kind: str) -> dict[tuple, list[Location]]:
    """Locations of the rows of one partition (done jobs of that kind, and the own statics of
    total jobs in the static one), by scenario, jobs by seed then id."""
    records = st.done_records()
    found = locate(st.root, table, records, read_manifest(st.root))
    keys = _scenario_keys(st)
    groups: dict[tuple, list[Location]] = {}
    for job_id, rec in records.items():
        for loc in found.get(job_id, []):
            if loc.kind == kind and (table, kind) in job_parts(rec):
                groups.setdefault(_scenario_of(rec, keys), []).append(loc)
    order = {j: (int(r.get("seed", 0)), j) for j, r in records.items()}
    return {s: sorted(locs, key=lambda loc: order[loc.job_id]) for s, locs in groups.items()}


def _merged_already(locs: list[Location], manifest: dict[str, Any], root: Path) -> bool:
    """True when a scenario's jobs are exactly the jobs of one merged file."""
    paths = {loc.path for loc in locs}
    if len(paths) != 1 or not locs[0].compacted:
        return False
    entry = manifest["files"][locs[0].path.relative_to(root).as_posix()]
    return len(entry["jobs"]) == len(locs)


def _compact_partition(st: Store, table: str, kind: str) -> int:
    """Rebuild one partition directory merged and swap it in; merged files written."""
    part = st.root / table / f"kind={kind}"
    groups = _groups(st, table, kind) if part.is_dir() else {}
    manifest = read_manifest(st.root)
    todo = {s: locs for s, locs in groups.items() if not _merged_already(locs, manifest, st.root)}
    if not todo:
        return 0
    build = st.tmp_dir / f"compact-{table}-{kind}"
    shutil.rmtree(build, ignore_errors=True)
    build.mkdir(parents=True)
    entries = {}
    for scenario, locs in groups.items():
        if scenario in todo:
            name, entry = _merge(st, table, scenario, locs, build)
        else:
            name = locs[0].path.name
            os.link(locs[0].path, build / name)
            entry = manifest["files"][locs[0].path.relative_to(st.root).as_posix()]
        entries[f"{table}/kind={kind}/{name}"] = entry
    atomic.fsync_dir(build)
    write_manifest(st.root, {**manifest["files"], **entries}, st.tmp_dir)  # the commit
    atomic.exchange_dirs(build, part)
    atomic.fsync_dir(part.parent)
    shutil.rmtree(build)  # the old directory, now at the build path
    kept = {rel: e for rel, e in read_manifest(st.root)["files"].items()
            if (st.root / rel).is_file()}
    write_manifest(st.root, kept, st.tmp_dir)
    return len(todo)


def _job_tables(st: Store, table: str, locs: list[Location]) -> Iterator[tuple[str, pa.Table]]:
    """Each job's rows, from sources whose hash is checked (each source read once)."""
    cache: dict[Path, pa.Table] = {}
    for loc in locs:
        if loc.path not in cache:
            cache.clear()
            cache[loc.path] = read_checked(loc.path, loc.digest, None, st.root)
        data = cache[loc.path]
        yield loc.job_id, data if loc.rows is None else data.slice(loc.offset, loc.rows)


def _merge(st: Store, table: str, scenario: tuple, locs: list[Location], build: Path
           ) -> tuple[str, dict[str, Any]]:
    """Write one scenario's merged file into ``build``; its name and manifest entry."""
    schema = st.schema(table)
    scen = dict(zip(_scenario_keys(st), scenario, strict=True))
    jobs: list[list[Any]] = []
    tmp = build / "merging.parquet"

    def write(fh: Any) -> None:
        with pq.ParquetWriter(fh, schema, **parquet_options(schema.names)) as writer:
            pending: list[pa.Table] = []
            for job_id, rows in _job_tables(st, table, locs):
                jobs.append([job_id, sum(j[2] for j in jobs), rows.num_rows])
                pending.append(rows)
                pending = _flush(writer, pending, final=False)
            _flush(writer, pending, final=True)

    atomic.atomic_write(tmp, write, build)
    digest = digest_file(tmp)
    name = f"{_scenario_name(scen)}-{digest.hexdigest[:12]}.parquet"
    os.replace(tmp, build / name)
    entry = {**digest.as_dict(), "rows": sum(j[2] for j in jobs), "row_group_rows": ROW_GROUP_ROWS,
             "scenario": scen, "jobs": jobs}
    return name, entry


def _flush(writer: pq.ParquetWriter, pending: list[pa.Table], final: bool) -> list[pa.Table]:
    """Write whole row groups of the buffered rows (all of them if ``final``); the rest."""
    n = sum(t.num_rows for t in pending)
    if n < ROW_GROUP_ROWS and not final or n == 0:
        return pending
    combined = pa.concat_tables(pending)
    full = n if final else n - n % ROW_GROUP_ROWS
    writer.write_table(combined.slice(0, full), row_group_size=ROW_GROUP_ROWS)
    return [] if full == n else [combined.slice(full)]


__all__ = ["ROW_GROUP_ROWS", "CompactSummary", "compact_store"]
