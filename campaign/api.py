"""Python API of the campaign layer: ``launch`` a campaign into a store, ``open_store`` to read it.

Data flows config -> jobs -> engine -> store: this module ties them together and is what the
CLI calls.
"""

from __future__ import annotations

import functools
import os
import subprocess
import time
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import campaign
from campaign.config import (
    CampaignConfig,
    ConfigError,
    canonical_config,
    config_hash,
    load_config,
    validate_config,
)
from campaign.jobs import Job, JobResult, expand_jobs, run_jobs
from campaign.store import Store, open_store

__all__ = ["LaunchSummary", "launch", "open_store", "code_version"]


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

    Raises
    ------
    ConfigError, StoreError
        Before anything is written.
    """
    t0 = time.perf_counter()
    cfg = _as_config(config)
    _check_counts(jobs, seeds)
    st = Store(store if store is not None else cfg.store_dir())
    h = config_hash(cfg)
    run_seeds = cfg.seeds if seeds is None else seeds
    target = max(run_seeds, cfg.seeds, _previous_target(st, h))
    st.prepare(_meta(cfg, h, target), new_store=new_store)
    st.clean()
    planned = expand_jobs(cfg, seeds=run_seeds)
    done_before = st.done_ids()
    todo = [j for j in planned if j.job_id not in done_before]
    version = code_version()
    failures: list[tuple[str, str]] = []

    def write(result: JobResult) -> None:
        record = _record(result, h, version)
        if result.status == "done":
            st.write_done(record, _row_keys(result.job), _frames(result))
        else:
            st.write_failed(record)
            failures.append((result.job.job_id, result.reason))

    run_jobs(todo, write, n_jobs=jobs, progress=progress)
    st.tidy()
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
