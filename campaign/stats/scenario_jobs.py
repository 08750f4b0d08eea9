"""The finished jobs of each scenario of a store, as the statistics take them: every crossing
with the static it is compared with, and a scenario split into consecutive parts of its
crossings for the processes that would otherwise wait on the last scenarios.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from campaign.analysis.cube import scenario_pairs, split_kinds
from campaign.columns import SCENARIO_KEYS, STATIC, STATIC_ID, scenario_columns

JOB_COLUMNS = ("job_id", "kind", *SCENARIO_KEYS, "seed", STATIC_ID)
"""Job-table columns a scenario's computation needs (and the swept keys, dotted names)."""

@dataclass(frozen=True, eq=False)
class ScenarioJobs:
    """The finished jobs of one scenario: the rows of its static references and its crossings'
    rows (sorted by job id), job-table columns ``JOB_COLUMNS`` and the swept keys.

    ``static`` holds one row per static the crossings are compared with (``kind`` 'static'):
    the scenario's static job, or, for crossings with their own static, one row per crossing
    under the crossing's id (its own static rows). ``totals[STATIC_ID]`` says which.
    ``whole``: the crossings of the whole scenario when these are a part of it.
    """

    static: pd.DataFrame
    totals: pd.DataFrame
    whole: int | None = None

    def keys(self) -> dict[str, Any]:
        """The scenario's key values (fixed keys, then swept keys by their dotted names)."""
        return {k: self.totals[k].iloc[0] for k in scenario_columns(self.totals.columns)}

    def own_statics(self) -> bool:
        """True when every crossing has its own static (several statics, each under its
        crossing's id)."""
        if STATIC_ID not in self.totals or len(self.static) == 1:
            return False
        ids = self.totals["job_id"]
        return bool((self.totals[STATIC_ID] == ids).all()
                    and self.static["job_id"].reset_index(drop=True).equals(ids))

    def pairs(self) -> Iterator[tuple[pd.DataFrame, pd.DataFrame]]:
        """(static row, its crossings' rows) for each static of the scenario, in static id
        order (one pair when the crossings share a static)."""
        if STATIC_ID not in self.totals or len(self.static) == 1:
            yield self.static.iloc[:1], self.totals
            return
        first = self.static.drop_duplicates("job_id").set_index("job_id", drop=False)
        for sid, rows in self.totals.groupby(STATIC_ID, sort=True):
            yield first.loc[[sid]].reset_index(drop=True), rows


def with_swept(jobs: pd.DataFrame, swept: list[str]) -> pd.DataFrame:
    """The job table with one column per swept key (dotted name) from each job's ``scenario``
    (None where a job does not sweep the key, e.g. the road keys of a static job)."""
    if not swept or "scenario" not in jobs:
        return jobs
    cells = jobs["scenario"].map(lambda c: c if isinstance(c, dict) else {})
    return jobs.assign(**{k: cells.map(lambda c, k=k: c.get(k)) for k in swept})


def scenario_jobs(jobs: pd.DataFrame) -> list[ScenarioJobs]:
    """The scenarios of a job table of finished jobs (and swept columns, :func:`with_swept`),
    in sorted scenario order; a scenario without its static is left out.

    Each crossing is paired with the static its record names (``static_id``): the static job
    of its path and bridge, or its own static (random bridge or vehicle); a job table without
    ``static_id`` (an older store) pairs by path, bridge and swept keys.
    """
    cols = [c for c in JOB_COLUMNS if c in jobs] + [c for c in scenario_columns(jobs.columns)
                                                    if c not in JOB_COLUMNS]
    static, total = split_kinds(jobs[cols])
    if STATIC_ID not in total or total[STATIC_ID].isna().any():
        return [ScenarioJobs(base.reset_index(drop=True),
                             rows.sort_values("job_id").reset_index(drop=True))
                for base, rows in scenario_pairs(static, total)]
    statics = pd.concat([static, _own_statics(total)], ignore_index=True)
    scen = scenario_columns(total.columns)
    out = []
    for _, rows in total.groupby(scen, dropna=False, sort=True, observed=True):
        base = statics[statics["job_id"].isin(set(rows[STATIC_ID]))]
        if base["job_id"].nunique() == rows[STATIC_ID].nunique():
            out.append(ScenarioJobs(base.sort_values("job_id").reset_index(drop=True),
                                    rows.sort_values("job_id").reset_index(drop=True)))
    return out


def _own_statics(total: pd.DataFrame) -> pd.DataFrame:
    """Static rows of the crossings that carry their own static (read from the static
    partition under the crossing's id)."""
    own = total[total[STATIC_ID] == total["job_id"]]
    return own.assign(kind=STATIC)


def split_scenario(sj: ScenarioJobs, parts: int) -> list[ScenarioJobs]:
    """The scenario's crossings in up to ``parts`` consecutive parts (in job order), each with
    the scenario's static; the scenario whole if its crossings have their own statics or are
    fewer than the parts. Reducing the parts and extending the first part's reductions by the
    others in order gives the scenario's tables exactly (blocks of crossings do not change
    them)."""
    shared = STATIC_ID not in sj.totals or len(sj.static) == 1
    if parts < 2 or not shared or len(sj.totals) < parts:
        return [sj]
    bounds = np.linspace(0, len(sj.totals), parts + 1).astype(int)
    return [ScenarioJobs(sj.static, sj.totals.iloc[a:b].reset_index(drop=True), len(sj.totals))
            for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
