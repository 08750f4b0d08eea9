"""Python API of the campaign layer: ``launch`` a campaign into a store, ``open_store`` to read it.

Data flows config -> jobs -> engine -> store: this module ties them together and is what the
CLI calls. A launch validates everything it can before writing anything (config, counts,
backend choice, whether the directory can hold this campaign), then holds the store's lock for
the whole run: a second launch on the same store is refused with :class:`StoreLockedError`. If
the store cannot be written (unwritable path, full disk), the launch stops with a one-line
:class:`StoreWriteError`; what was stored before stays, and a rerun resumes.
"""

from __future__ import annotations

import contextlib
import functools
import os
import re
import shutil
import subprocess
import time
from collections.abc import Iterator
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import campaign
from campaign.config import (
    SCHEDULER_PATTERN,
    CampaignConfig,
    ConfigError,
    canonical_config,
    config_hash,
    load_config,
    validate_config,
)
from campaign.jobs import Backend, Job, JobResult, LocalBackend, expand_jobs, run_jobs
from campaign.store import Store, StoreError, open_store

__all__ = ["LaunchSummary", "StoreWriteError", "launch", "open_store", "code_version"]
BACKENDS = ("local", "dask")


class StoreWriteError(StoreError):
    """The store could not be written (unwritable path, full disk); the launch stopped."""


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

    Raises
    ------
    ConfigError, StoreError, BackendError
        Before anything is written: invalid config, counts or backend; a directory that cannot
        hold this campaign; another launch holding the store's lock; no Dask cluster.
    StoreWriteError
        The store could not be written; jobs stored before stay, a rerun resumes.
    """
    t0 = time.perf_counter()
    cfg = _as_config(config)
    _check_counts(jobs, seeds)
    kind, address = _backend_choice(cfg, backend, scheduler)
    st = Store(store if store is not None else cfg.store_dir())
    h = config_hash(cfg)
    st.check(h, new_store=new_store)  # read-only: refuse before creating anything
    run_seeds = cfg.seeds if seeds is None else seeds
    planned = expand_jobs(cfg, seeds=run_seeds)
    version = code_version()
    failures: list[tuple[str, str]] = []
    written: list[str] = []
    todo: list[Job] = []

    def write(result: JobResult) -> None:
        record = _record(result, h, version)
        if result.status == "done":
            st.write_done(record, _row_keys(result.job), _frames(result))
        else:
            st.write_failed(record)
            failures.append((result.job.job_id, result.reason))
        written.append(result.job.job_id)

    created = not st.root.exists()
    with _write_errors(st, written, todo), st.lock():
        try:
            with _backend(kind, address, jobs) as runner:  # connected before writing anything
                target = max(run_seeds, cfg.seeds, _previous_target(st, h))
                st.prepare(_meta(cfg, h, target), new_store=new_store)
                st.clean()
                done_before = st.done_ids()
                todo += [j for j in planned if j.job_id not in done_before]
                run_jobs(todo, write, progress=progress, backend=runner)
            st.tidy()
        except BaseException:
            if created and not st.exists():  # nothing stored: leave no trace (lock held)
                shutil.rmtree(st.root, ignore_errors=True)
            raise
    return LaunchSummary(
        store=st.root,
        name=cfg.name,
        config_hash=h,
        planned=len(planned),
        skipped=len(planned) - len(todo),
        done=len(todo) - len(failures),
        failed=len(failures),
        wall_s=time.perf_counter() - t0,
        failures=tuple(failures),
    )


def _as_config(config: Any) -> CampaignConfig:
    """A validated config from a path, a mapping or a config."""
    if isinstance(config, CampaignConfig):
        return config
    if isinstance(config, dict):
        return validate_config(config)
    return load_config(config)


def _backend_choice(
    cfg: CampaignConfig, backend: str | None, scheduler: str | None
) -> tuple[str, str | None]:
    """(backend type, scheduler address or None) from the arguments and the config."""
    kind = backend if backend is not None else ("dask" if scheduler else cfg.backend.type)
    if kind not in BACKENDS:
        raise ConfigError(f"backend: must be one of {BACKENDS} (got {kind!r})")
    if scheduler is not None:
        if kind != "dask":
            raise ConfigError("scheduler: only with backend 'dask'")
        if not re.match(SCHEDULER_PATTERN, scheduler):
            raise ConfigError(
                f"scheduler: must be a scheduler address such as tcp://host:8786 "
                f"(got {scheduler!r})"
            )
        return kind, scheduler
    return kind, cfg.backend.scheduler if kind == "dask" else None


@contextlib.contextmanager
def _backend(kind: str, address: str | None, jobs: int) -> Iterator[Backend]:
    """The backend that runs the jobs (a Dask client is connected here and closed after)."""
    if kind == "local":
        yield LocalBackend(jobs)
        return
    from campaign.dask_backend import dask_backend

    with dask_backend(address, n_workers=jobs) as runner:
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


def _check_counts(jobs: int, seeds: int | None) -> None:
    """Worker and seed counts must be >= 1."""
    if not isinstance(jobs, int) or jobs < 1:
        raise ConfigError(f"jobs: must be >= 1 (got {jobs!r})")
    if seeds is not None and (not isinstance(seeds, int) or seeds < 1):
        raise ConfigError(f"seeds: must be >= 1 (got {seeds!r})")


def _previous_target(st: Store, h: str) -> int:
    """Target seeds recorded by earlier launches of the same config (0 if none)."""
    if not st.exists():
        return 0
    meta = st.meta()
    return int(meta.get("seeds", 0)) if meta.get("config_hash") == h else 0


def _meta(cfg: CampaignConfig, h: str, target: int) -> dict[str, Any]:
    """Contents of ``campaign.json``: the config, its hash and the planned jobs."""
    now = datetime.now(timezone.utc).isoformat(timespec="seconds")
    canonical = canonical_config(cfg)
    canonical["store"] = None
    return {
        "name": cfg.name,
        "config_hash": h,
        "seeds": target,
        "config": canonical,
        "code_version": code_version(),
        "created": now,
        "updated": now,
        "planned": [_planned_row(j) for j in expand_jobs(cfg, seeds=target)],
    }


def _planned_row(job: Job) -> dict[str, Any]:
    """Id, scenario keys and seed of a planned job."""
    return {"job_id": job.job_id, **job.scenario(), "seed": job.seed}


def _row_keys(job: Job) -> dict[str, Any]:
    """Key-column values of a job's stored rows."""
    return {
        "path": job.path,
        "speed": float(job.speed),
        "seed": int(job.seed),
        "road_class": job.road_class,
        "damping_ratio": job.damping_ratio,
    }


def _frames(result: JobResult) -> dict[str, Any]:
    """The two value tables of a done job."""
    return {"envelopes": result.envelopes.nodes_frame(), "planes": result.envelopes.planes_frame()}


def _record(result: JobResult, h: str, version: str) -> dict[str, Any]:
    """Job-table record of a result."""
    job = result.job
    return {
        "job_id": job.job_id,
        "kind": job.kind,
        "path": job.path,
        "path_offset": float(job.path_offset),
        **_row_keys(job),
        "root_seed": job.root_seed,
        "bridge_type": job.bridge_type,
        "status": result.status,
        "reason": result.reason,
        "started": result.started,
        "finished": result.finished,
        **result.timings,
        "worker": result.worker,
        "n_nodes": None if result.envelopes is None else result.envelopes.n_nodes,
        "fault": result.fault,
        "flags": list(result.flags),
        **result.info,
        "code_version": version,
        "config_hash": h,
        "params": job.params(),
    }


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """Package version, plus the git commit of its source tree when there is one."""
    source = Path(campaign.__file__).resolve().parent
    try:
        out = subprocess.run(
            ["git", "-C", str(source), "rev-parse", "--short", "HEAD"],
            capture_output=True, text=True, timeout=5, check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return campaign.__version__
    commit = out.stdout.strip()
    if out.returncode != 0 or not commit:
        return campaign.__version__
    return f"{campaign.__version__}+g{commit}"
