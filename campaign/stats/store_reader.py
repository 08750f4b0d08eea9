"""The statistics stage's one reader of the store: every store name the stage uses comes from here.

:func:`read_jobs` is the one place the statistics open a store's job files: it reads the asked
columns of the asked jobs of one table, one Arrow table per job, and nothing else (no dataset
scan, no key columns). A store layout that is not one file per job changes this function only.
:func:`read_cube` arranges such tables as jobs x orientations x nodes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np
import pandas as pd
import pyarrow as pa

from campaign.analysis.cube import Cube, to_cube
from campaign.columns import (
    GRID_COLUMNS,
    MOMENTS,
    PLANE_MOMENTS,
    TOTAL,
    WOOD_ARMER,
    scenario_columns,
)
from campaign.stats.lean_cubes import lean_cube
from campaign.store.layout import STATS_DIR, read_record
from campaign.store.lean import LEAN
from campaign.store.reading import read_parquet_checked, row_groups_checked
from campaign.store.store import Store, open_store

__all__ = ["LEAN", "STATS_DIR", "Store", "done_records_of", "open_store", "read_cube",
           "read_jobs", "read_parquet_checked",
           "row_groups_checked", "value_columns"]


def done_records_of(store: Store, job_ids: Sequence[str]) -> dict[str, dict]:
    """The 'done' records of these jobs, by job id (the others left out): a few records
    read, not the store's every record."""
    records = {j: read_record(store.jobs_dir / f"{j}.json") for j in job_ids}
    return {j: r for j, r in records.items() if r is not None and r.get("status") == "done"}


def read_jobs(
    store: Store, table: str, jobs: Sequence[tuple[str, str]], columns: Sequence[str]
) -> list[pa.Table] | None:
    """The ``columns`` of ``table`` of each job, in the order of ``jobs``.

    Parameters
    ----------
    store : Store
    table : str
        'envelopes' or 'planes'.
    jobs : sequence of (kind, job_id)
        The partition to read each job from: its own kind, or 'static' for the own static
        rows of a crossing with a random bridge or vehicle.
    columns : sequence of str
        Columns to read (grid and value columns; absent ones are left out).

    Returns
    -------
    list of pyarrow.Table, or None for no jobs.
    """
    if not jobs or not store.exists():  # e.g. a Dask worker that cannot see the store
        return None
    # Either layout (one file per job, or compacted files), sizes and checksums checked: a
    # damaged file is a one-line StoreError naming it and the command that repairs it.
    present = set(store.schema(table).names)
    cols = [c for c in columns if c in present]
    tables: dict[tuple[str, str], pa.Table] = {}
    for kind in dict.fromkeys(k for k, _ in jobs):  # 'static' of a crossing: its own static
        ids = [j for k, j in jobs if k == kind]
        grid = [c for c in GRID_COLUMNS[table] if c in cols]
        tables.update({(kind, j): t for j, t in
                       store.read_job_tables(table, ids, cols, kind, shared=grid).items()})
    return [tables[job] for job in jobs]


def read_cube(
    store: Store, table: str, jobs: pd.DataFrame, columns: Sequence[str]
) -> Cube | None:
    """Cube of some jobs' rows of a table: its value ``columns`` (those the files have), keys
    and seeds from the job-table rows ``jobs`` (``job_id``, ``kind``, keys, ``seed``).

    Every file of a table holds the same grid in the same row order (checked); a store whose
    files differ falls back to the general :func:`~campaign.analysis.cube.to_cube`. Jobs are in
    the order of their ids. None when there are no jobs, a file is missing or has no rows (e.g.
    the planes of a beam).
    """
    ids = sorted(jobs["job_id"])
    if not ids:
        return None
    kind_of = dict(zip(jobs["job_id"], jobs["kind"].astype(str), strict=True))
    grid_cols = list(GRID_COLUMNS[table])
    tables = read_jobs(store, table, [(kind_of[j], j) for j in ids], [*grid_cols, *columns])
    if tables is None or tables[0].num_rows == 0:
        return None
    value_cols = [c for c in columns if c in tables[0].column_names]
    lean = table == "planes" and store.planes_mode() == LEAN
    if lean and any(kind_of[j] == TOTAL for j in ids):  # crossings' rows, some kept
        cube = lean_cube(store, tables, [(kind_of[j], j) for j in ids], value_cols)
    else:
        cube = _same_grid_cube(tables, ids, grid_cols, value_cols)
    if cube is None:
        frame = pd.concat([t.to_pandas().assign(job_id=j) for t, j in zip(tables, ids,
                                                                           strict=True)])
        cube = to_cube(frame, value_cols)
    meta_cols = [*scenario_columns(jobs.columns), *(c for c in ("seed", "job_id") if c in jobs)]
    meta = cube.meta[["job_id"]].merge(jobs[meta_cols], on="job_id", how="left")
    return replace(cube, meta=meta)


def _same_grid_cube(
    tables: list[pa.Table], ids: list[str], grid_cols: list[str], value_cols: list[str]
) -> Cube | None:
    """The cube of tables that share one grid in one row order (None if they do not)."""
    grid = {c: tables[0].column(c).to_numpy() for c in grid_cols}
    if any(not np.array_equal(t.column(c).to_numpy(), grid[c]) for t in tables[1:]
           for c in grid_cols):
        return None
    theta = grid.get("theta", np.zeros(len(grid["x"])))
    order = _grid_order(theta, grid["x"], grid["y"])
    n_t = len(np.unique(theta))
    shape = (n_t, len(order) // n_t)
    x, y, t = (v[order].reshape(shape) for v in (grid["x"], grid["y"], theta))
    identity = bool(np.array_equal(order, np.arange(order.size)))
    values = {}
    for c in value_cols:
        out = values[c] = np.empty((len(tables), *shape))  # float64, one copy per column
        for i, tb in enumerate(tables):
            col = _column_values(tb.column(c))
            out[i] = (col if identity else col[order]).reshape(shape)
    return Cube(meta=pd.DataFrame({"job_id": ids}),
                theta=t[:, 0] if "theta" in grid else np.array([np.nan]),
                x=x[0], y=y[0], values=values)


def _grid_order(theta: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The rows in (theta, x, y) order: ``np.lexsort((y, x, theta))``, found without a sort
    when the rows are in that order already (as the store writes them)."""
    dt, dx, dy = np.diff(theta), np.diff(x), np.diff(y)
    if np.all((dt > 0) | ((dt == 0) & ((dx > 0) | ((dx == 0) & (dy >= 0))))):
        return np.arange(theta.size)  # a stable sort of sorted rows keeps them
    return np.lexsort((y, x, theta))


def _column_values(col: pa.ChunkedArray) -> np.ndarray:
    """A column's values as numpy, without a copy where Arrow allows it (one chunk and no
    nulls: a file's column; nulls become NaN as in ``ChunkedArray.to_numpy``)."""
    if col.num_chunks == 1:
        return col.chunk(0).to_numpy(zero_copy_only=False)
    return col.to_numpy()


def value_columns(table: str) -> list[str]:
    """The columns the statistics read of a table: its moment types' columns, and the
    Wood-Armer envelopes of the envelope table."""
    if table == "planes":
        return [c for c, _ in PLANE_MOMENTS.values()]
    return [c for c, _ in MOMENTS.values()] + list(WOOD_ARMER)
