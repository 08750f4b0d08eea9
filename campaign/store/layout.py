"""The store's layout on disk: names, the Arrow schema of each table, how files are written.

The store knows nothing of physics: its tables' value columns come from :mod:`campaign.columns`.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import IO, Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from campaign.columns import (
    ENVELOPE_COLUMNS,
    GRID_COLUMNS,
    KINDS,
    PLANE_COLUMNS,
    SWEPT,
    SWEPT_TYPES,
    TABLES,
    VALUE_COLUMNS,
    WOOD_ARMER,
)
from campaign.errors import StoreError

FORMAT = 1
"""Version of the store layout (``campaign.json``'s ``format``)."""
META = "campaign.json"
LOCK = ".lock"
TMP = ".tmp"
STATS_DIR = "stats"
STATS_MANIFEST = "manifest.json"
"""The file of ``stats/`` written last: its tables are complete when it is there
(:mod:`campaign.stats.folder` writes and reads it)."""
QUARANTINE = "quarantine"
"""Where ``campaign verify --repair`` moves damaged files (never read as results)."""
JOB_TABLE = "jobs.parquet"
"""The job table as one Parquet file (:mod:`campaign.store.jobtable`)."""
INTERNAL = (LOCK, TMP)
"""Names under the store directory that are not results (a directory holding only these is
as good as empty)."""
TABLES_LOCK = ".lock"
"""The lock file of a directory of tables such as ``stats/`` (held while they are written)."""
STATUS_KEYS = ("kind", "path", "speed", "road_class", "damping_ratio")
"""Columns of the planned-job list that ``campaign status`` groups by."""

_KEYS = [
    ("path", pa.string()),
    ("speed", pa.float64()),
    ("seed", pa.int64()),
    ("job_id", pa.string()),
    ("road_class", pa.string()),
    ("damping_ratio", pa.float64()),
]
SCHEMAS = {
    "envelopes": pa.schema(
        _KEYS
        + [("x", pa.float64()), ("y", pa.float64())]
        + [(c, pa.float64()) for c in ENVELOPE_COLUMNS + WOOD_ARMER]
    ),
    "planes": pa.schema(
        _KEYS
        + [("x", pa.float64()), ("y", pa.float64()), ("theta", pa.int16())]
        + [(c, pa.float32()) for c in PLANE_COLUMNS]
    ),
}
"""Columns of each table's files (``kind`` comes from the partition directory).

The plane envelopes are stored in float32: the engine sweeps the planes in float32 (error below
1e-6 of the moment, see :func:`campaign.physics.moments.planes.plane_envelopes`), so float64 would
only
double the largest table. ``wa_*`` are the exact Wood-Armer design envelopes (null for a beam).
"""
assert set(SCHEMAS) == set(TABLES)
_VALUES = {c for cols in VALUE_COLUMNS.values() for c in cols}
_DICTIONARY = {c for cols in GRID_COLUMNS.values() for c in cols} | {"seed"}
_ARROW_TYPES = {"float64": pa.float64(), "string": pa.string()}
assert set(_ARROW_TYPES) == set(SWEPT_TYPES)


def swept_columns(meta: dict[str, Any]) -> dict[str, str]:
    """The swept columns of a store (dotted key -> type name) from its ``campaign.json``
    contents; empty for a campaign without sweeps beyond the fixed keys.

    Raises
    ------
    StoreError
        A swept column of unknown type (one line).
    """
    swept = meta.get(SWEPT) or {}
    bad = [k for k, t in swept.items() if t not in _ARROW_TYPES]
    if not isinstance(swept, dict) or bad:
        raise StoreError(f"{META}: swept column {bad[:1]} has a type other than {SWEPT_TYPES}")
    return dict(swept)


def table_schema(table: str, swept: dict[str, str] | None = None) -> pa.Schema:
    """The schema of a table's files: ``SCHEMAS[table]`` with one column per swept key after
    the key columns (before the grid columns), in the store's sweep order."""
    base = SCHEMAS[table]
    if not swept:
        return base
    at = base.get_field_index("x")
    fields = list(base)
    extra = [pa.field(k, _ARROW_TYPES[t]) for k, t in swept.items()]
    return pa.schema(fields[:at] + extra + fields[at:])


Columns = Mapping[str, np.ndarray] | pd.DataFrame
"""A job's value table: column name -> values (one per row), or a frame of them."""


def to_arrow(frame: Columns, keys: dict[str, Any], schema: pa.Schema) -> pa.Table:
    """Table of ``schema``: key columns repeated, values from ``frame``, absent ones null.

    NaN in a value column is null: a value not kept (the planes of a lean crossing,
    :mod:`campaign.store.lean`).
    """
    values = _value_arrays(frame)
    n = len(next(iter(values.values()))) if values else len(frame)
    columns = []
    for fld in schema:
        if fld.name in keys:
            value = keys[fld.name]
            if value is None:
                columns.append(pa.nulls(n, fld.type))
            else:
                columns.append(pa.repeat(pa.scalar(_typed(value, fld.type), fld.type), n))
        elif fld.name in values:
            array = pa.array(values[fld.name], from_pandas=True)
            columns.append(array.cast(fld.type, safe=False))
        else:
            columns.append(pa.nulls(n, fld.type))
    return pa.Table.from_arrays(columns, schema=schema)


def _value_arrays(frame: Columns) -> dict[str, np.ndarray]:
    """The columns of a value table as numpy arrays."""
    if isinstance(frame, pd.DataFrame):
        return {c: frame[c].to_numpy() for c in frame.columns}
    return {c: np.asarray(v) for c, v in frame.items()}


def _typed(value: Any, typ: pa.DataType) -> Any:
    """A key value as a column of ``typ`` holds it (a swept number as float, any other as
    text)."""
    if pa.types.is_string(typ) and not isinstance(value, str):
        return str(value)
    if pa.types.is_floating(typ):
        return float(value)
    return value


def parquet_options(names: list[str]) -> dict[str, Any]:
    """Writer options of the data files: zstd, the grid columns (x, y, theta) and the seed
    dictionary-encoded, moments byte-stream-split (lossless, ~half size), and a CRC-32
    checksum in every page header (Parquet format specification, ``PageHeader.crc``), checked
    by the store's reads. The other key columns (text and floats) hold one value per file:
    plain-encoded, zstd reduces them to a few hundred bytes and they write faster than through
    a dictionary (about 3 ms less for a plate job's planes file); a plain integer column would
    not (24 kB instead of 0.8 kB there)."""
    return {"compression": "zstd", "use_dictionary": [c for c in names if c in _DICTIONARY],
            "use_byte_stream_split": [c for c in names if c in _VALUES],
            "write_page_checksum": True}


def write_parquet(table: pa.Table, fh: IO[bytes]) -> None:
    """Write one job's Parquet file (options of :func:`parquet_options`)."""
    pq.write_table(table, fh, **parquet_options(table.column_names))


def read_record(path: Path) -> dict[str, Any] | None:
    """A job record, or None if the file is unreadable or not a record of its name."""
    try:
        rec = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    ok = isinstance(rec, dict) and rec.get("job_id") == path.stem and rec.get("kind") in KINDS
    return rec if ok else None


SHARED_PARAMS = 8
"""Distinct values of each shared mapping (``params``, ``scenario``, ``draws``) that
:func:`compact_records` compares a record's with (the latest)."""

SHARED_MAPPINGS = ("params", "scenario", "draws")
"""Record fields whose mappings repeat from job to job (a scenario's jobs share them)."""


def _interned(value: Any) -> Any:
    """A record's value with its text, and the keys and text of a nested mapping, interned."""
    if isinstance(value, str):
        return sys.intern(value)
    if isinstance(value, dict):
        return {sys.intern(k): _interned(v) for k, v in value.items()}
    return value


def compact_records(records: Iterable[dict[str, Any] | None]
                    ) -> Iterator[dict[str, Any] | None]:
    """The records as they are read, held compactly (an unreadable record, None, is passed on):
    equal ``SHARED_MAPPINGS`` held once (read-only), and every key and text value interned.

    A record read from JSON holds its own copy of every key and text (about 5.6 kB of Python
    objects besides its ``params``, itself about 8 kB); compacted, about 2.3 kB, so a report's
    look at 10^5 records holds 0.23 GB rather than 0.56 GB (and 1.4 GB with their ``params``).
    Each shared mapping is compared with the last ``SHARED_PARAMS`` distinct ones seen, so a
    campaign whose every job draws its own parameters costs a few comparisons per record.
    """
    seen: dict[str, list[dict[str, Any]]] = {k: [] for k in SHARED_MAPPINGS}
    for rec in records:
        if rec is None:
            yield rec
            continue
        out = {}
        for key, value in rec.items():
            if key in seen and isinstance(value, dict):
                same = next((v for v in seen[key] if v == value), None)
                if same is None:
                    same = _interned(value)
                    seen[key] = [same, *seen[key][: SHARED_PARAMS - 1]]
                value = same
            else:
                value = _interned(value)
            out[sys.intern(key)] = value
        yield out


def why(exc: BaseException) -> str:
    """Short reason of an I/O or decoding error."""
    return getattr(exc, "strerror", None) or type(exc).__name__


def json_default(value: Any) -> Any:
    """numpy scalars in records -> Python scalars."""
    if hasattr(value, "item"):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")



def leftovers(directory: Path) -> list[Path]:
    """The leftovers of an interrupted write in a directory of tables such as ``stats/``: its
    dot names (temporary tables, spools), the lock file excepted."""
    if not directory.is_dir():
        return []
    return sorted(p for p in directory.iterdir()
                  if p.name.startswith(".") and p.name != TABLES_LOCK)
