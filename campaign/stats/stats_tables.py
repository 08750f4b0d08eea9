"""The ``stats/`` tables of a store: computed scenario by scenario from the stored envelopes,
written table by table as each scenario finishes (atomically, the manifest last), recomputed when
the set of finished jobs (or the parameters) change.

Each scenario is one task (:func:`campaign.stats.scenario_stream.scenario_tables`); ``mapper`` runs
the tasks (default: one after the other in this process; :func:`process_mapper` on local
processes, :mod:`campaign.stats.backends` on a Dask cluster) and must give their results in order,
so
the tables are the same wherever the tasks ran. Only one scenario's tables are held at a time;
when the tables are written and the tasks run in other processes, each task writes its tables to
the sink's spool directory (:func:`campaign.stats.folder.spool_tables`) and only the file names
travel back. On local processes the last scenarios, which would leave processes idle, are split
into parts whose reductions travel back and are finished here (:func:`_plan`).
"""

from __future__ import annotations

import os
from collections import Counter
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field, fields
from functools import partial
from pathlib import Path
from typing import Any

import pandas as pd

from campaign.analysis.amplification import DAF_REL_TOL
from campaign.analysis.critical import critical_rows
from campaign.analysis.cube import concat_frames, split_kinds
from campaign.analysis.statistics import BOOT_SEED, N_BOOT
from campaign.columns import MATCH_KEYS, PLANE_MOMENTS, SCENARIO_KEYS, scenario_columns
from campaign.physics.moments.capacity import LayerSection
from campaign.processes import in_processes
from campaign.stats.folder import (
    STATS_FORMAT,
    Part,
    TableSink,
    Tap,
    manifest_text,
    read_stats_manifest,
    spool_object,
    spool_tables,
    take_spooled,
)
from campaign.stats.layer_process import PendingLayers, config_layers
from campaign.stats.plane_stream import FactorEnvelope, enveloped_factors
from campaign.stats.scenario_jobs import ScenarioJobs, scenario_jobs, split_scenario, with_swept
from campaign.stats.scenario_stream import (
    StatsParams,
    reduced_tables,
    scenario_reductions,
    scenario_tables,
)
from campaign.stats.store_reader import (
    STATS_DIR,
    Store,
    open_store,
    read_cube,
    read_parquet_checked,
    value_columns,
)

Mapper = Callable[[Callable[[ScenarioJobs], dict], Iterable[ScenarioJobs]], Iterator[dict]]
"""Runs a function on each scenario and yields the results in the scenarios' order."""


@dataclass(frozen=True, eq=False)
class StatsTables:
    """The ``stats/`` tables of a store.

    Attributes
    ----------
    factors : per total job, :func:`job_factors`.
    summary : :func:`seed_statistics` of ``FACTOR_VALUES`` per scenario, moment and theta.
    node_summary : statistics of the DAF at every node per scenario and moment type (envelope
        types, and plane types over theta).
    critical : :func:`critical_orientations` of each static job.
    design : :func:`design_moments` per scenario (``design_quantile`` None: the envelope).
    design_critical : :func:`critical_orientations` of the design planes of each scenario.
    extremes : :func:`~campaign.analysis.extreme_values.extreme_value_table` per scenario:
    empirical,
        Gumbel and GEV 95th and 99th percentiles of the FDAF with bootstrap intervals.
    assessment, assessment_crossings, assessment_governing, assessment_exceedance,
    assessment_figures : rating factors per node, plane and face, each crossing's smallest
        margin, per scenario and traffic action the smallest rating factor and where it is,
        per scenario and fit the probability that a crossing exceeds the capacity, and what
        the report's assessment figures draw (:mod:`campaign.stats.assessment_stream`; empty
        without an ``assessment`` block).
    key : str
        Hash of the finished job ids and the parameters the tables were computed from.
    """

    factors: pd.DataFrame
    summary: pd.DataFrame
    node_summary: pd.DataFrame
    critical: pd.DataFrame
    design: pd.DataFrame
    design_critical: pd.DataFrame
    extremes: pd.DataFrame
    key: str
    assessment: pd.DataFrame = field(default_factory=pd.DataFrame)
    assessment_crossings: pd.DataFrame = field(default_factory=pd.DataFrame)
    assessment_governing: pd.DataFrame = field(default_factory=pd.DataFrame)
    assessment_exceedance: pd.DataFrame = field(default_factory=pd.DataFrame)
    assessment_figures: pd.DataFrame = field(default_factory=pd.DataFrame)


def table_names() -> list[str]:
    """Names of the tables of :class:`StatsTables`, in the order they are written."""
    return [f.name for f in fields(StatsTables) if f.name != "key"]


def _as_store(store: Store | str | os.PathLike[str]) -> Store:
    """An opened store."""
    return store if isinstance(store, Store) else open_store(store)


def _key_params(params: dict[str, Any]) -> dict[str, Any]:
    """What the tables' key hashes besides the finished jobs: parameters and format."""
    return {"stats_format": STATS_FORMAT, **params}  # as the manifest's key_params


def stats_key(store: Store, **params: Any) -> str:
    """Hash of the store's finished job ids, the statistics parameters, ``STATS_FORMAT`` and
    the config's ``assessment`` block."""
    block = store.meta().get("config", {}).get("assessment")
    return store.results_key(**_key_params(params), **({"assessment": block} if block else {}))


SCENARIO_ONLY = tuple(k for k in SCENARIO_KEYS if k not in MATCH_KEYS)
"""Scenario keys a static job has no value of (speed, road class)."""


def static_critical(st: Store, static: pd.DataFrame) -> pd.DataFrame:
    """Critical orientations of every static job (job-table rows ``static``)."""
    out = []
    for _, job in static.iterrows():
        cube = read_cube(st, "planes", job.to_frame().T, value_columns("planes"))
        if cube is not None:
            mags = {m: sign * cube.values[c][0] for m, (c, sign) in PLANE_MOMENTS.items()}
            keys = {k: job[k] for k in (*MATCH_KEYS, *scenario_columns(job.index), "job_id")
                    if k in job and k not in SCENARIO_ONLY}
            out.append(pd.DataFrame(critical_rows(mags, cube, keys)))
    return concat_frames(out)


def _serial(fn: Callable, items: Iterable) -> Iterator:
    """The default mapper: in this process, in order."""
    return map(fn, items)


def process_mapper(jobs: int) -> Mapper | None:
    """The mapper that runs the scenarios on ``jobs`` local processes, in order (None for one:
    this process). Each worker reads its scenario's files itself; only the tables travel. Its
    ``workers`` attribute says how many run at once (see :func:`_plan`)."""
    if jobs <= 1:
        return None
    mapper = partial(in_processes, jobs)
    mapper.workers = jobs  # type: ignore[attr-defined]
    return mapper


def _plan(scenarios: list[ScenarioJobs], workers: int) -> list[tuple[int, ScenarioJobs, bool]]:
    """The tasks (scenario index, its jobs or a part of them, whole?) of ``workers`` processes.

    A scenario at a time per process leaves processes idle while the last scenarios run (the
    ninth of nine on two processes: 6 s alone at 400 seeds): those are split into parts
    (:func:`~campaign.stats.scenario_jobs.split_scenario`) so that every process has one."""
    left = len(scenarios) % workers if workers > 1 else 0
    tasks = []
    for i, sj in enumerate(scenarios):
        split = left and i >= len(scenarios) - left
        parts = split_scenario(sj, -(-workers // left)) if split else [sj]
        tasks += [(i, part, len(parts) == 1) for part in parts]
    return tasks


def _task(root: str, params: StatsParams, directory: str | None,
          layers: dict[LayerSection, float], task: tuple[int, ScenarioJobs, bool]) -> Any:
    """One task of :func:`_plan` (in a worker): a whole scenario's tables (as spooled files when
    ``directory`` is given), or a part's reductions; ``layers``: capacities (kN m/m) known."""
    _, sj, whole = task
    if not whole:
        red = scenario_reductions(root, sj, params, layers, directory)
        return red if directory is None else spool_object(red, directory)
    tables = scenario_tables(root, sj, params, layers, directory)
    return tables if directory is None else spool_tables(tables, directory)


def _merged(parts: list) -> Any:
    """The first part's reductions extended by the others, in order (each a reduction or its
    spooled file, taken one at a time)."""
    take = lambda p: take_spooled(p) if isinstance(p, Path) else p  # noqa: E731
    first = take(parts[0])
    for later in parts[1:]:
        first.extend(take(later))
    return first


def _finish_task(root: str, directory: str, item: tuple[ScenarioJobs, list[Path]]
                 ) -> dict[str, Path]:
    """The tables of a split scenario from its parts' spooled reductions (in a worker, so that
    the report's process never holds a scenario's tables), as spooled files."""
    sj, parts = item
    return spool_tables(reduced_tables(root, sj, _merged(parts), directory), directory)


def _computed(st: Store, params: StatsParams, mapper: Mapper | None,
              spool: Path | None = None, layers: PendingLayers | None = None
              ) -> Iterator[dict[str, Part]]:
    """The tables of each scenario, then the critical orientations of the static jobs (a
    scenario's tables as spooled files when ``spool`` is given and ``mapper`` runs the tasks).
    A scenario split into parts (:func:`_plan`) has its tables made here from its parts'
    reductions, in order. ``layers``: the config's layer capacities, started earlier (else
    started here)."""
    layers = layers or config_layers(st.meta().get("config", {}))
    try:
        yield from _scenario_results(st, params, mapper, spool, layers)
    finally:
        layers.cancel()  # an error or no jobs: the child's capacities are not needed


def _scenario_results(st: Store, params: StatsParams, mapper: Mapper | None,
                      spool: Path | None, layers: PendingLayers) -> Iterator[dict[str, Part]]:
    """:func:`_computed`, the config's layer capacities under way."""
    jobs = st.jobs()
    if jobs.empty:
        return
    done = with_swept(jobs[jobs["job_id"].isin(st.done_ids())], list(st.swept()))
    scenarios = scenario_jobs(done)
    plan = _plan(scenarios, getattr(mapper, "workers", 1))
    directory = None if spool is None else str(spool)  # the tables travel as files
    task = partial(_task, str(st.root), params, directory, layers.result())
    n_parts = Counter(i for i, _, _ in plan)
    parts: dict[int, list] = {}
    split: list[tuple[ScenarioJobs, list[Path]]] = []  # spooled parts, finished by a task
    for (i, _, whole), result in zip(plan, (mapper or _serial)(task, plan), strict=True):
        if whole:
            yield result
            continue
        parts.setdefault(i, []).append(result)
        if len(parts[i]) == n_parts[i] and directory is not None:
            split.append((scenarios[i], parts.pop(i)))
        elif len(parts[i]) == n_parts[i]:
            yield reduced_tables(str(st.root), scenarios[i], _merged(parts.pop(i)))
    if split:  # the split scenarios are the last ones: their order is kept
        yield from mapper(partial(_finish_task, str(st.root), directory), split)
    yield {"critical": static_critical(st, split_kinds(done)[0])}


def write_stats(
    store: Store | str | os.PathLike[str], params: StatsParams | None = None,
    mapper: Mapper | None = None, taps: dict[str, Tap] | None = None,
    layers: PendingLayers | None = None,
) -> str:
    """Compute the statistics into ``<store>/stats/`` (see :func:`compute_stats`); their key.
    ``taps``: table name -> callable given each row group written to it (:class:`TableSink`);
    ``layers``: the config's layer capacities, started earlier
    (:func:`~campaign.stats.layer_process.config_layers`)."""
    st = _as_store(store)
    params = params or StatsParams()
    layers = layers or config_layers(st.meta().get("config", {}))
    key = stats_key(st, **params.as_dict())
    with TableSink(table_names(), st.root / STATS_DIR, taps) as sink:
        for tables in _computed(st, params, mapper, sink.spool, layers):
            sink.add(tables)
        sink.commit(manifest_text(key, params.as_dict(), table_names()))
    return key


def compute_stats(
    store: Store | str | os.PathLike[str], rel_tol: float = DAF_REL_TOL, n_boot: int = N_BOOT,
    seed: int = BOOT_SEED, design_quantile: float | None = None, write: bool = True,
    mapper: Mapper | None = None,
) -> StatsTables:
    """Compute the statistics of a store's finished jobs, one scenario at a time.

    Parameters
    ----------
    store : Store or path
    rel_tol : float
        DAF guard (see :mod:`campaign.analysis.amplification`).
    n_boot, seed : int
        Bootstrap resamples and seed.
    design_quantile : float, optional
        Design moments as this quantile over seeds instead of the envelope over seeds.
    write : bool
        Write the tables to ``<store>/stats/`` scenario by scenario (the manifest last) and
        return them as read back; else keep them in memory only.
    mapper : callable, optional
        Where the scenarios run (see the module docstring).
    """
    st = _as_store(store)
    params = StatsParams(rel_tol, n_boot, seed, design_quantile)
    if write:
        return _read_tables(st, write_stats(st, params, mapper))
    parts: dict[str, list[pd.DataFrame]] = {}
    for tables in _computed(st, params, mapper):
        for name, frame in tables.items():
            parts.setdefault(name, []).append(frame)
    frames = {n: concat_frames(parts.get(n, [])) for n in table_names()}
    # a table without rows (no assessment block) as the sink writes it and Parquet reads it
    frames = {n: f if len(f.columns) else pd.DataFrame(columns=pd.Index([], dtype=object))
              for n, f in frames.items()}
    return StatsTables(**frames, key=stats_key(st, **params.as_dict()))


def _manifest(store: Store) -> dict[str, Any] | None:
    """The stats manifest, or None."""
    return read_stats_manifest(store.root / STATS_DIR)


def _read_tables(st: Store, key: str, plane_envelope: bool = False,
                 factors: pd.DataFrame | None = None) -> StatsTables:
    """The stored tables (``plane_envelope``: the factors' plane rows as their envelope over
    crossings, :func:`campaign.stats.plane_stream.enveloped_factors`; ``factors``: that
    table already formed, as the statistics wrote it)."""
    directory = st.root / STATS_DIR
    tables = {}
    for n in table_names():
        path = directory / f"{n}.parquet"
        if n == "factors" and factors is not None:
            tables[n] = factors
        elif n == "factors" and plane_envelope:
            tables[n] = enveloped_factors(path, st.root)
        elif n == "assessment" and plane_envelope:  # the report reads it in batches
            tables[n] = pd.DataFrame()
        else:
            tables[n] = read_parquet_checked(path, st.root)
    return StatsTables(**tables, key=key)


def stats_current(store: Store | str | os.PathLike[str]) -> bool:
    """True when ``stats/`` holds the statistics of the store's present finished jobs."""
    st = _as_store(store)
    man = _manifest(st)
    return (man is not None and man.get("format") == STATS_FORMAT
            and man.get("key") == stats_key(st, **man.get("params", {})))


def chosen_params(store: Store, **params: Any) -> StatsParams:
    """``params`` over those of the stored tables (when none are given) over the defaults."""
    man = _manifest(store)
    stored = man.get("params", {}) if man and man.get("format") == STATS_FORMAT else {}
    return StatsParams(**{**(stored if not params else {}), **params})


def ensure_stats(
    store: Store | str | os.PathLike[str], mapper: Mapper | None = None, **params: Any
) -> str:
    """Make ``stats/`` current (recomputed unless it holds these parameters' tables of the
    present finished jobs) without reading it back; the tables' key.

    Parameters as for :func:`load_stats`.
    """
    return _ensure(_as_store(store), mapper, None, **params)[0]


def _ensure(st: Store, mapper: Mapper | None, taps: dict[str, Tap] | None,
            **params: Any) -> tuple[str, bool]:
    """:func:`ensure_stats`, with the sink's ``taps`` if it computes; the key, and whether it
    computed."""
    chosen = chosen_params(st, **params)
    man = _manifest(st)
    # no current tables: the capacities' child runs while the key looks at the store
    stale = man is None or man.get("format") != STATS_FORMAT
    layers = config_layers(st.meta().get("config", {})) if stale else None
    try:
        key = stats_key(st, **chosen.as_dict())
        if man is not None and man.get("key") == key:
            return key, False
        return write_stats(st, chosen, mapper, taps, layers), True
    finally:
        if layers is not None:
            layers.cancel()


def load_stats(
    store: Store | str | os.PathLike[str], mapper: Mapper | None = None, *,
    plane_envelope: bool = False, **params: Any
) -> StatsTables:
    """The store's statistics: read from ``stats/`` if current, else recomputed and written.

    Parameters
    ----------
    store : Store or path
    mapper : callable, optional
        Where the scenarios run if the statistics are recomputed (see :func:`compute_stats`).
    plane_envelope : bool
        Read ``factors`` with its per-crossing plane rows (m_n, m_nt at every theta) replaced
        by their envelope over the crossings of each scenario, in bounded memory
        (:func:`campaign.stats.plane_stream.enveloped_factors`; what the report needs).
    **params
        Parameters of :func:`compute_stats` (default: those of the stored tables, else the
        defaults); stored tables of other parameters or other finished jobs are recomputed.
    """
    st = _as_store(store)
    if not plane_envelope:
        return _read_tables(st, ensure_stats(st, mapper, **params))
    # when they are computed now, the envelope is formed as the factors are written
    envelope = FactorEnvelope()
    key, computed = _ensure(st, mapper, {"factors": envelope.add}, **params)
    return _read_tables(st, key, True, envelope.frame() if computed else None)
