"""What a launch writes for each job: its row keys, its value tables and its job-table record,
and the ``campaign.json`` description of a plan.

A job's record carries its grid cell (``scenario``: every swept key), its ``draws`` (the random
values), its parameters with the draws applied (``params``) and which static it is compared
with (``static_id``: the job id of its path's static job, or its own id when it computes its own
static, ``own_static``). The value tables of such a job include its own static envelopes.
"""

from __future__ import annotations

import dataclasses
import functools
from datetime import datetime, timezone
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from campaign.columns import (
    FIXED_SWEEPS,
    OWN_STATIC,
    SWEPT,
    SWEPT_TYPES,
    TABLES,
    TOTAL,
    own_static_part,
)
from campaign.run.execute import JobResult
from campaign.run.job import Job
from campaign.run.plan import Plan
from campaign.store.writing import encode_parts
from campaign.version import code_version

if TYPE_CHECKING:
    import pyarrow as pa


def store_meta(plan: Plan, target: int) -> dict[str, Any]:
    """Contents of ``campaign.json``: the config, its hash and the jobs of ``target`` seeds."""
    now = datetime.now(timezone.utc).isoformat(timespec="seconds")
    return {
        "name": plan.name,
        "config_hash": plan.config_hash,
        "seeds": target,
        "config": plan.canonical,
        "code_version": code_version(),
        "created": now,
        "updated": now,
        "planned": [planned_row(j) for j in plan.jobs_for(target)],
        **({SWEPT: swept} if (swept := swept_types(plan.config.sweep_values())) else {}),
    }


def swept_types(sweeps: dict[str, tuple[Any, ...]]) -> dict[str, str]:
    """The swept columns of a campaign: every swept dotted key without a fixed column
    (``FIXED_SWEEPS``) -> 'float64' when all its values are numbers, else 'string'."""
    def numeric(v: Any) -> bool:
        return isinstance(v, (int, float)) and not isinstance(v, bool)

    return {k: SWEPT_TYPES[0] if all(numeric(v) for v in values) else SWEPT_TYPES[1]
            for k, values in sweeps.items() if k not in FIXED_SWEEPS}


def planned_row(job: Job) -> dict[str, Any]:
    """Id, scenario keys and seed of a planned job."""
    return {"job_id": job.job_id, **job.scenario(), "seed": job.seed}


def row_keys(job: Job) -> dict[str, Any]:
    """Key-column values of a job's stored rows: the fixed keys, then the value of every key
    the job sweeps (a static job sweeps its bridge, vehicle and solver keys only; the store
    writes the others null)."""
    return {**fixed_keys(job), **{k: v for k, v in job.sweeps if k not in FIXED_SWEEPS}}


def fixed_keys(job: Job) -> dict[str, Any]:
    """The fixed key columns of a job (those every store has; its record carries them)."""
    return {
        "path": job.path,
        "speed": float(job.speed),
        "seed": int(job.seed),
        "road_class": job.road_class,
        "damping_ratio": job.damping_ratio,
    }


OWN_STATIC_FRAMES = {t: own_static_part(t) for t in TABLES}
"""Table -> name of the frame holding a job's own static values of that table."""


def value_frames(result: JobResult, lean: bool = False) -> dict[str, pd.DataFrame]:
    """The value tables of a done job: 'envelopes' and 'planes' (the job's own analysis) and,
    for a job with its own static, 'static_envelopes' and 'static_planes' (the static
    analysis of the same vehicle on the same bridge and path; same columns). ``lean``: a
    crossing's 'planes' holds the rows of :mod:`campaign.store.lean` only."""
    return {part: pd.DataFrame(cols) for part, cols in value_tables(result, lean).items()}


def value_tables(result: JobResult, lean: bool = False) -> dict[str, dict[str, np.ndarray]]:
    """The tables of :func:`value_frames` as columns (name -> array), without pandas."""
    if lean and result.job.kind == TOTAL:
        from campaign.run.lean_rows import lean_planes_columns, reference_static

        ref = reference_static(result)
        planes = lean_planes_columns(result.envelopes, ref.static, ref.picks)
    else:
        planes = result.envelopes.planes_columns()
    tables = {"envelopes": result.envelopes.nodes_columns(), "planes": planes}
    if result.static_envelopes is not None:
        tables[OWN_STATIC_FRAMES["envelopes"]] = result.static_envelopes.nodes_columns()
        tables[OWN_STATIC_FRAMES["planes"]] = result.static_envelopes.planes_columns()
    return tables


def encode_files(result: JobResult, schemas: dict[str, pa.Schema], lean: bool = False
                 ) -> JobResult:
    """A done ``result`` with its data files Parquet-encoded (``JobResult.encoded``), for the
    store of ``schemas`` (table -> :meth:`campaign.store.Store.schema`; ``lean``: a lean
    store's, :func:`value_frames`). A launch runs it where
    the job ran, so that its one writing process only stages bytes (encoding is most of the
    writing)."""
    job = result.job
    head = {"job_id": job.job_id, "kind": job.kind, OWN_STATIC: job.own_static}
    parts = encode_parts(head, row_keys(job), value_tables(result, lean), schemas)
    # the values travel as the encoded files only: a result waiting to be written holds kB
    own = None if result.static_envelopes is None else result.static_envelopes.nodes_only()
    return dataclasses.replace(result, encoded=parts, lean_reference=None,
                               envelopes=result.envelopes.nodes_only(), static_envelopes=own)


def static_id(job: Job) -> str:
    """Job id of the static analysis a job is compared with (its own when ``own_static``)."""
    reference = job.static_job()
    return job.job_id if reference is None else _job_id(reference)


@functools.lru_cache(maxsize=256)
def _job_id(job: Job) -> str:
    """The id of a job, by its value (a crossing's static job is made anew for every record:
    its identity hash took about 1.5 ms)."""
    return job.job_id


def job_record(result: JobResult, config_hash: str) -> dict[str, Any]:
    """Job-table record of a result."""
    job = result.job
    return {
        "job_id": job.job_id,
        "kind": job.kind,
        "path": job.path,
        "path_offset": float(job.path_offset),
        **fixed_keys(job),
        "root_seed": job.root_seed,
        "bridge_type": job.bridge_type,
        "vehicle_type": job.resolved().vehicle_type,
        "scenario": job.scenario(),
        "draws": job.draws(),
        "own_static": job.own_static,
        "static_id": static_id(job),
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
        "code_version": code_version(),
        "config_hash": config_hash,
        "params": job.params(),
    }
