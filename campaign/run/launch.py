"""Launching a campaign: plan -> backend -> store.

A launch validates everything it can before writing anything (config, counts, backend choice,
whether the directory can hold this campaign), then holds the store's lock for the whole run: a
second launch on the same store is refused with :class:`~campaign.errors.StoreLockedError`. If
the store cannot be written (unwritable path, full disk), the launch stops with a one-line
:class:`~campaign.errors.StoreWriteError`; what was stored before stays, and a rerun resumes.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import os
import shutil
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from campaign.columns import TABLES
from campaign.config.checks import count_problem
from campaign.config.loading import backend_choice, load_config, validate_config
from campaign.config.schema import BackendConfig, CampaignConfig
from campaign.errors import ConfigError, StoreWriteError
from campaign.run import until_ci as precision
from campaign.run.execute import JobResult, apply_finish
from campaign.run.job import Job
from campaign.run.lean_rows import with_reference
from campaign.run.local import Backend, Finish, LocalBackend, run_jobs
from campaign.run.plan import Plan, make_plan
from campaign.run.record import encode_files, job_record, row_keys, store_meta, value_frames
from campaign.run.security import TlsFiles
from campaign.run.writer import ResultWriter
from campaign.store.lean import LEAN
from campaign.store.repair import launch_warnings
from campaign.store.store import Store

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class LaunchSummary:
    """What one launch did.

    Attributes
    ----------
    store : Path
        Store directory.
    name, config_hash : str
    planned : int
        Jobs of this launch (static ones and ``seeds`` crossings per grid cell).
    skipped : int
        Of those, already done in the store before this launch.
    done, failed : int
        Finished now, successfully or not.
    wall_s : float
        Wall time of the launch (s).
    failures : tuple of (job_id, reason)
    """

    store: Path
    name: str
    config_hash: str
    planned: int
    skipped: int
    done: int
    failed: int
    wall_s: float
    failures: tuple[tuple[str, str], ...] = ()

    @property
    def ok(self) -> bool:
        """True when no job failed."""
        return self.failed == 0

    def __str__(self) -> str:
        return (
            f"campaign '{self.name}' -> {self.store}: {self.planned} jobs, {self.skipped} already "
            f"done, {self.done} done now, {self.failed} failed ({self.wall_s:.1f} s)"
        )


def launch(
    config: str | os.PathLike[str] | CampaignConfig | dict[str, Any],
    *,
    jobs: int = 2,
    seeds: int | None = None,
    store: str | os.PathLike[str] | None = None,
    new_store: bool = False,
    progress: bool = True,
    backend: str | None = None,
    scheduler: str | None = None,
    until_ci: float | None = None,
    max_seeds: int | None = None,
    until_moments: str | None = None,
    tls: TlsFiles | None = None,
) -> LaunchSummary:
    """Run a campaign's jobs that are not done yet and store their results.

    Parameters
    ----------
    config : path, CampaignConfig or mapping
        Campaign YAML file, or an already built config.
    jobs : int
        Worker processes; 1 runs everything in this process.
    seeds : int, optional
        Number of seeds instead of the config's (a quick run, or more seeds).
    store : path, optional
        Store directory instead of the config's (default ``data/<name>``).
    new_store : bool
        If the store holds a different campaign, delete it and start anew (else refused).
    progress : bool
        Show a progress bar on stderr.
    backend : str, optional
        'local' or 'dask' instead of the config's ``backend.type`` ('dask' if only
        ``scheduler`` is given). Where jobs run never changes their results.
    scheduler : str, optional
        Dask scheduler address (``tcp://host:port``); 'dask' without one starts a local
        cluster of ``jobs`` worker processes.
    until_ci : float, optional
        Add seeds in rounds, per scenario, until the half-width of the 95 % confidence interval
        of the mean FDAF of each ``until_moments`` type is at most this (see
        :mod:`campaign.run.until_ci`).
    max_seeds : int, optional
        With ``until_ci``: most seeds per scenario (default 10 x the first round's).
    until_moments : str, optional
        With ``until_ci``: comma-separated moment types (default ``mx_sag``).
    tls : TlsFiles, optional
        Certificate files of a ``tls://`` scheduler (default: the Dask configuration's,
        :mod:`campaign.run.security`).

    Raises
    ------
    ConfigError, StoreError, BackendError
        Before anything is written: invalid config, counts or backend; a directory that cannot
        hold this campaign; another launch holding the store's lock; no Dask cluster.
    StoreWriteError
        The store could not be written; jobs stored before stay, a rerun resumes.
    """
    t0 = time.perf_counter()
    problem = count_problem("jobs", jobs) or (
        count_problem("seeds", seeds) if seeds is not None else None
    )
    if problem:
        raise ConfigError(problem)
    plan = make_plan(as_config(config), seeds)
    until = precision.until_ci(until_ci, max_seeds, until_moments, plan)
    where = backend_choice(plan.config.backend, backend, scheduler)
    st = Store(store if store is not None else plan.store_dir)
    st.check(plan.config_hash, new_store=new_store)  # read-only: refuse before creating anything
    log.info("plan %s: %d jobs, config %s, store %s", plan.name, len(plan.jobs),
             plan.config_hash, st.root)
    todo, failures, planned = _run(plan, st, where, jobs, new_store=new_store,
                                   progress=progress, until=until, tls=tls)
    return LaunchSummary(
        store=st.root,
        name=plan.name,
        config_hash=plan.config_hash,
        planned=planned,
        skipped=planned - len(todo),
        done=len(todo) - len(failures),
        failed=len(failures),
        wall_s=time.perf_counter() - t0,
        failures=tuple(failures),
    )


def as_config(config: Any) -> CampaignConfig:
    """A validated config from a path, a mapping or a config."""
    if isinstance(config, CampaignConfig):
        return config
    if isinstance(config, dict):
        return validate_config(config)
    return load_config(config)


def _run(plan: Plan, st: Store, where: BackendConfig, n_jobs: int, *, new_store: bool,
         progress: bool, until: precision.UntilCI | None = None,
         tls: TlsFiles | None = None) -> tuple[list[Job], list[tuple[str, str]], int]:
    """Hold the lock, prepare the store, run the jobs not done yet, then the rounds of seeds
    ``until`` a precision if given; (jobs run, failures, jobs planned)."""
    failures: list[tuple[str, str]] = []
    written: list[str] = []
    todo: list[Job] = []
    planned = 0

    def write(result: JobResult) -> None:
        if in_loop:  # encoded in the writer thread, beside the next job
            result = apply_finish(result, encode)
        record = job_record(result, plan.config_hash)
        if result.status == "done" and result.encoded is not None:
            record = st.write_done(record, encoded=result.encoded)
        elif result.status == "done":
            record = st.write_done(record, row_keys(result.job), value_frames(result, lean))
        else:
            st.write_failed(record)
            failures.append((result.job.job_id, result.reason))
            log.warning("job %s failed: %s", result.job.job_id, result.reason)
        written.append(result.job.job_id)
        table.add(record)

    created = not st.root.exists()
    lean = plan.config.storage.planes == LEAN
    # The jobs run in this process: their files are encoded in the writer thread. A lean
    # crossing's encoding needs its static reference, which may take a static analysis (whose
    # one-BLAS-thread limit and model cache are the process's): it is found where the jobs run
    # (campaign.run.lean_rows.with_reference), the encoding then needs no analysis.
    in_loop = where.type == "local" and n_jobs == 1
    with _write_errors(st, written, todo), st.lock():
        try:
            with open_backend(where, n_jobs, tls) as runner:  # connected before writing anything
                target = max(plan.seeds, plan.config.seeds, _previous_target(st, plan))
                st.prepare(precision.merged_meta(st, store_meta(plan, target)),
                           new_store=new_store)
                st.clean()
                for warning in launch_warnings(st):
                    log.warning("%s", warning)
                table = st.job_table()  # jobs.parquet, rewritten as jobs finish
                # the workers encode each job's files for this store; this process stores them
                encode = functools.partial(encode_files, lean=lean,
                                           schemas={t: st.schema(t) for t in TABLES})
                table.write()
                more = None if until is None else precision.SeedRounds(plan, until, st)
                batch: list[Job] = list(plan.jobs)
                while batch:
                    done_before = st.done_ids()
                    new = [j for j in batch if j.job_id not in done_before]
                    todo += new
                    planned += len(batch)
                    log.info("%d jobs to run, %d already done", len(new), len(batch) - len(new))
                    with ResultWriter(write) as writer:  # each write overlaps the next job
                        run_jobs(new, writer, progress=progress, backend=runner,
                                 finish=_here(in_loop, lean, encode))
                    batch = more.next_jobs() if more is not None else []
            table.write()
            st.tidy()
        except BaseException:
            if created and not st.exists():  # nothing stored: leave no trace (lock held)
                shutil.rmtree(st.root, ignore_errors=True)
            raise
    return todo, failures, planned


def _here(in_loop: bool, lean: bool, encode: Finish) -> Finish | None:
    """What is applied to a done result where its job ran: its encoding (``encode``) where
    the jobs run in worker processes; in this process, only a lean crossing's static reference
    (the writer thread encodes)."""
    if not in_loop:
        return encode
    return with_reference if lean else None


@contextlib.contextmanager
def open_backend(where: BackendConfig, n_jobs: int, tls: TlsFiles | None = None
                 ) -> Iterator[Backend]:
    """The backend that runs the jobs (a Dask client is connected here and closed after;
    ``tls``: its certificates for a ``tls://`` scheduler)."""
    if where.type == "local":
        yield LocalBackend(n_jobs)
        return
    from campaign.run.dask import dask_backend

    with dask_backend(where.scheduler, n_workers=n_jobs, tls=tls) as runner:
        yield runner


@contextlib.contextmanager
def _write_errors(st: Store, written: list[str], todo: list[Job]) -> Iterator[None]:
    """Turn an OSError of the store into a one-line :class:`StoreWriteError`."""
    try:
        yield
    except OSError as exc:
        where = f" ({exc.filename})" if exc.filename else ""
        reason = f"{exc.strerror or type(exc).__name__}{where}"
        if not todo:
            raise StoreWriteError(f"{st.root}: cannot write the store: {reason}") from None
        raise StoreWriteError(
            f"{st.root}: writing the store failed: {reason}; {len(written)} of {len(todo)} "
            "jobs of this launch were stored; the launch stopped, rerun it to resume"
        ) from None


def _previous_target(st: Store, plan: Plan) -> int:
    """Target seeds recorded by earlier launches of the same config (0 if none)."""
    if not st.exists():
        return 0
    meta = st.meta()
    return int(meta.get("seeds", 0)) if meta.get("config_hash") == plan.config_hash else 0
