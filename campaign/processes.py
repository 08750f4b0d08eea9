"""Local worker processes shared by the stages that fan work out on this machine: the
statistics' scenarios (:func:`campaign.analysis.tables.process_mapper`) and the report's figures
(:func:`campaign.report.render.render_all`)."""

from __future__ import annotations

import importlib
import threading
from collections.abc import Callable, Iterable, Iterator, Sequence
from functools import partial

from joblib import Parallel, delayed, parallel_config

WORKER_IDLE_S = 60.0
"""A local worker process with no task left exits after this idle time (s). The report draws
its figures within it of the statistics, so the same processes draw them: a second start and
import of the worker code took about 4 s on two cores. A statistics worker gives its
scenario's heap back after each scenario (:func:`campaign.analysis.memory.give_back`)."""

_starting: list[threading.Thread] = []
"""The background start of the workers (:func:`start_processes`), until a call waits for it."""


def _run(jobs: int, fn: Callable, items: Iterable) -> Iterator:
    """``fn`` on every item in ``jobs`` loky processes (the one configuration of this module,
    so that every call reuses the same processes)."""
    with parallel_config(backend="loky", idle_worker_timeout=WORKER_IDLE_S):
        yield from Parallel(n_jobs=jobs, return_as="generator")(delayed(fn)(x) for x in items)


def _import_all(modules: Sequence[str], _: int) -> None:
    """Import ``modules`` (in a worker)."""
    for name in modules:
        importlib.import_module(name)


def _start(jobs: int, modules: tuple[str, ...]) -> None:
    """Start the workers and import ``modules`` in them (one task per worker). A failure here
    is left to the call that needs the workers: it starts them again and reports it."""
    try:
        for _ in _run(jobs, partial(_import_all, modules), range(jobs)):
            pass
    except Exception:  # noqa: BLE001 - see the docstring
        return


def start_processes(jobs: int, modules: Sequence[str]) -> None:
    """Start ``jobs`` worker processes in the background, each importing ``modules``, while
    this process goes on (e.g. with its own imports and the store's health check); the next
    :func:`in_processes` call waits for the start and then uses those processes.

    On two cores a worker's imports for the statistics and the figures took about 2.5 s; started
    this way they overlap the report's first seconds, when this process alone is busy.
    Nothing happens for ``jobs`` <= 1 or while a start is under way.
    """
    if jobs <= 1 or _starting:
        return
    thread = threading.Thread(target=_start, args=(jobs, tuple(modules)), daemon=True,
                              name="campaign-start-processes")
    thread.start()
    _starting.append(thread)


def wait_started() -> None:
    """Wait for a background start of the workers (:func:`start_processes`), if one is under
    way."""
    while _starting:
        _starting.pop().join()


def in_processes(jobs: int, fn: Callable, items: Iterable) -> Iterator:
    """``fn`` on every item in ``jobs`` local processes (joblib); results in the items' order.

    The statistics and the report's figures both run here, so they share one set of worker
    processes (joblib reuses its loky processes for calls of the same configuration), started
    ahead by :func:`start_processes` when the caller asked for it."""
    wait_started()
    yield from _run(jobs, fn, items)


def stop_processes() -> None:
    """Stop the idle worker processes now (a command that is done with them).

    Left to the interpreter's exit, loky lets each worker wind down, about 1.3 s after a report
    on two cores; killing idle workers took 0.07 s. A call still running in them is not idle:
    call this only when every result has been taken.
    """
    wait_started()
    from joblib.externals.loky import reusable_executor  # the executor joblib's calls reuse

    executor = reusable_executor._executor  # noqa: SLF001 - loky keeps no other handle to it
    if executor is not None:
        executor.shutdown(wait=True, kill_workers=True)
