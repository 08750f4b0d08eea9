"""How precise each scenario's mean FDAF is: the half-width of its 95 % confidence interval.

The half-width is (``ci_high`` - ``ci_low``) / 2 of the summary's bootstrap interval of the mean
FDAF (theta over all orientations for plane types): the same resamples, so the same number the
``stats/`` summary gives for those crossings. It is computed from the fewest columns: the one
envelope (or plane) column of each asked moment type of each crossing, read once and kept
(:class:`FdafReader`), so that the rounds of ``campaign launch --until-ci`` and
``campaign status`` read each crossing's file once.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from campaign.analysis.amplification import DAF_REL_TOL, amplification
from campaign.analysis.statistics import BOOT_SEED, N_BOOT, grouped_statistics
from campaign.columns import MOMENTS, PLANE_MOMENTS, scenario_columns
from campaign.stats.scenario_jobs import ScenarioJobs, scenario_jobs, with_swept
from campaign.stats.store_reader import Store, read_cube

PRECISION_MOMENTS = {**MOMENTS, **PLANE_MOMENTS}
"""Moment types whose mean FDAF can be made precise (plane types: over all orientations)."""
DEFAULT_MOMENTS = ("mx_sag",)
BLOCK_JOBS = 64
"""Crossings read at a time."""


def parse_moments(text: str | Sequence[str] | None) -> tuple[str, ...]:
    """Moment types from a comma-separated list (default ``DEFAULT_MOMENTS``).

    Raises
    ------
    ValueError
        An unknown moment type (the message names it and the known ones).
    """
    if text is None:
        return DEFAULT_MOMENTS
    names = [m.strip() for m in (text.split(",") if isinstance(text, str) else text)]
    unknown = [m for m in names if m not in PRECISION_MOMENTS]
    if unknown or not names:
        raise ValueError(f"unknown moment type {unknown[0] if unknown else text!r}; one of "
                         + ", ".join(PRECISION_MOMENTS))
    return tuple(dict.fromkeys(names))


def hw_column(moment: str) -> str:
    """Column name of a moment type's half-width."""
    return f"hw_{moment}"


class FdafReader:
    """Per-crossing FDAF of some moment types, each crossing's column(s) read once.

    Parameters
    ----------
    store : Store
    moments : sequence of str
        Moment types of :data:`PRECISION_MOMENTS`.
    """

    def __init__(self, store: Store, moments: Sequence[str]):
        self.store = store
        self.moments = tuple(moments)
        self.cache: dict[str, np.ndarray] = {}

    def _table_moments(self, table: str) -> dict[str, tuple[str, float]]:
        """The asked moment types stored in ``table``."""
        kinds = MOMENTS if table == "envelopes" else PLANE_MOMENTS
        return {m: kinds[m] for m in self.moments if m in kinds}

    def _read(self, static: pd.DataFrame, totals: pd.DataFrame) -> None:
        """Compute and keep the FDAF of crossings not read yet."""
        out = np.full((len(totals), len(self.moments)), np.nan)
        for table in ("envelopes", "planes"):
            kinds = self._table_moments(table)
            if not kinds:
                continue
            cols = [c for c, _ in kinds.values()]
            s, t = (read_cube(self.store, table, j, cols) for j in (static, totals))
            if s is None or t is None:
                continue
            for m, (c, sign) in kinds.items():
                st, tt = sign * s.values[c][0], sign * t.values[c]
                st, tt = st.max(axis=0)[None], tt.max(axis=1)[:, None]  # over theta (planes)
                amp = amplification(st, tt, DAF_REL_TOL, with_daf=False)
                out[:, self.moments.index(m)] = amp.fdaf[:, 0]
        ids = sorted(totals["job_id"])  # the cube's order
        self.cache.update(zip(ids, out, strict=True))

    def fdaf(self, sj: ScenarioJobs) -> np.ndarray:
        """(J, M) FDAF of the scenario's crossings (job-id order) and the moment types."""
        todo = sj.totals[~sj.totals["job_id"].isin(self.cache.keys())]
        for static, rows in ScenarioJobs(sj.static, todo).pairs():
            for start in range(0, len(rows), BLOCK_JOBS):
                self._read(static, rows.iloc[start : start + BLOCK_JOBS])
        ids = sorted(sj.totals["job_id"])
        return np.array([self.cache[j] for j in ids]).reshape(len(ids), len(self.moments))

    def half_widths(self, sj: ScenarioJobs) -> dict[str, float]:
        """Half-width of the 95 % bootstrap interval of the mean FDAF, per moment type (NaN
        with fewer than two defined values)."""
        values = self.fdaf(sj)
        n_j, n_m = values.shape
        codes = np.repeat(np.arange(n_m), n_j)
        st = grouped_statistics(values.T.ravel(), codes, n_m, N_BOOT, BOOT_SEED)
        half = (st["ci_high"] - st["ci_low"]) / 2.0
        return {m: float(h) for m, h in zip(self.moments, half, strict=True)}


def precision_table(store: Store, moments: Sequence[str] = DEFAULT_MOMENTS) -> pd.DataFrame:
    """Per scenario with finished crossings: ``seeds`` (crossings done) and ``hw_<moment>``."""
    reader = FdafReader(store, moments)
    jobs = store.jobs()
    if jobs.empty:
        return pd.DataFrame()
    done = with_swept(jobs[jobs["job_id"].isin(store.done_ids())], list(store.swept()))
    rows = []
    for sj in scenario_jobs(done):
        hw = reader.half_widths(sj)
        rows.append({**sj.keys(), "seeds": len(sj.totals),
                     **{hw_column(m): v for m, v in hw.items()}})
    return pd.DataFrame(rows)


def with_precision(status: pd.DataFrame, precision: pd.DataFrame) -> pd.DataFrame:
    """The status table (one row per kind and scenario) with the precision columns beside its
    crossing rows (blank for static rows)."""
    if precision.empty:
        return status
    keys = [k for k in scenario_columns(precision.columns) if k in status.columns]
    prec = precision.assign(kind="total")
    for k in keys:  # the status table shows missing keys as '-'
        prec[k] = prec[k].astype(object).where(prec[k].notna(), "-")
    left = status.assign(**{k: status[k].astype(object) for k in keys})
    merged = left.merge(prec.assign(**{k: prec[k].astype(object) for k in keys}),
                        on=["kind", *keys], how="left")
    return merged
