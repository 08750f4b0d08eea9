"""A scenario's factor rows and per-node DAF held on disk while its crossings are reduced,
and its ``factors`` table, summary and rows over theta made one piece at a time.

A crossing of a plate has about 740 factor rows (:func:`campaign.analysis.factors.
scenario_factors`: one piece per envelope type, per plane type and theta, over theta, and per
critical orientation), 0.12 MiB as a frame, and 361 DAF values per envelope type: 11,000 seeds
held in memory cost 1.6 GB per worker. In a statistics task that has a spool directory,
:class:`FactorSpill` and :class:`ArraySpill` append each block's pieces and arrays to one file
per piece or moment type as they are made. :func:`factor_tables` reads the pieces back one at
a time: its rows are made and written ``PART_ROWS`` at a time, and its summary over the seeds
is taken from its value columns alone (:func:`~campaign.analysis.statistics.
repeated_statistics`). The tables are those of the whole frame: the pieces' rows are the
frame's in order, each summary group lies in one piece, a group's statistics do not depend on
the groups beside it, and :func:`ordered_summary` puts the groups in the frame's order.
"""

from __future__ import annotations

import pickle
import uuid
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq

from campaign.analysis.cube import concat_frames
from campaign.analysis.factors import FactorRows, rows_frame
from campaign.analysis.statistics import repeated_statistics
from campaign.columns import FACTOR_VALUES, scenario_columns
from campaign.stats.folder import PART_ROWS, arrow_slices, frame_schema, writer_options


class FactorSpill:
    """Factor rows of consecutive blocks of crossings, one append-only file per piece.

    Parameters
    ----------
    directory : path
        Where the files go (a statistics spool directory; removed with it).
    """

    def __init__(self, directory: str | Path):
        self.directory = Path(directory)
        self.files: list[list[Path]] = []  # the blocks' job rows, then each piece's files

    def add(self, pieces: list[FactorRows]) -> None:
        """Append one block's pieces (in :func:`scenario_factors` order). The block's job
        rows, which its pieces share, are written once."""
        if not self.files:
            tag = uuid.uuid4().hex
            self.files = [[self.directory / f"{tag}.piece{k}.pickle"]
                          for k in range(len(pieces) + 1)]
        if len(pieces) + 1 != len(self.files):
            raise ValueError("a block of crossings has other factor pieces than the first")
        metas = list({id(p.meta): p.meta for p in pieces}.values())
        which = {id(m): i for i, m in enumerate(metas)}
        records = [metas, *((which[id(p.meta)], p.repeat, p.columns) for p in pieces)]
        for files, record in zip(self.files, records, strict=True):
            with open(files[-1], "ab") as fh:
                pickle.dump(record, fh, protocol=pickle.HIGHEST_PROTOCOL)

    def extend(self, later: FactorSpill) -> None:
        """Take the rows of the crossings that follow these (a scenario's next part)."""
        if not self.files:
            self.files = later.files
        elif later.files:
            self.files = [a + b for a, b in zip(self.files, later.files, strict=True)]
        later.files = []

    def pieces(self) -> Iterator[list[FactorRows]]:
        """Each piece's blocks, in order (its files are removed once read)."""
        files, self.files = self.files, []
        if not files:
            return
        metas = _records(files[0])
        for group in files[1:]:
            yield [FactorRows(metas[b][i], repeat, columns)
                   for b, (i, repeat, columns) in enumerate(_records(group))]


def _records(paths: list[Path]) -> list:
    """What :meth:`FactorSpill.add` appended to these files, in order (removed once read)."""
    out = []
    for path in paths:
        with open(path, "rb") as fh:
            while True:
                try:
                    out.append(pickle.load(fh))  # noqa: S301 - this task's own file
                except EOFError:
                    break
        path.unlink()
    return out


class _Named:
    """Named lists (of arrays, or of the files holding them), in the order they came."""

    def __init__(self) -> None:
        self.entries: dict[str, list] = {}

    def extend(self, later: _Named) -> None:
        """Take the arrays of the crossings that follow these (a scenario's next part)."""
        for name, items in later.entries.items():
            self.entries.setdefault(name, []).extend(items)
        later.entries = {}

    def __iter__(self) -> Iterator[str]:
        return iter(list(self.entries))


class ArrayLists(_Named):
    """Named lists of arrays held in memory (the interface of :class:`ArraySpill`)."""

    def append(self, name: str, array: np.ndarray) -> None:
        """Append one block's array to ``name``."""
        self.entries.setdefault(name, []).append(array)

    def pop(self, name: str) -> list[np.ndarray]:
        """The arrays of ``name`` in order (let go here)."""
        return self.entries.pop(name)


class ArraySpill(_Named):
    """Named lists of arrays (a scenario's per-node DAF of each moment type, block after
    block), one append-only file per name; read back one name at a time.

    Parameters
    ----------
    directory : path
        Where the files go (a statistics spool directory; removed with it).
    """

    def __init__(self, directory: str | Path):
        super().__init__()
        self.directory = Path(directory)
        self.tag = uuid.uuid4().hex

    def append(self, name: str, array: np.ndarray) -> None:
        """Append one block's array to ``name``."""
        files = self.entries.setdefault(name, [self.directory / f"{self.tag}.{name}.npy"])
        with open(files[-1], "ab") as fh:
            np.save(fh, array, allow_pickle=False)

    def pop(self, name: str) -> list[np.ndarray]:
        """The arrays of ``name`` in order (its files are removed once read)."""
        out = []
        for path in self.entries.pop(name):
            size = path.stat().st_size
            with open(path, "rb") as fh:
                while fh.tell() < size:
                    out.append(np.load(fh, allow_pickle=False))
            path.unlink()
        return out


def ordered_summary(parts: list[pd.DataFrame]) -> pd.DataFrame:
    """The pieces' :func:`seed_statistics` in the order of one call on their whole frame:
    by quantity (``FACTOR_VALUES`` order), then group (scenario keys, moment, theta, a missing
    theta last). A scenario's scenario keys are the same in every row."""
    s = concat_frames(parts)
    if s.empty:
        return s
    quantity = pd.Categorical(s["quantity"], categories=list(FACTOR_VALUES)).codes
    moment = pd.factorize(s["moment"], sort=True)[0]
    theta = s["theta"].to_numpy(float)
    missing = np.isnan(theta)
    order = np.lexsort((np.where(missing, 0.0, theta), missing, moment, quantity))
    return s.iloc[order].reset_index(drop=True)


def _first_job(rows: FactorRows) -> FactorRows:
    """The rows of the first crossing."""
    cols = {k: v if isinstance(v, str) else v[: rows.repeat] for k, v in rows.columns.items()}
    return FactorRows(rows.meta.iloc[:1], rows.repeat, cols)


def _values(blocks: list[FactorRows], column: str) -> np.ndarray:
    """A value column over the blocks' rows, in order (a per-orientation array repeated for
    each crossing, as :func:`~campaign.analysis.factors.rows_frame` does); the blocks' arrays
    of it are let go as it is made."""
    parts = [(b.columns.pop(column), len(b.meta), b.repeat) for b in blocks]
    return np.concatenate([np.tile(a, n) if a.size == repeat else a for a, n, repeat in parts])


def _merged(blocks: list[FactorRows], metas: dict[tuple[int, ...], pd.DataFrame]
            ) -> FactorRows:
    """A piece's blocks as one :class:`FactorRows` over all their crossings (every array at
    its full length); ``metas``: the joined job rows of the blocks, by the blocks' ids, shared
    by the pieces (one join per scenario, not per piece and group of rows)."""
    key = tuple(id(b.meta) for b in blocks)
    if key not in metas:
        metas.clear()  # the blocks of another set of job rows: the last is not needed again
        metas[key] = concat_frames([b.meta for b in blocks])
    cols = {name: v if isinstance(v, str) else _values(blocks, name)
            for name, v in list(blocks[0].columns.items())}
    return FactorRows(metas[key], blocks[0].repeat, cols)


def _row_slices(rows: FactorRows) -> Iterator[FactorRows]:
    """Consecutive crossings' rows, about ``PART_ROWS`` at a time (views)."""
    size = max(1, PART_ROWS // max(1, rows.repeat))
    for a in range(0, len(rows.meta), size):
        b = min(a + size, len(rows.meta))
        yield FactorRows(rows.meta.iloc[a:b], rows.repeat, {
            k: v if isinstance(v, str) else v[a * rows.repeat : b * rows.repeat]
            for k, v in rows.columns.items()})


def factor_tables(pieces: Iterator[list[FactorRows]], n_boot: int, seed: int,
                  out: Path | None) -> tuple[pd.DataFrame | Path, pd.DataFrame, pd.DataFrame]:
    """The ``factors`` table, its summary over seeds and its rows over theta (``theta``
    missing: the envelope types, the plane types' maximum over theta, S1..T2), one piece at a
    time, each piece's rows made ``PART_ROWS`` at a time.

    Parameters
    ----------
    pieces : iterator of lists of FactorRows
        :meth:`FactorSpill.pieces`, or the pieces held in memory.
    n_boot, seed : int
        Bootstrap resamples and seed of the summary.
    out : Path, optional
        The Parquet file the table is written to (then returned in its place); None: the
        table as one frame.

    Returns
    -------
    factors : DataFrame or Path
    summary : DataFrame
        :func:`seed_statistics` of ``FACTOR_VALUES`` by scenario keys, moment and theta
        (:func:`repeated_statistics` of each piece's value columns).
    kept : DataFrame
        The rows without a theta, in the table's order.
    """
    frames, summaries, kept = [], [], []
    small: list[tuple[pd.DataFrame, dict[str, np.ndarray]]] = []  # one row a crossing
    writer: pq.ParquetWriter | None = None
    metas: dict[tuple[int, ...], pd.DataFrame] = {}
    try:
        for blocks in pieces:
            piece = _merged(blocks, metas)
            del blocks
            first = rows_frame([_first_job(piece)])
            by = [*scenario_columns(first.columns), "moment", "theta"]
            values = {c: piece.columns[c] for c in FACTOR_VALUES}
            if len(first) == 1:  # summarised together at the end
                small.append((first, values))
            else:  # a column at a time: one column's copies of its orientations' samples
                summaries += [repeated_statistics([(first, {c: v})], by, n_boot, seed)
                              for c, v in values.items()]
            del values
            for rows in _row_slices(piece):
                frame = rows_frame([rows])
                kept.append(frame[frame["theta"].isna()])
                if out is None:
                    frames.append(frame)
                    continue
                if writer is None:
                    schema = frame_schema(frame)
                    writer = pq.ParquetWriter(out, schema, **writer_options(schema))
                for table in arrow_slices(frame, writer.schema):
                    writer.write_table(table)
                del frame
            del piece
    finally:
        if writer is not None:
            writer.close()
    if small:
        by = [*scenario_columns(small[0][0].columns), "moment", "theta"]
        summaries.append(repeated_statistics(small, by, n_boot, seed))
    factors: pd.DataFrame | Path = concat_frames(frames) if out is None or writer is None \
        else out
    return factors, ordered_summary(summaries), concat_frames(kept).reset_index(drop=True)
