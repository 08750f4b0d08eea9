"""Running one job: the engine it calls, its result, and the category of a failure.

A job that fails is a result too: it carries a reason (one line) and a *fault* category, one of
``FAULTS``: 'diverged' (the integration blew up:
:class:`~campaign.physics.solvers.interaction.SolverError`,
overflow), 'non-finite' (NaN or inf in the envelopes), 'not converged' (the uncoupled iteration
hit ``solver.max_iterations`` in some step: its envelopes are not those of the model, so they
are not kept), 'contact loss' (a tyre force turned negative with ``solver.contact_loss:
error``), 'worker lost' (a distributed worker died) or 'error' (anything else). A done job may
carry *flags*: 'contact loss' when a tyre force turned negative with ``contact_loss: record``
(the envelopes are kept; the model's wheels cannot really pull on the road).

Each worker process builds one engine model per distinct (bridge, solver) and keeps the last
``MAX_MODELS`` (:func:`clear_model_cache` forgets them); a job's vehicle is put on its bridge's
model (:func:`campaign.engine.with_vehicle`), so random vehicle parameters cost no rebuild,
random bridge parameters one per job. A job with a random bridge or vehicle also returns its
own static envelopes (``JobResult.static_envelopes``), the reference of its DAF.
"""

from __future__ import annotations

import dataclasses
import logging
import os
import time
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime, timezone
from typing import Any, NamedTuple

import numpy as np

from campaign import engine as _engine
from campaign.columns import STATIC
from campaign.engine import Envelopes
from campaign.physics.params import SolverParams
from campaign.physics.solvers.interaction import SolverError
from campaign.processes import blas_controller
from campaign.run.job import Job

log = logging.getLogger(__name__)

DIVERGED, NON_FINITE, NOT_CONVERGED, CONTACT_LOSS = (
    "diverged", "non-finite", "not converged", "contact loss"
)
WORKER_LOST, ERROR = "worker lost", "error"
FAULTS = (DIVERGED, NON_FINITE, NOT_CONVERGED, CONTACT_LOSS, WORKER_LOST, ERROR)
"""Categories of failed jobs (see the module docstring)."""
FLAGS = (CONTACT_LOSS,)
"""Flags a done job may carry."""


class Engine(NamedTuple):
    """The engine functions a job calls (see :mod:`campaign.engine`).

    ``with_vehicle(model, vehicle)`` puts another vehicle on a built model; without it
    (None), a model is built per distinct (bridge, vehicle, solver).
    """

    build_model: Callable[..., Any]
    static_envelopes: Callable[..., Envelopes]
    crossing_envelopes: Callable[..., tuple[Envelopes, Any]]
    with_vehicle: Callable[..., Any] | None = None


def current_engine() -> Engine:
    """The functions of :mod:`campaign.engine` as they are now (tests may monkeypatch them)."""
    return Engine(_engine.build_model, _engine.static_envelopes, _engine.crossing_envelopes,
                  _engine.with_vehicle)


@dataclass(frozen=True, eq=False)
class JobResult:
    """Outcome of one job.

    Attributes
    ----------
    job : Job
    status : str
        'done' or 'failed'.
    reason : str
        Why it failed ('' when done).
    fault : str
        Category of the failure, one of ``FAULTS`` ('' when done).
    flags : tuple of str
        Of a done job: facts that qualify its results (``FLAGS``).
    envelopes : Envelopes or None
        None when failed.
    static_envelopes : Envelopes or None
        The job's own static envelopes (same vehicle, same bridge, same path), for a total job
        with a random bridge or vehicle (``Job.own_static``) that is done; else None.
    info : dict
        Crossing facts (contact loss, minimum tyre force (N), iterations, ...); empty for static.
    timings : dict
        build_s (model assembly, 0 when cached), run_s and wall_s (s); static_s (its own
        static analysis, included in run_s) for a job with its own static.
    started, finished : str
        UTC ISO-8601 timestamps.
    worker : int
        Process id of the worker that ran it.
    encoded : dict or None
        Of a done job run by a launch: its data files, Parquet-encoded where it ran (part name
        -> :class:`campaign.store.writing.EncodedPart`), so the writing process only stores
        bytes; None: the writer encodes them.
    lean_reference : campaign.run.lean_rows.Reference or None
        Of a done crossing for a lean store run by a one-process launch: the static it is
        compared with, found in the thread that ran it, so that the writer thread encodes its
        files (:func:`campaign.run.lean_rows.with_reference`); else None.
    """

    job: Job
    status: str
    reason: str
    envelopes: Envelopes | None
    info: dict[str, Any] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    started: str = ""
    finished: str = ""
    worker: int = 0
    fault: str = ""
    flags: tuple[str, ...] = ()
    encoded: dict[str, Any] | None = None
    static_envelopes: Envelopes | None = None
    lean_reference: Any = None


_MODELS: OrderedDict[tuple, Any] = OrderedDict()
MAX_MODELS = 16
"""Bridge models a worker process keeps (least recently used dropped first)."""


def _model(engine: Engine, bridge: Any, vehicle: Any, solver: SolverParams) -> tuple[Any, float]:
    """The engine model of (bridge, vehicle, solver): the bridge built once per process.

    Returns the model and the time spent building it now (s; 0 when cached).
    """
    key = (engine.build_model, bridge, solver)
    if engine.with_vehicle is None:
        key += (vehicle,)
    if key in _MODELS:
        _MODELS.move_to_end(key)
        model = _MODELS[key]
        return (model if engine.with_vehicle is None else engine.with_vehicle(model, vehicle)), 0.0
    t0 = time.perf_counter()
    model = engine.build_model(bridge, vehicle, solver)
    _MODELS[key] = model
    while len(_MODELS) > MAX_MODELS:
        _MODELS.popitem(last=False)
    build_s = time.perf_counter() - t0
    kind = "plate" if hasattr(bridge, "width") else "beam"
    log.info("process %d built a %s model in %.2f s", os.getpid(), kind, build_s)
    return model, build_s


def clear_model_cache() -> None:
    """Forget the models built in this process."""
    _MODELS.clear()


def _now() -> str:
    """UTC time, ISO-8601, to the millisecond."""
    return datetime.now(timezone.utc).isoformat(timespec="milliseconds")


class _Analysis(NamedTuple):
    """What :func:`_analyse` found."""

    envelopes: Envelopes
    static: Envelopes | None
    info: dict[str, Any]
    timings: dict[str, float]


def run_job(job: Job, engine: Engine,
            finish: Callable[[JobResult], JobResult] | None = None) -> JobResult:
    """Run one job; any failure is caught and returned as a 'failed' result with its reason.

    ``finish``, if given, is applied to a done result in this process (a launch encodes the
    job's files there); if it raises, the job fails with its reason.
    """
    return apply_finish(_run_job(job, engine), finish)


def apply_finish(result: JobResult, finish: Callable[[JobResult], JobResult] | None
                 ) -> JobResult:
    """``finish`` applied to a done ``result``; if it raises, the job fails with its reason."""
    if finish is None or result.status != "done":
        return result
    try:
        return finish(result)
    except Exception as exc:
        return dataclasses.replace(result, status="failed", envelopes=None,
                                   static_envelopes=None, lean_reference=None, flags=(),
                                   fault=exception_fault(exc),
                                   reason=one_line(f"{type(exc).__name__}: {exc}"))


def _run_job(job: Job, engine: Engine) -> JobResult:
    """:func:`run_job` without ``finish``."""
    started, t0 = _now(), time.perf_counter()
    found = _Analysis(None, None, {}, {"build_s": 0.0})
    try:
        # One BLAS thread in every mode, so results are bit-identical whatever --jobs is
        # (multi-threaded reductions may round differently); the matrices are small anyway.
        with blas_controller().limit(limits=1):
            found = _analyse(job, engine)
        fault, reason = _failure(found.envelopes, found.static, found.info, job.solver)
    except Exception as exc:  # a job's failure is data, the campaign goes on
        _raise_interrupt(exc)
        fault, reason = exception_fault(exc), one_line(f"{type(exc).__name__}: {exc}")
    wall_s = time.perf_counter() - t0
    build_s = found.timings.get("build_s", 0.0)
    return JobResult(
        job=job,
        status="failed" if reason else "done",
        reason=reason,
        envelopes=None if reason else found.envelopes,
        info=found.info,
        timings={**found.timings, "build_s": build_s, "run_s": wall_s - build_s,
                 "wall_s": wall_s},
        started=started,
        finished=_now(),
        worker=os.getpid(),
        fault=fault,
        flags=() if reason else _flags(found.info),
        static_envelopes=None if reason else found.static,
    )


def _raise_interrupt(exc: BaseException) -> None:
    """Raise the Ctrl-C an exception carries: a compiled (numba) loop that a SIGINT reaches
    returns with the KeyboardInterrupt set, which Python reports as a SystemError caused by
    it (through nested SystemErrors). That is an interrupt of the launch, not a failure of the
    job."""
    seen: set[int] = set()
    cause = exc.__cause__ or exc.__context__
    while cause is not None and id(cause) not in seen:  # down the chain (SystemErrors nest)
        if isinstance(cause, KeyboardInterrupt):
            raise cause from None
        seen.add(id(cause))
        cause = cause.__cause__ or cause.__context__


def _analyse(job: Job, engine: Engine) -> _Analysis:
    """The job's envelopes, own static envelopes (or None), crossing facts and timings (s)."""
    problem = job.draw_problem()
    if problem:
        raise ValueError(problem)
    r = job.resolved()
    vehicle = job.vehicle if not job.random else job.resolved_vehicle()
    model, build_s = _model(engine, r.bridge, vehicle, r.solver)
    timings = {"build_s": build_s}
    if job.kind == STATIC:
        return _Analysis(engine.static_envelopes(model, job.path_offset), None, {}, timings)
    envelopes, crossing = engine.crossing_envelopes(
        model, job.path_offset, job.crossing_speed(), r.road, job.rng()
    )
    static = None
    if job.own_static:
        t0 = time.perf_counter()
        static = engine.static_envelopes(model, job.path_offset)
        timings["static_s"] = time.perf_counter() - t0
    return _Analysis(envelopes, static, _plain(dataclasses.asdict(crossing)), timings)


def _finite(envelopes: Envelopes) -> bool:
    """Every value of the envelopes is finite."""
    arrays = [a for pair in envelopes.extremes.values() for a in pair]
    arrays += [envelopes.mn_max, envelopes.mn_min, envelopes.mnt_max, envelopes.mnt_min]
    return all(np.all(np.isfinite(a)) for a in arrays)


def _failure(
    envelopes: Envelopes, static: Envelopes | None, info: dict[str, Any], solver: SolverParams
) -> tuple[str, str]:
    """(fault, reason) for a finished analysis that counts as failed, or ('', '')."""
    if not _finite(envelopes):
        return NON_FINITE, "non-finite values (NaN or inf) in the envelopes"
    if static is not None and not _finite(static):
        return NON_FINITE, "non-finite values (NaN or inf) in the job's own static envelopes"
    if info.get("converged") is False:
        return NOT_CONVERGED, (
            f"did not converge: the uncoupled iteration reached solver.max_iterations = "
            f"{solver.max_iterations} without meeting solver.tolerance = {solver.tolerance:g} "
            f"(largest iteration count used: {info.get('max_iterations_used')})"
        )
    if info.get("contact_loss") and solver.contact_loss == "error":
        force = info.get("min_tyre_force", float("nan"))
        return CONTACT_LOSS, f"contact loss: minimum tyre force {force:.6g} N"
    return "", ""


def exception_fault(exc: BaseException) -> str:
    """Fault category of an exception raised by a job."""
    if isinstance(exc, (SolverError, FloatingPointError, OverflowError)):
        return DIVERGED
    if isinstance(exc, _engine.ContactLossError):
        return CONTACT_LOSS
    return ERROR


def _flags(info: dict[str, Any]) -> tuple[str, ...]:
    """Flags of a done job from its crossing facts."""
    return (CONTACT_LOSS,) if info.get("contact_loss") else ()


def _plain(info: dict[str, Any]) -> dict[str, Any]:
    """numpy scalars -> Python scalars (JSON-ready)."""
    return {k: v.item() if isinstance(v, np.generic) else v for k, v in info.items()}


def one_line(text: str, limit: int = 500) -> str:
    """``text`` on one line, cut to ``limit`` characters."""
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 3] + "..."
