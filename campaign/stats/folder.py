"""Writing the ``stats/`` tables a part at a time: one Parquet file per table, appended to as
each scenario's tables arrive, published whole or not at all.

Each table is written to a temporary file (a dot name in the same directory) with a
``pyarrow.parquet.ParquetWriter``, in row groups of at most ``PART_ROWS`` rows (a scenario's
part is one or more of them); :meth:`TableSink.commit` closes and fsyncs them, renames them into
place and writes the manifest last. The manifest is removed first, so a computation killed at
any point leaves tables that no reader takes for current.

A part arrives either as a DataFrame or as a Parquet file a worker process wrote into the
sink's spool directory (:func:`spool_tables`; a dot directory in ``stats/``, removed with the
temporary files): the worker's tables then travel as file names, and this process copies them
a row group at a time, so its memory does not grow with a scenario's size.

One computation writes a directory at a time: the sink holds an exclusive lock on its
``.lock`` file (:func:`campaign.store.lock.hold_lock`, released by the kernel however the
process ends), so a second report on the same store stops at once with a one-line error, and
the temporary files and spools it finds there are those of a computation that was killed: it
removes them.
"""

from __future__ import annotations

import json
import os
import pickle
import shutil
import uuid
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from types import TracebackType
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from campaign.processes import give_back
from campaign.store.atomic import atomic_write_bytes, fsync_dir
from campaign.store.layout import STATS_MANIFEST, TABLES_LOCK, leftovers
from campaign.store.lock import hold_lock

PART_ROWS = 1 << 15
"""Rows per row group of a written table (32,768; about 3 MB of the widest table,
``assessment``, in Arrow memory), so a part is converted, copied and read back a bounded slice
at a time: neither a worker nor the report's process holds a scenario's table in Arrow
memory."""

Part = pd.DataFrame | Path
"""A table's part: its rows, or a spooled Parquet file of them (:func:`spool_tables`)."""

Tap = Callable[[pa.Table], None]
"""Takes each row group written to a table, in the table's order (e.g.
:meth:`campaign.stats.plane_stream.FactorEnvelope.add`)."""

STATS_FORMAT = 7
"""Version of the ``stats/`` tables; a change recomputes them."""



def _arrow_schema(schema: pa.Schema) -> pa.Schema:
    """A table's schema as its first part gives it (an all-null column is taken as text)."""
    for i, fld in enumerate(schema):
        if pa.types.is_null(fld.type):
            schema = schema.set(i, fld.with_type(pa.string()))
    return schema


def writer_options(schema: pa.Schema) -> dict[str, Any]:
    """Writer options of a stats table: only its text columns dictionary-encoded (scenario
    keys, moments, job ids: few values each). pyarrow's default also tries a dictionary for
    every float column and falls back once it grows too large, which made writing the factors
    table about 2.5 times slower (2.5 s instead of 0.9 s for its 2.6 million rows at 3,600
    crossings) for a file 3 % smaller."""
    text = [f.name for f in schema if pa.types.is_string(f.type)
            or pa.types.is_large_string(f.type)]
    return {"use_dictionary": text}


def frame_schema(frame: pd.DataFrame) -> pa.Schema:
    """The Arrow schema of a frame's columns (inferred without converting them)."""
    return pa.Schema.from_pandas(frame, preserve_index=False)


def arrow_slices(frame: pd.DataFrame, schema: pa.Schema | None) -> Iterator[pa.Table]:
    """A frame as Arrow tables of at most ``PART_ROWS`` rows (in ``schema`` when given)."""
    for start in range(0, len(frame), PART_ROWS):
        yield pa.Table.from_pandas(frame.iloc[start : start + PART_ROWS], schema=schema,
                                   preserve_index=False)


def _write(writer: pq.ParquetWriter, pieces: Iterable[pa.Table], tap: Tap | None = None
           ) -> None:
    """Write each piece to ``writer`` as a row group (and give it to ``tap``)."""
    for piece in pieces:
        writer.write_table(piece)
        if tap is not None:
            tap(piece)


def _file_slices(path: Path, schema: pa.Schema) -> Iterator[pa.Table]:
    """A spooled part's rows, ``PART_ROWS`` at a time, cast to the table's schema."""
    pf = pq.ParquetFile(path)
    try:
        for batch in pf.iter_batches(PART_ROWS):
            yield pa.Table.from_batches([batch]).cast(schema)
    finally:
        pf.close()


def spool_tables(tables: dict[str, Part], directory: str | os.PathLike[str]
                 ) -> dict[str, Path]:
    """Write a scenario's tables to Parquet files in a sink's spool directory (in a worker
    process; each frame is let go once written); the files, by table name.

    Parameters
    ----------
    tables : dict of DataFrame or Path
        The tables (emptied as they are written; a table already in a spooled file is
        passed on).
    directory : path
        :attr:`TableSink.spool`.
    """
    out = {}
    tag = uuid.uuid4().hex
    for name in list(tables):
        frame = tables.pop(name)
        if isinstance(frame, Path):  # written there already (campaign.stats.factor_spill)
            out[name] = frame
            continue
        if frame is None or frame.empty:
            continue
        path = Path(directory) / f"{tag}.{name}.parquet"
        schema = frame_schema(frame)
        with pq.ParquetWriter(path, schema, **writer_options(schema)) as writer:
            _write(writer, arrow_slices(frame, writer.schema))
        out[name] = path
        del frame
        give_back()
    return out


class SpoolWriter:
    """Frames of one table written, in turn, to a new Parquet file of a sink's spool
    directory (row groups of at most ``PART_ROWS``); with no directory, nothing is written and
    :attr:`path` stays None. A context manager: the file is complete once it exits, and
    removed if the block raised."""

    def __init__(self, directory: str | os.PathLike[str] | None, table: str):
        self.path = None if directory is None else \
            Path(directory) / f"{uuid.uuid4().hex}.{table}.parquet"
        self._writer: pq.ParquetWriter | None = None

    def write(self, frame: pd.DataFrame) -> None:
        """Append a frame's rows (the first frame gives the file's schema)."""
        if self._writer is None:
            schema = frame_schema(frame)
            self._writer = pq.ParquetWriter(self.path, schema, **writer_options(schema))
        _write(self._writer, arrow_slices(frame, self._writer.schema))

    def __enter__(self) -> SpoolWriter:
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 tb: TracebackType | None) -> None:
        if self._writer is not None:
            self._writer.close()
        if kind is not None and self.path is not None:
            self.path.unlink(missing_ok=True)


def spool_object(obj: Any, directory: str | os.PathLike[str]) -> Path:
    """Pickle a worker's partial result (a part of a scenario's reductions) into a sink's
    spool directory, for another task to take (:func:`take_spooled`); its file."""
    path = Path(directory) / f"{uuid.uuid4().hex}.part.pickle"
    with open(path, "wb") as fh:
        pickle.dump(obj, fh, protocol=pickle.HIGHEST_PROTOCOL)
    return path


def take_spooled(path: Path) -> Any:
    """What :func:`spool_object` wrote (the file is removed)."""
    with open(path, "rb") as fh:
        obj = pickle.load(fh)  # noqa: S301 - written by this computation's own workers
    path.unlink()
    return obj


class TableSink:
    """Parts of named tables, appended to one temporary Parquet file per table.

    Parameters
    ----------
    names : list of str
        The tables, in the order they are published.
    directory : Path
        Where ``<name>.parquet`` and the manifest go.
    taps : dict, optional
        Table name -> :data:`Tap` given every row group written to that table, as written.
    """

    def __init__(self, names: list[str], directory: Path, taps: dict[str, Tap] | None = None):
        self.names = list(names)
        self.directory = Path(directory)
        self.taps = dict(taps or {})
        self.tag = f"{os.getpid()}.{uuid.uuid4().hex[:8]}"
        self.writers: dict[str, pq.ParquetWriter] = {}

    def _tmp(self, name: str) -> Path:
        """The temporary file of a table."""
        return self.directory / f".{name}.parquet.{self.tag}.tmp"

    @property
    def spool(self) -> Path:
        """The directory workers write their parts to (:func:`spool_tables`)."""
        return self.directory / f".spool.{self.tag}"

    def __enter__(self) -> TableSink:
        self._lock = hold_lock(self.directory / TABLES_LOCK, busy=(
            f"{self.directory} is being written by another statistics computation; wait for "
            "it to finish"))
        self._lock.__enter__()  # creates the directory
        try:
            remove_leftovers(self.directory)
            (self.directory / STATS_MANIFEST).unlink(missing_ok=True)
            self.spool.mkdir()
        except BaseException:
            self._lock.__exit__(None, None, None)
            raise
        return self

    def _writer(self, name: str, schema: pa.Schema) -> pq.ParquetWriter:
        """The table's writer (opened with its first part's schema); a part of other columns
        is refused."""
        writer = self.writers.get(name)
        if writer is None:
            schema = _arrow_schema(schema)
            writer = self.writers[name] = pq.ParquetWriter(self._tmp(name), schema,
                                                           **writer_options(schema))
        if schema.names != writer.schema.names:
            raise ValueError(f"stats table {name}: a part has other columns")
        return writer

    def add(self, parts: dict[str, Part]) -> None:
        """Append a part of some tables (empty parts are skipped; a spooled file is removed
        once copied).

        Raises
        ------
        ValueError
            A part whose columns differ from the table's first part.
        """
        for name, part in parts.items():
            tap = self.taps.get(name)
            if isinstance(part, Path):
                writer = self._writer(name, pq.read_schema(part))
                _write(writer, _file_slices(part, writer.schema), tap)
                part.unlink()
            elif part is not None and not part.empty:
                writer = self._writer(name, frame_schema(part))
                _write(writer, arrow_slices(part, writer.schema), tap)
        give_back()  # the part's copies go back to the system at once

    def commit(self, manifest: bytes) -> None:
        """Close every table (an empty one for a table without parts), rename them into place,
        then write the manifest."""
        for name in self.names:
            if name in self.writers:
                self.writers.pop(name).close()
            else:
                pd.DataFrame().to_parquet(self._tmp(name), index=False)
            with open(self._tmp(name), "rb") as fh:
                os.fsync(fh.fileno())
        for name in self.names:
            os.replace(self._tmp(name), self.directory / f"{name}.parquet")
        fsync_dir(self.directory)
        atomic_write_bytes(self.directory / STATS_MANIFEST, manifest)

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        for writer in self.writers.values():
            writer.close()
        self.writers.clear()
        try:
            for name in self.names:
                self._tmp(name).unlink(missing_ok=True)
            shutil.rmtree(self.spool, ignore_errors=True)
        finally:
            self._lock.__exit__(None, None, None)


def remove_leftovers(directory: Path) -> None:
    """Delete the leftovers of killed computations (the caller holds the directory's lock)."""
    for path in leftovers(directory):
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)


def read_stats_manifest(directory: Path) -> dict[str, Any] | None:
    """The manifest of a folder of tables (``stats/``), or None when there is none."""
    path = directory / STATS_MANIFEST
    return json.loads(path.read_text(encoding="utf-8")) if path.is_file() else None


def manifest_text(key: str, params: dict[str, Any], tables: list[str]) -> bytes:
    """The manifest of ``stats/``: its format, the tables' key, the statistics parameters
    (and the parameters the key hashes) and the table names."""
    manifest = {"format": STATS_FORMAT, "key": key, "params": params,
                "key_params": {"stats_format": STATS_FORMAT, **params}, "tables": tables}
    return json.dumps(manifest, indent=1).encode()
