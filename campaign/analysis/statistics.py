"""Statistics over the seeds of a scenario (the Monte Carlo samples).

Count, mean, standard deviation (ddof=1), percentiles 5/50/95 (numpy's linear interpolation), a
bootstrap percentile 95 % confidence interval of the mean (``N_BOOT`` resamples from a generator
seeded by (seed, sample size), so it is reproducible and the same sample always gets the same
interval; NaN for fewer than 2 values), and the **characteristic value = the empirical 95th
percentile** (``p95``: the value 5 % of crossings on that road exceed), with ``char_normal`` =
mean + 1.645 sd beside it.
"""

from __future__ import annotations

import functools

import numpy as np
import pandas as pd

from campaign.processes import blas_controller

N_BOOT = 2000
BOOT_SEED = 0
LEVEL = 0.95
NORMAL_95 = 1.645
"""One-sided 95 % quantile of the standard normal distribution."""


@functools.lru_cache(maxsize=4)
def boot_counts(n: int, n_boot: int, seed: int) -> np.ndarray:
    """(n_boot, n) resampling counts, one bootstrap sample of size n a row; seeded by (seed, n).

    The same (n, n_boot, seed) always gives the same counts (kept for reuse: read-only), held
    in the smallest unsigned integer type that holds n (a count is at most n: uint16 below
    65,536 seeds, a quarter of the generator's int64), so the cache grows by 2 bytes per
    resample and seed.
    """
    rng = np.random.default_rng([seed, n])
    counts = rng.multinomial(n, np.full(n, 1.0 / n), size=n_boot)
    counts = counts.astype(np.min_scalar_type(n), copy=False)
    counts.flags.writeable = False
    return counts


def row_quantiles(values: np.ndarray, q: list[float]) -> np.ndarray:
    """``numpy.quantile(values, q, axis=1)`` (its default 'linear' method) from one sort of
    each row: the same order statistics and numpy's interpolation of them, so the same values
    (a zero's sign aside, where a row holds both -0.0 and 0.0), in a quarter of the time
    numpy's selection along the strided axis takes (a bootstrap's 2,000 means a row).

    Parameters
    ----------
    values : ndarray (G, n)
        Samples, one a row (any unit).
    q : list of float
        Probabilities in [0, 1].

    Returns
    -------
    ndarray (len(q), G)
        The quantiles, in the unit of ``values``; rows with a non-finite value are left to
        ``numpy.quantile``.
    """
    if not np.isfinite(values).all():
        return np.quantile(values, q, axis=1)
    n = values.shape[1]
    virtual = (n - 1) * np.asarray(q, dtype=float)  # numpy's virtual indexes ('linear')
    prev = np.floor(virtual)
    nxt = prev + 1
    for where, index in ((virtual >= n - 1, -1), (virtual < 0, 0)):
        prev[where], nxt[where] = index, index
    prev, nxt = prev.astype(np.intp), nxt.astype(np.intp)
    ordered = np.sort(values, axis=1)
    a, b = ordered[:, prev].T, ordered[:, nxt].T
    gamma = (virtual - prev).reshape(-1, 1)
    diff = b - a  # numpy's _lerp: from the nearer neighbour
    out = np.add(a, diff * gamma)
    np.subtract(b, diff * (1 - gamma), out=out, where=gamma >= 0.5)
    return out


TILE_ROWS = 16
"""Rows of a bootstrap product are padded to a multiple of this: the largest row tile of
OpenBLAS's double-precision kernels (4 on Haswell, 16 with AVX-512). A row's means are then
the same bits at any position in any product of full tiles (checked: 16 to 256 rows, offsets
1 to 77)."""

RESAMPLE_SLICE = 256
"""Bootstrap resamples weighted at a time: the float64 weights of at most 511 resamples of
11,000 seeds take 45 MB, against 178 MB for all 2,000."""


def resample_slices(n_boot: int, width: int = RESAMPLE_SLICE) -> list[tuple[int, int]]:
    """Consecutive slices of the resamples, ``width`` wide and the last up to twice that (a
    narrow last product takes another BLAS kernel: the slices then give the bits of one
    product over all resamples, checked on 2 to 11,112 seeds and 100 to 4,001 resamples)."""
    edges = list(range(0, n_boot, width))
    if len(edges) > 1 and n_boot - edges[-1] < width:
        edges.pop()
    return list(zip(edges, [*edges[1:], n_boot], strict=True))


def _block_stats(
    v: np.ndarray, n_boot: int, seed: int, level: float, chunk: int = 256
) -> dict[str, np.ndarray]:
    """Statistics of each row of ``v`` (G, n): all groups of one sample size, vectorised
    (the bootstrap means ``chunk`` groups at a time: 4 MB with 2,000 resamples). A chunk is
    padded with zero rows to a multiple of ``TILE_ROWS``, so every row is in a full tile of the
    BLAS kernel: a group's means, and so its interval, are the same bits whichever groups are
    summarised beside it (a product's edge rows take other kernels, whose sums round
    differently)."""
    g, n = v.shape
    q = np.percentile(v, [5.0, 50.0, 95.0], axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        std = v.std(axis=1, ddof=1) if n > 1 else np.full(g, np.nan)
    ci = np.full((2, g), np.nan)
    if n > 1:
        tails = [(1.0 - level) / 2.0, (1.0 + level) / 2.0]
        means = np.empty((g, n_boot))
        # one BLAS thread: a multi-threaded product rounds some means differently, and the same
        # scenario's node CIs then differed in their last bits between a worker (one thread)
        # and the report's process finishing a split scenario (13 of 32,490 at 100 seeds)
        with blas_controller().limit(limits=1, user_api="blas"):
            for b0, b1 in resample_slices(n_boot):
                weights = boot_counts(n, n_boot, seed)[b0:b1].T / n  # (n, b1 - b0)
                for start in range(0, g, chunk):
                    rows = v[start : start + chunk]
                    pad = -len(rows) % TILE_ROWS
                    if pad:
                        rows = np.vstack([rows, np.zeros((pad, n))])
                    means[start : start + chunk, b0:b1] = (rows @ weights)[: len(means) - start]
                del weights
        for start in range(0, g, chunk):
            ci[:, start : start + chunk] = row_quantiles(means[start : start + chunk], tails)
    return {"n": np.full(g, n), "mean": v.mean(axis=1), "std": std, "p5": q[0], "p50": q[1],
            "p95": q[2], "ci_low": ci[0], "ci_high": ci[1]}


def grouped_statistics(
    values: np.ndarray, codes: np.ndarray, n_groups: int, n_boot: int = N_BOOT,
    seed: int = BOOT_SEED, level: float = LEVEL,
) -> dict[str, np.ndarray]:
    """Statistics of ``values`` per group code (0..n_groups-1); non-finite values are dropped.

    Returns
    -------
    dict of ndarray (n_groups,)
        ``n``, ``mean``, ``std`` (ddof=1), ``p5``, ``p50``, ``p95``, ``ci_low``, ``ci_high``
        (bootstrap percentile CI of the mean), ``char_normal`` (mean + 1.645 std).
    """
    keep = np.isfinite(values)
    values, codes = np.asarray(values, float)[keep], np.asarray(codes)[keep]
    order = np.argsort(codes, kind="stable")
    values, codes = values[order], codes[order]
    sizes = np.bincount(codes, minlength=n_groups)
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    out = {k: np.full(n_groups, np.nan) for k in
           ("mean", "std", "p5", "p50", "p95", "ci_low", "ci_high")}
    out["n"] = np.zeros(n_groups, dtype=int)
    for n in np.unique(sizes[sizes > 0]):
        groups = np.flatnonzero(sizes == n)
        block = _block_stats(values[starts[groups, None] + np.arange(n)], n_boot, seed, level)
        for k, v in block.items():
            out[k][groups] = v
    out["char_normal"] = out["mean"] + NORMAL_95 * out["std"]
    return out


def row_statistics(
    values: np.ndarray, n_boot: int = N_BOOT, seed: int = BOOT_SEED, level: float = LEVEL,
) -> dict[str, np.ndarray]:
    """:func:`grouped_statistics` of each row of ``values`` (G, n), all finite: the same
    bits, without the codes, the sort and the gathered copy (a scenario's node DAF at 11,000
    seeds: four arrays of 32 MB fewer)."""
    if not np.isfinite(values).all():
        raise ValueError("row_statistics: the values must be finite")
    block = _block_stats(np.ascontiguousarray(values, dtype=float), n_boot, seed, level)
    out = {k: block[k] for k in ("mean", "std", "p5", "p50", "p95", "ci_low", "ci_high")}
    out["n"] = block["n"]
    out["char_normal"] = out["mean"] + NORMAL_95 * out["std"]
    return out


def bootstrap_mean_ci(
    sample: np.ndarray, n_boot: int = N_BOOT, seed: int = BOOT_SEED, level: float = LEVEL
) -> tuple[float, float]:
    """Bootstrap percentile confidence interval of the mean of a 1-D sample (NaN if n < 2)."""
    stats = grouped_statistics(np.asarray(sample, float), np.zeros(len(sample), int), 1,
                               n_boot, seed, level)
    return float(stats["ci_low"][0]), float(stats["ci_high"][0])


def group_codes(frame: pd.DataFrame, by: list[str]) -> np.ndarray:
    """Each row's group number, as ``frame.groupby(by, dropna=False, sort=True).ngroup()``
    numbers them (groups in sorted key order, a missing key last), from one sorted
    factorisation per column: about a third less memory and time than the group-by on a
    scenario's 810,000 factor rows."""
    combined, size = np.zeros(len(frame), dtype=np.int64), 1
    for col in by:
        codes, uniques = pd.factorize(frame[col], sort=True, use_na_sentinel=False)
        size *= max(1, len(uniques))
        if size >= 2**62:  # mixed-radix codes would overflow: let pandas number the groups
            return frame.groupby(by, dropna=False, sort=True, observed=True).ngroup().to_numpy()
        combined = combined * len(uniques) + codes
    return np.unique(combined, return_inverse=True)[1].reshape(-1)


def seed_statistics(
    frame: pd.DataFrame, values: list[str], by: list[str], n_boot: int = N_BOOT,
    seed: int = BOOT_SEED, level: float = LEVEL,
) -> pd.DataFrame:
    """Statistics over the rows of each group (the seeds of a scenario), one row per quantity.

    Parameters
    ----------
    frame : DataFrame
    values : list of str
        Columns to summarise (NaN values are left out of their group's sample).
    by : list of str
        Grouping columns (NaN is a group of its own).

    Returns
    -------
    DataFrame
        ``by`` columns, ``quantity`` and the columns of :func:`grouped_statistics`.
    """
    codes = group_codes(frame, by)
    groups, first = np.unique(codes, return_index=True)
    keys = frame.iloc[first][by].reset_index(drop=True)  # the rows first, then the columns
    out = []
    for col in values:
        st = grouped_statistics(frame[col].to_numpy(float), codes, len(groups), n_boot, seed,
                                level)
        out.append(keys.assign(quantity=col, **st))
    return pd.concat(out, ignore_index=True)


def repeated_statistics(
    pieces: list[tuple[pd.DataFrame, dict[str, np.ndarray]]], by: list[str],
    n_boot: int = N_BOOT, seed: int = BOOT_SEED, level: float = LEVEL,
) -> pd.DataFrame:
    """:func:`seed_statistics` of frames whose rows are blocks with the ``by`` columns of a
    first block (one crossing's factor rows of one piece: its orientations), one block per
    seed, given their value columns only: the same rows, without the frames, in the order of
    the pieces, then of the columns (sort them as one call on all the rows would order them).

    Parameters
    ----------
    pieces : list of (DataFrame, dict of ndarray)
        Per frame, its first block's rows (at least the ``by`` columns) and its value columns
        (column -> values over all the blocks, block after block).
    by : list of str
        Grouping columns.

    Notes
    -----
    The groups of every piece whose column is all finite and that has one row per group in a
    block are summarised in one :func:`row_statistics` call (one set of products for many
    small pieces); the others by :func:`grouped_statistics`. A group's statistics do not
    depend on the groups beside it (:func:`_block_stats`), so these are the bits of
    :func:`seed_statistics`.
    """
    stacked: dict[int, list[np.ndarray]] = {}  # seeds -> the row blocks of that many seeds
    parts = []  # (keys, column, statistics or (seeds, first row in that stack))
    for first, values in pieces:
        codes = group_codes(first, by)
        groups, at = np.unique(codes, return_index=True)
        keys = first.iloc[at][by].reset_index(drop=True)
        once = len(groups) == len(first)  # each group one row of a block
        for col, v in values.items():
            v = np.asarray(v, float)
            blocks = v.size // max(1, len(first))
            if once and np.isfinite(v).all():  # the groups are the block's rows
                rows = stacked.setdefault(blocks, [])
                parts.append((keys, col, (blocks, sum(len(r) for r in rows))))
                rows.append(v.reshape(blocks, len(first)).T[np.argsort(codes)])
            else:
                parts.append((keys, col, grouped_statistics(
                    v, np.tile(codes, blocks), len(groups), n_boot, seed, level)))
    done = {w: row_statistics(np.vstack(rows), n_boot, seed, level)
            for w, rows in stacked.items()}
    out = []
    for keys, col, st in parts:
        if isinstance(st, tuple):  # rows of its stack's statistics
            (w, a), n = st, len(keys)
            st = {k: v[a : a + n] for k, v in done[w].items()}
        out.append(keys.assign(quantity=col, **st))
    return pd.concat(out, ignore_index=True) if out else pd.DataFrame()
