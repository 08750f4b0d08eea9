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
        self.files: list[list[Path]] = []  # per piece, its files in job order

    def add(self, pieces: list[FactorRows]) -> None:
        """Append one block's pieces (in :func:`scenario_factors` order)."""
        if not self.files:
            tag = uuid.uuid4().hex
            self.files = [[self.directory / f"{tag}.piece{k}.pickle"] for k in range(len(pieces))]
        if len(pieces) != len(self.files):
            raise ValueError("a block of crossings has other factor pieces than the first")
        for files, piece in zip(self.files, pieces, strict=True):
            with open(files[-1], "ab") as fh:
                pickle.dump(piece, fh, protocol=pickle.HIGHEST_PROTOCOL)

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
        for group in files:
            blocks = []
            for path in group:
                with open(path, "rb") as fh:
                    while True:
                        try:
                            blocks.append(pickle.load(fh))  # noqa: S301 - this task's own file
                        except EOFError:
                            break
                path.unlink()
            yield blocks


class ArrayLists:
    """Named lists of arrays held in memory (the interface of :class:`ArraySpill`)."""

    def __init__(self) -> None:
        self.lists: dict[str, list[np.ndarray]] = {}

    def append(self, name: str, array: np.ndarray) -> None:
        """Append one block's array to ``name``."""
        self.lists.setdefault(name, []).append(array)

    def extend(self, later: ArrayLists) -> None:
        """Take the arrays of the crossings that follow these (a scenario's next part)."""
        for name, arrays in later.lists.items():
            self.lists.setdefault(name, []).extend(arrays)
        later.lists = {}

    def __iter__(self) -> Iterator[str]:
        return iter(list(self.lists))

    def pop(self, name: str) -> list[np.ndarray]:
        """The arrays of ``name`` in order (let go here)."""
        return self.lists.pop(name)


class ArraySpill:
    """Named lists of arrays (a scenario's per-node DAF of each moment type, block after
    block), one append-only file per name; read back one name at a time.

    Parameters
    ----------
    directory : path
        Where the files go (a statistics spool directory; removed with it).
    """

    def __init__(self, directory: str | Path):
        self.directory = Path(directory)
        self.files: dict[str, list[Path]] = {}
        self.tag = uuid.uuid4().hex

    def append(self, name: str, array: np.ndarray) -> None:
        """Append one block's array to ``name``."""
        files = self.files.setdefault(name, [self.directory / f"{self.tag}.{name}.npy"])
        with open(files[-1], "ab") as fh:
            np.save(fh, array, allow_pickle=False)

    def extend(self, later: ArraySpill) -> None:
        """Take the arrays of the crossings that follow these (a scenario's next part)."""
        for name, files in later.files.items():
            self.files.setdefault(name, []).extend(files)
        later.files = {}

    def __iter__(self) -> Iterator[str]:
        return iter(list(self.files))

    def pop(self, name: str) -> list[np.ndarray]:
        """The arrays of ``name`` in order (its files are removed once read)."""
        out = []
        for path in self.files.pop(name):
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
    """The rows of a block's first crossing."""
    cols = {k: v if isinstance(v, str) else v[: rows.repeat] for k, v in rows.columns.items()}
    return FactorRows(rows.meta.iloc[:1], rows.repeat, cols)


def _values(blocks: list[FactorRows], column: str) -> np.ndarray:
    """A value column over the blocks' rows, in order (a per-orientation array repeated for
    each crossing, as :func:`~campaign.analysis.factors.rows_frame` does)."""
    return np.concatenate([np.tile(b.columns[column], len(b.meta))
                           if b.columns[column].size == b.repeat else b.columns[column]
                           for b in blocks])


def _row_groups(blocks: list[FactorRows]) -> Iterator[list[FactorRows]]:
    """Consecutive blocks of about ``PART_ROWS`` rows together."""
    group, rows = [], 0
    for b in blocks:
        group.append(b)
        rows += len(b.meta) * b.repeat
        if rows >= PART_ROWS:
            yield group
            group, rows = [], 0
    if group:
        yield group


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
    writer: pq.ParquetWriter | None = None
    try:
        for blocks in pieces:
            first = rows_frame([_first_job(blocks[0])])
            by = [*scenario_columns(first.columns), "moment", "theta"]
            values = {c: _values(blocks, c) for c in FACTOR_VALUES}
            summaries.append(repeated_statistics(first, values, by, n_boot, seed))
            del values
            for group in _row_groups(blocks):
                frame = rows_frame(group)
                kept.append(frame[frame["theta"].isna()])
                if out is None:
                    frames.append(frame)
                    continue
                if writer is None:
                    schema = frame_schema(frame)
                    writer = pq.ParquetWriter(out, schema, **writer_options(schema))
                for piece in arrow_slices(frame, writer.schema):
                    writer.write_table(piece)
                del frame
            del blocks
    finally:
        if writer is not None:
            writer.close()
    factors: pd.DataFrame | Path = concat_frames(frames) if out is None or writer is None \
        else out
    return factors, ordered_summary(summaries), concat_frames(kept).reset_index(drop=True)
