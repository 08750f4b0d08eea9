"""Seeds until the answer is precise: the rounds of ``campaign launch CONFIG --until-ci W``.

The first round is the plain launch (the config's seeds, or ``--seeds``). After each round, every
scenario still open is judged on its seeds 0..n-1: when the half-width of the 95 % confidence
interval of the mean FDAF (:mod:`campaign.stats.ci_precision`) of every listed moment type is at
most W, or n has reached ``max_seeds``, it is closed and gets no more seeds; otherwise it gets
seeds n..n'-1, n' = the seeds the 1/sqrt(n) law of the interval predicts for W, with a 10 %
margin, at least 10 % and at most 100 % more than n, and at most ``max_seeds``. The seeds of a
scenario are therefore always 0..n-1, the seeds a plain launch of n seeds uses, and the rounds
are a pure function of the stored results: a rerun of the same command replays them, running only
the jobs not done yet (it resumes).

``campaign.json`` keeps every job any launch planned (:func:`merged_meta`: its ``planned`` list
is the union, so ``campaign status`` counts every stored crossing and a later plain launch keeps
them), ``seeds`` stays the plain target, and ``until_ci`` records the target and, per scenario,
the seeds reached and their half-widths.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass
from typing import Any

import pandas as pd

from campaign.columns import FIXED_SWEEPS, SCENARIO_KEYS, STATIC, STATIC_ID, TOTAL, is_swept_column
from campaign.errors import ConfigError
from campaign.run.job import Job
from campaign.run.plan import Plan
from campaign.run.record import planned_row, static_id, store_meta
from campaign.stats.ci_precision import DEFAULT_MOMENTS, FdafReader, parse_moments
from campaign.stats.scenario_jobs import ScenarioJobs
from campaign.store.store import Store

log = logging.getLogger(__name__)

MARGIN = 1.1
"""Seeds planned over the 1/sqrt(n) prediction, and the least growth of an open scenario."""
MAX_GROWTH = 2.0
"""Most seeds of a round relative to the previous round's."""
MAX_SEEDS_FACTOR = 10
"""Default ``max_seeds``: this many times the first round's seeds."""


@dataclass(frozen=True)
class UntilCI:
    """The precision a launch adds seeds for.

    Attributes
    ----------
    width : float
        Largest half-width of the 95 % interval of the mean FDAF (-).
    moments : tuple of str
        Moment types that must reach it.
    max_seeds : int
        Most seeds per scenario.
    """

    width: float
    moments: tuple[str, ...]
    max_seeds: int


def until_ci(width: float | None, max_seeds: int | None, moments: str | None,
             plan: Plan) -> UntilCI | None:
    """The validated ``--until-ci`` options of a launch (None without ``--until-ci``).

    Raises
    ------
    ConfigError
        One line naming the option.
    """
    if width is None:
        for name, value in (("--max-seeds", max_seeds), ("--until-moments", moments)):
            if value is not None:
                raise ConfigError(f"{name}: only with --until-ci")
        return None
    if not width > 0:
        raise ConfigError(f"--until-ci: must be > 0 (got {width!r})")
    if not plan.config.static:
        raise ConfigError("--until-ci: the FDAF needs the static jobs (static: true)")
    limit = MAX_SEEDS_FACTOR * plan.seeds if max_seeds is None else max_seeds
    if limit < plan.seeds:
        raise ConfigError(f"--max-seeds: must be at least the first round's {plan.seeds} seeds "
                          f"(got {limit})")
    try:
        names = parse_moments(moments) if moments is not None else DEFAULT_MOMENTS
    except ValueError as exc:
        raise ConfigError(f"--until-moments: {exc}") from None
    return UntilCI(float(width), names, int(limit))


def next_seeds(n: int, half_widths: list[float], spec: UntilCI) -> int:
    """Seeds of a scenario's next round (``n``: it is closed).

    NaN half-widths (fewer than two defined values) double the seeds.
    """
    if n >= spec.max_seeds or all(h <= spec.width for h in half_widths):
        return n
    worst = max((h for h in half_widths if h == h), default=math.nan)
    if worst != worst:
        want = MAX_GROWTH * n
    else:
        want = min(MAX_GROWTH, max(MARGIN, MARGIN * (worst / spec.width) ** 2)) * n
    return int(min(spec.max_seeds, max(n + 1, math.ceil(want))))


def _key(job: Job) -> tuple:
    """The scenario of a job: (key, value) of the fixed keys, then of its swept keys."""
    s = job.scenario()
    return (tuple((k, s[k]) for k in SCENARIO_KEYS)
            + tuple((k, v) for k, v in job.sweeps if k not in FIXED_SWEEPS))


def _rows(jobs: list[Job]) -> pd.DataFrame:
    """Job-table-like rows of jobs (id, kind, scenario keys, seed)."""
    return pd.DataFrame([planned_row(j) for j in jobs])


class SeedRounds:
    """The rounds of one ``--until-ci`` launch (see the module docstring).

    Parameters
    ----------
    plan : Plan
        The launch's plan; its jobs are the first round.
    spec : UntilCI
    store : Store
    """

    def __init__(self, plan: Plan, spec: UntilCI, store: Store):
        self.plan, self.spec, self.store = plan, spec, store
        self.reader = FdafReader(store, spec.moments)
        self.jobs: dict[tuple, list[Job]] = {}
        for j in plan.jobs:  # seed-major: seeds 0..n-1 of each scenario, in order
            if j.kind == TOTAL:
                self.jobs.setdefault(_key(j), []).append(j)
        self.seeds = {k: plan.seeds for k in self.jobs}
        self.open = set(self.jobs)
        self.half: dict[tuple, dict[str, float]] = {}
        self.judged: dict[tuple, int] = {}
        self.round = 0

    def _seed_jobs(self, key: tuple, stop: int) -> list[Job]:
        """The scenario's jobs of seeds 0..stop-1: the plan's jobs of those seeds (a job's
        identity does not depend on how many seeds are planned)."""
        have = self.jobs[key]
        have += [dataclasses.replace(have[0], seed=s) for s in range(len(have), stop)]
        return have[:stop]

    def _judge(self, key: tuple, done: set[str]) -> dict[str, float]:
        """Half-widths of a scenario on its done seeds among 0..n-1 (empty if none is done)."""
        mine = [j for j in self._seed_jobs(key, self.seeds[key]) if j.job_id in done]
        if not mine:
            return {}
        totals = _rows(mine).assign(**{STATIC_ID: [static_id(j) for j in mine]})
        totals = totals.sort_values("job_id").reset_index(drop=True)
        shared = mine[0].static_job()
        statics = (totals.assign(kind=STATIC) if shared is None
                   else _rows([shared]).assign(**{STATIC_ID: shared.job_id}))
        return self.reader.half_widths(ScenarioJobs(statics, totals))

    def next_jobs(self) -> list[Job]:
        """Judge the open scenarios on the store; the next round's jobs ([] when all closed)."""
        self.round += 1
        done = self.store.done_ids()
        extra: list[Job] = []
        for key in sorted(self.open, key=str):
            n = self.seeds[key]
            self.half[key], self.judged[key] = self._judge(key, done), n
            new = next_seeds(n, [self.half[key].get(m, math.nan) for m in self.spec.moments],
                             self.spec)
            if new == n:
                self.open.discard(key)
                continue
            extra += self._seed_jobs(key, new)[n:]
            self.seeds[key] = new
        log.info("round %d: %d scenarios open, %d jobs", self.round, len(self.open), len(extra))
        self.store.prepare(merged_meta(self.store, store_meta(self.plan, self.plan.seeds),
                                       extra, self.record()))
        return extra

    def record(self) -> dict[str, Any]:
        """The ``until_ci`` record of ``campaign.json``: the target, and per scenario its seeds
        (planned), the seeds last judged, their half-widths and the state."""
        rows = [{**dict(key), "seeds": n,
                 "judged_seeds": self.judged.get(key), "half_width": self.half.get(key, {}),
                 "state": self._state(key)}
                for key, n in sorted(self.seeds.items(), key=str)]
        return {"width": self.spec.width, "moments": list(self.spec.moments),
                "max_seeds": self.spec.max_seeds, "rounds": self.round, "scenarios": rows}

    def _state(self, key: tuple) -> str:
        """'open' (more seeds coming), 'precise' (every half-width at most W) or 'max_seeds'."""
        if key in self.open:
            return "open"
        half = self.half.get(key, {})
        return ("precise" if all(half.get(m, math.inf) <= self.spec.width
                                 for m in self.spec.moments) else "max_seeds")


def merged_meta(st: Store, meta: dict[str, Any], extra: list[Job] = (),
                until: dict[str, Any] | None = None) -> dict[str, Any]:
    """``meta`` (for ``campaign.json``) whose ``planned`` list also holds ``extra`` and every job
    planned before in the same campaign, with the ``until_ci`` record (``until``, else the
    previous one)."""
    planned = list(meta["planned"]) + [planned_row(j) for j in extra]
    old = st.meta() if st.exists() else {}
    if old.get("config_hash") == meta["config_hash"]:
        planned += old.get("planned", [])
        until = until if until is not None else old.get("until_ci")
        meta = {**meta, "seeds": max(int(old.get("seeds", 0)), int(meta["seeds"]))}
    unique = list({r["job_id"]: r for r in reversed(planned)}.values())[::-1]  # first of each
    return {**meta, "planned": unique, **({"until_ci": until} if until is not None else {})}


def format_until(record: dict[str, Any]) -> str:
    """The ``until_ci`` record as text: per scenario the seeds reached, the half-widths and the
    state."""
    lines = [f"until-ci {record['width']:g} on {', '.join(record['moments'])} (at most "
             f"{record['max_seeds']} seeds), {record['rounds']} round(s) after the first:"]
    for r in record["scenarios"]:
        hw = ", ".join(f"{m} {v:.4g}" for m, v in r["half_width"].items())
        swept = "".join(f", {k} {v}" for k, v in r.items() if is_swept_column(k))
        lines.append(f"  path {r['path']}, {r['speed']:g} m/s, class {r['road_class']}, "
                     f"damping {r['damping_ratio']:g}{swept}: {r['seeds']} seeds, half-width "
                     f"{hw} ({r['state']})")
    return "\n".join(lines)
