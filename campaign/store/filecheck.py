"""What ``campaign verify`` checks in one data file: its size and hash against the record or
the compaction manifest, that it decodes (page checksums verified), its columns, and for each
job it holds: the rows its record states, all of that job, none repeated, finite values.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from campaign.columns import GRID_COLUMNS, VALUE_COLUMNS, part_name
from campaign.store.checksums import Digest, mismatch
from campaign.store.layout import table_schema


@dataclass(frozen=True)
class Slice:
    """One job's rows in a file: its record, first row, row count (None: the whole file) and
    the file's partition (None: the job's own kind; 'static' for a total job's own static)."""

    record: dict[str, Any]
    offset: int
    rows: int | None
    kind: str | None = None

    def part(self, table: str) -> str:
        """The part of the job these rows of ``table`` are (:func:`campaign.columns.part_name`)."""
        return part_name(table, self.kind or self.record["kind"], self.record["kind"])


def file_problems(path: Path, table: str, digest: Digest | None, jobs: list[Slice],
                  swept: dict[str, str] | None = None) -> list[str]:
    """What is wrong with one data file (empty list: nothing); ``swept``: the store's swept
    columns (:func:`campaign.store.layout.swept_columns`)."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        return [f"unreadable ({exc.strerror or type(exc).__name__})"]
    bad = mismatch(raw, digest)
    try:
        data = pq.read_table(pa.BufferReader(raw), page_checksum_verification=True)
    except Exception as exc:  # any decoding failure means a torn, altered or foreign file
        reason = f"unreadable ({type(exc).__name__}: {' '.join(str(exc).split())[:100]})"
        return [f"{bad}; {reason}" if bad else reason]
    if bad:
        return [bad]
    schema = table_schema(table, swept)
    if [(f.name, f.type) for f in data.schema] != [(f.name, f.type) for f in schema]:
        return [f"columns {data.schema.names} are not those of the {table} table"]
    problems = []
    covered = sum(s.rows for s in jobs if s.rows is not None)
    if jobs and jobs[0].rows is not None and covered != data.num_rows:
        problems.append(f"{data.num_rows} rows, the manifest places {covered}")
    for s in jobs:
        problems += _slice_problems(data, table, s)
    keys = data.select(["job_id", *GRID_COLUMNS[table]]).to_pandas()
    if keys.duplicated().any():
        problems.append(f"{int(keys.duplicated().sum())} repeated rows")
    bad_cols = [c for c in VALUE_COLUMNS[table] if not _finite(data.column(c))]
    if bad_cols:
        problems.append(f"non-finite values in {', '.join(bad_cols)}")
    return problems


def _slice_problems(data: pa.Table, table: str, s: Slice) -> list[str]:
    """The rows of one job: count as its record says, key columns all of that job."""
    rec = s.record
    n = data.num_rows if s.rows is None else s.rows
    part = data.slice(s.offset, n)
    problems = []
    expected = expected_rows(rec, s.part(table))
    if expected is not None and n != expected:
        problems.append(f"{n} rows of job {rec['job_id']}, its record says {expected}")
    if part.num_rows != n:
        problems.append(f"job {rec['job_id']}: rows {s.offset}..{s.offset + n} are not there")
    for col in ("job_id", "path", "seed", "speed"):
        want = rec.get(col)
        values = part.column(col).unique().to_pylist()
        if want is not None and part.num_rows and values != [want]:
            problems.append(f"column {col} holds {values[:3]}, not {want!r}")
    return problems


def expected_rows(rec: dict[str, Any], table: str) -> int | None:
    """Rows a job has in ``table`` (or part ``static_<table>``): from the record, else (older
    records) one per node for the envelopes and unknown for the planes."""
    if rec.get(f"rows_{table}") is not None:
        return int(rec[f"rows_{table}"])
    if table == "envelopes" and rec.get("n_nodes") is not None:
        return int(rec["n_nodes"])
    return None


def _finite(column: pa.ChunkedArray) -> bool:
    """True when every non-null value is finite."""
    if column.null_count == len(column):
        return True
    return bool(pc.all(pc.is_finite(column)).as_py())


__all__ = ["Slice", "expected_rows", "file_problems"]
