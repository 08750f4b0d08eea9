"""Stored rows as dense arrays (jobs x orientations x nodes), and the pairing of each
scenario's crossings with their static job."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from campaign.columns import (
    MATCH_KEYS,
    MOMENTS,
    PLANE_MOMENTS,
    STATIC_SWEEP_BLOCKS,
    scenario_columns,
)


@dataclass(frozen=True, eq=False)
class Cube:
    """Rows of a table as dense arrays: jobs x orientations x nodes.

    Attributes
    ----------
    meta : DataFrame
        One row per job (key columns, ``seed``, ``job_id`` as present), in array order.
    theta : ndarray (T,)
        Orientations (degrees); ``[nan]`` for a table without ``theta``.
    x, y : ndarray (N,)
        Node coordinates (m).
    values : dict[str, ndarray (J, T, N)]
    """

    meta: pd.DataFrame
    theta: np.ndarray
    x: np.ndarray
    y: np.ndarray
    values: dict[str, np.ndarray]


def job_cube(cube: Cube, i: int) -> Cube:
    """The cube of job ``i`` of ``cube`` alone (its values are views of ``cube``'s)."""
    return replace(cube, meta=cube.meta.iloc[i : i + 1].reset_index(drop=True),
                   values={c: v[i : i + 1] for c, v in cube.values.items()})


def to_cube(frame: pd.DataFrame, columns: list[str], job_col: str | None = "job_id") -> Cube:
    """Arrange a table with the same nodes (and orientations) for every job as dense arrays.

    Raises
    ------
    ValueError
        If the jobs do not share the same nodes and orientations.
    """
    n = len(frame)
    jobs = frame[job_col].to_numpy() if job_col else np.zeros(n, dtype=int)
    job_codes, job_ids = pd.factorize(jobs, sort=True)
    theta = frame["theta"].to_numpy(float) if "theta" in frame else np.zeros(n)
    x, y = frame["x"].to_numpy(float), frame["y"].to_numpy(float)
    n_j, n_t = len(job_ids), len(np.unique(theta))
    counts = np.bincount(job_codes)
    if n_j == 0 or n % (n_j * n_t) or np.any(counts != counts[0]):
        raise ValueError("every job must have the same nodes and orientations")
    shape = (n_j, n_t, n // (n_j * n_t))
    # Fast path: rows grouped by job, every job in the order of the first (as the store writes
    # them); sort the first job's rows by (theta, x, y) and apply that to all. Else sort all.
    by_job = np.argsort(job_codes, kind="stable").reshape(n_j, -1)
    first = by_job[0]
    order = by_job[:, np.lexsort((y[first], x[first], theta[first]))].ravel()
    if not _same_grid(theta, x, y, order, shape):
        order = np.lexsort((y, x, theta, job_codes))
        if not _same_grid(theta, x, y, order, shape):
            raise ValueError("every job must have the same nodes and orientations")
    grid = {k: v[order].reshape(shape) for k, v in (("t", theta), ("x", x), ("y", y))}
    if "theta" not in frame:
        grid["t"] = np.full(shape, np.nan)
    meta_cols = [*scenario_columns(frame.columns), *(c for c in ("seed", "job_id") if c in frame)]
    return Cube(
        meta=frame[meta_cols].iloc[order.reshape(n_j, -1)[:, 0]].reset_index(drop=True),
        theta=grid["t"][0, :, 0],
        x=grid["x"][0, 0],
        y=grid["y"][0, 0],
        values={c: frame[c].to_numpy(float)[order].reshape(shape) for c in columns},
    )


def _same_grid(theta, x, y, order: np.ndarray, shape: tuple[int, int, int]) -> bool:
    """True when ``order`` puts every job's rows on one (theta, node) grid, nodes in (x, y) order.

    Coordinates must agree exactly (they come from one mesh).
    """
    t, xs, ys = (v[order].reshape(shape) for v in (theta, x, y))
    sorted_nodes = np.all((np.diff(xs[0, 0]) > 0) | ((np.diff(xs[0, 0]) == 0)
                                                     & (np.diff(ys[0, 0]) > 0)))
    return bool(sorted_nodes and np.all(np.diff(t[0, :, 0]) > 0) and (t == t[:1, :, :1]).all()
                and (xs == xs[:1, :1]).all() and (ys == ys[:1, :1]).all())


def split_kinds(frame: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(static rows, total rows) of a table read from the store (its ``kind`` column)."""
    kind = frame["kind"].astype(str)
    return frame[kind == "static"], frame[kind == "total"]


def present_keys(keys: tuple[str, ...], *frames: pd.DataFrame) -> list[str]:
    """The keys that are columns of every frame."""
    return [k for k in keys if all(k in f.columns for f in frames)]


def scenario_pairs(
    static: pd.DataFrame, total: pd.DataFrame
) -> Iterator[tuple[pd.DataFrame, pd.DataFrame]]:
    """(static rows, total rows) per scenario (fixed and swept keys,
    :func:`~campaign.columns.scenario_columns`), in sorted scenario order.

    The static job of a scenario is the one with the same ``MATCH_KEYS`` (path and bridge) and
    the same swept bridge, vehicle and solver keys. Total jobs whose own static rows are among
    ``static`` (same ``job_id``: a random bridge or vehicle) are paired each with its own, one
    pair per job. Scenarios without a static job are skipped.

    Raises
    ------
    ValueError
        If more than one static job matches a scenario.
    """
    scen = scenario_columns(total.columns)
    match = present_keys(MATCH_KEYS, static, total) + [
        c for c in scenario_columns(static.columns)
        if c in total and c.partition(".")[0] in STATIC_SWEEP_BLOCKS]
    own = set(static["job_id"]) if "job_id" in static else set()
    for key, rows in total.groupby(scen, dropna=False, sort=True, observed=True):
        if "job_id" in rows and rows["job_id"].isin(own).all():
            for _, mine in rows.groupby("job_id", sort=True):
                yield static[static["job_id"] == mine["job_id"].iloc[0]], mine
            continue
        sel = ~static["job_id"].isin(set(total["job_id"])).to_numpy() if own else np.ones(
            len(static), dtype=bool)
        for k in match:
            sel &= _same(static[k].to_numpy(), rows[k].iloc[0])
        base = static[sel]
        if "job_id" in base and base["job_id"].nunique() > 1:
            where = dict(zip(scen, key, strict=True))
            raise ValueError(f"several static jobs match scenario {where}")
        if not base.empty:
            yield base, rows


def _same(values: np.ndarray, value: object) -> np.ndarray:
    """Which ``values`` equal ``value`` (None and NaN equal each other)."""
    if pd.isna(value):
        return pd.isna(values)
    return values == value


def columns_with_data(kinds: dict[str, tuple[str, float]], frame: pd.DataFrame) -> list[str]:
    """The columns of the moment types ``kinds`` that hold data in ``frame``."""
    return [c for c, _ in kinds.values() if c in frame and frame[c].notna().any()]


@dataclass(frozen=True, eq=False)
class Scenario:
    """One scenario as arrays: its static job and its total jobs (planes None if absent)."""

    static_env: Cube
    total_env: Cube
    static_planes: Cube | None = None
    total_planes: Cube | None = None


def scenarios(
    static_env: pd.DataFrame, total_env: pd.DataFrame,
    static_planes: pd.DataFrame | None = None, total_planes: pd.DataFrame | None = None,
) -> Iterator[Scenario]:
    """Pair each scenario's total jobs with their static job (:func:`scenario_pairs`) as cubes."""
    env_cols = columns_with_data(MOMENTS, static_env)
    with_planes = static_planes is not None and total_planes is not None
    pl_cols = columns_with_data(PLANE_MOMENTS, static_planes) if with_planes else []
    for base, rows in scenario_pairs(static_env, total_env):
        sc = Scenario(to_cube(base, env_cols), to_cube(rows, env_cols))
        if pl_cols:
            s_pl = static_planes[static_planes["job_id"].isin(base["job_id"].unique())]
            t_pl = total_planes[total_planes["job_id"].isin(rows["job_id"].unique())]
            sc = replace(sc, static_planes=to_cube(s_pl, pl_cols),
                         total_planes=to_cube(t_pl, pl_cols))
        yield sc


def concat_frames(frames: list[pd.DataFrame]) -> pd.DataFrame:
    """Concatenation of frames; for none, an empty frame as an empty Parquet table reads back
    (no rows, an empty column index)."""
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=pd.Index([]))


def magnitudes(static: Cube, total: Cube, kinds: dict) -> dict[str, tuple]:
    """Moment type -> (static (T, N), total (J, T, N)) magnitudes in its sense, and the sign."""
    def signed(a: np.ndarray, sign: float) -> np.ndarray:
        return a if sign > 0 else -a  # no copy of a positive sense (callers never write)

    return {m: (signed(static.values[c][0], sign), signed(total.values[c], sign), sign)
            for m, (c, sign) in kinds.items() if c in static.values}
