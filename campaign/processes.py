"""Local worker processes shared by the stages that fan work out on this machine: the
statistics' scenarios (:func:`campaign.analysis.tables.process_mapper`) and the report's figures
(:func:`campaign.report.render.render_all`)."""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable, Iterator

from joblib import Parallel, delayed, parallel_config
from threadpoolctl import ThreadpoolController

WORKER_IDLE_S = 60.0
"""A local worker process with no task left exits after this idle time (s). The report draws
its figures within it of the statistics, so the same processes draw them: a second start and
import of the worker code took about 4 s on two cores. A statistics worker gives its
scenario's heap back after each scenario (:func:`campaign.analysis.memory.give_back`)."""


def in_processes(jobs: int, fn: Callable, items: Iterable) -> Iterator:
    """``fn`` on every item in ``jobs`` local processes (joblib); results in the items' order.

    The statistics and the report's figures both run here, so they share one set of worker
    processes (joblib reuses its loky processes for calls of the same configuration).

    The workers are started by the first call, not ahead of it: loky measures each worker's
    memory after its first task and restarts a worker whose memory later grows by 300 MB
    more (a "leak"), so a first task lighter than a scenario (an early start that only
    imports) made it restart the workers after 1,100-seed scenarios."""
    with parallel_config(backend="loky", idle_worker_timeout=WORKER_IDLE_S):
        yield from Parallel(n_jobs=jobs, return_as="generator")(delayed(fn)(x) for x in items)


def stop_processes() -> None:
    """Stop the idle worker processes now (a command that is done with them).

    Left to the interpreter's exit, loky lets each worker wind down, about 1.3 s after a report
    on two cores; killing idle workers took 0.07 s. A call still running in them is not idle:
    call this only when every result has been taken.
    """
    from joblib.externals.loky import reusable_executor  # the executor joblib's calls reuse

    executor = reusable_executor._executor  # noqa: SLF001 - loky keeps no other handle to it
    if executor is not None:
        executor.shutdown(wait=True, kill_workers=True)


@functools.cache
def blas_controller() -> ThreadpoolController:
    """This process's BLAS and OpenMP libraries, found once: finding them takes about 9 ms,
    which ``threadpool_limits`` spent on every job. The libraries the engine calls (numpy's
    and scipy's) are loaded before the search."""
    import scipy.linalg  # noqa: F401
    import scipy.sparse.linalg  # noqa: F401

    return ThreadpoolController()
