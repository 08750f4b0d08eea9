"""Writing the ``stats/`` tables a part at a time: one Parquet file per table, appended to as
each scenario's tables arrive, published whole or not at all.

Each table is written to a temporary file (a dot name in the same directory) with a
``pyarrow.parquet.ParquetWriter``, one row group per part; :meth:`TableSink.commit` closes and
fsyncs them, renames them into place and writes the manifest last. The manifest is removed
first, so a computation killed at any point leaves tables that no reader takes for current.
"""

from __future__ import annotations

import os
import uuid
from pathlib import Path
from types import TracebackType

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from campaign.analysis.memory import give_back
from campaign.store.atomic import atomic_write_bytes, fsync_dir

MANIFEST = "manifest.json"


def _schema(frame: pd.DataFrame) -> pa.Schema:
    """The Arrow schema of a table's first part (an all-null column is taken as text)."""
    schema = pa.Table.from_pandas(frame, preserve_index=False).schema
    for i, fld in enumerate(schema):
        if pa.types.is_null(fld.type):
            schema = schema.set(i, fld.with_type(pa.string()))
    return schema


class TableSink:
    """Parts of named tables, appended to one temporary Parquet file per table.

    Parameters
    ----------
    names : list of str
        The tables, in the order they are published.
    directory : Path
        Where ``<name>.parquet`` and the manifest go.
    """

    def __init__(self, names: list[str], directory: Path):
        self.names = list(names)
        self.directory = Path(directory)
        self.tag = f"{os.getpid()}.{uuid.uuid4().hex[:8]}"
        self.writers: dict[str, pq.ParquetWriter] = {}

    def _tmp(self, name: str) -> Path:
        """The temporary file of a table."""
        return self.directory / f".{name}.parquet.{self.tag}.tmp"

    def __enter__(self) -> TableSink:
        self.directory.mkdir(parents=True, exist_ok=True)
        (self.directory / MANIFEST).unlink(missing_ok=True)
        return self

    def add(self, parts: dict[str, pd.DataFrame]) -> None:
        """Append a part of some tables (empty parts are skipped).

        Raises
        ------
        ValueError
            A part whose columns differ from the table's first part.
        """
        for name, frame in parts.items():
            if frame is None or frame.empty:
                continue
            writer = self.writers.get(name)
            if writer is None:
                writer = self.writers[name] = pq.ParquetWriter(self._tmp(name), _schema(frame))
            if list(frame.columns) != writer.schema.names:
                raise ValueError(f"stats table {name}: a part has other columns")
            writer.write_table(pa.Table.from_pandas(frame, schema=writer.schema,
                                                    preserve_index=False))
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
        atomic_write_bytes(self.directory / MANIFEST, manifest)

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        for writer in self.writers.values():
            writer.close()
        self.writers.clear()
        for name in self.names:
            self._tmp(name).unlink(missing_ok=True)
