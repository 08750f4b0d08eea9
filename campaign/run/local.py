"""Where jobs run: the backend interface, the local (joblib) backend and the run loop.

A *backend* yields results in completion order in the calling process, which alone writes the
store: :class:`LocalBackend` (joblib/loky processes; ``n_jobs == 1`` is a plain loop here) or
:class:`campaign.run.dask.DaskBackend` for a Dask cluster.
"""

from __future__ import annotations

import sys
import warnings
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from typing import Protocol

from joblib import Parallel, delayed
from tqdm.auto import tqdm

from campaign.run.execute import Engine, JobResult, current_engine, run_job
from campaign.run.job import Job

Finish = Callable[[JobResult], JobResult]
"""What a backend applies to a done result where its job ran (:func:`run_job`'s ``finish``)."""


class Backend(Protocol):
    """Runs jobs somewhere and yields their results, in completion order, in this process."""

    def results(self, jobs: list[Job], engine: Engine,
                finish: Finish | None = None) -> Iterator[JobResult]:
        """Results of ``jobs`` (each done one passed through ``finish`` where it ran, see
        :func:`campaign.run.execute.run_job`); closing the iterator early stops the jobs not
        yet run."""
        ...


@dataclass(frozen=True)
class LocalBackend:
    """joblib (loky) worker processes on this machine; ``n_jobs == 1`` is a plain loop here.

    Attributes
    ----------
    n_jobs : int
        Worker processes.
    """

    n_jobs: int = 2

    def results(self, jobs: list[Job], engine: Engine,
                finish: Finish | None = None) -> Iterator[JobResult]:
        """Results of ``jobs`` as they complete."""
        return _results(jobs, engine, self.n_jobs, finish)


def run_jobs(
    jobs: list[Job],
    on_result: Callable[[JobResult], None],
    *,
    n_jobs: int = 2,
    engine: Engine | None = None,
    progress: bool = True,
    backend: Backend | None = None,
    finish: Finish | None = None,
) -> None:
    """Run ``jobs`` and hand each result to ``on_result`` (in this process) as it arrives.

    If ``on_result`` raises (the store cannot be written), the jobs not yet run are stopped
    and the exception propagates.

    Parameters
    ----------
    jobs : list of Job
    on_result : callable
        Called once per job, in completion order (writes the result).
    n_jobs : int
        Worker processes (joblib/loky) of the default backend; 1 runs a plain loop here.
    engine : Engine, optional
        Engine functions; default :func:`current_engine` at call time.
    progress : bool
        Show a progress bar (count, rate, time left) on stderr.
    backend : Backend, optional
        Where to run the jobs; default ``LocalBackend(n_jobs)``.
    finish : callable, optional
        Applied to each done result where its job ran (picklable), e.g. encoding its files.
    """
    engine = current_engine() if engine is None else engine
    backend = LocalBackend(n_jobs) if backend is None else backend
    results = backend.results(jobs, engine, finish)
    try:
        with tqdm(total=len(jobs), unit="job", disable=not progress, dynamic_ncols=True,
              mininterval=0.2 if sys.stderr.isatty() else 10.0) as bar:
            failed = 0
            for result in results:
                on_result(result)
                failed += result.status == "failed"
                if failed:
                    bar.set_postfix(failed=failed, refresh=False)
                bar.update(1)
    finally:
        close = getattr(results, "close", None)
        if close is not None:
            with warnings.catch_warnings():  # joblib warns that it cancelled the rest: we know
                warnings.simplefilter("ignore", UserWarning)
                close()


def _results(jobs: list[Job], engine: Engine, n_jobs: int,
             finish: Finish | None = None) -> Iterator[JobResult]:
    """Results of ``jobs`` as they complete (plain loop when ``n_jobs == 1``)."""
    if n_jobs == 1:
        return (run_job(job, engine, finish) for job in jobs)
    return _windows(jobs, engine, n_jobs, finish)


WINDOW_JOBS = 2048
"""Jobs handed to the worker processes at a time. joblib dispatches a new batch as each one
completes, whether or not this process has taken its results, so results the writing process
has not stored yet wait in memory: a window bounds them (2,048 encoded lean crossings: about
0.1 GB) when the workers outpace the writes (a busy machine). Each window's last batches leave
a worker idle for under a batch's time."""


def _windows(jobs: list[Job], engine: Engine, n_jobs: int, finish: Finish | None
             ) -> Iterator[JobResult]:
    """Results of ``jobs`` as they complete, ``WINDOW_JOBS`` jobs at a time (closing it stops
    the window under way)."""
    for start in range(0, len(jobs), WINDOW_JOBS):
        tasks: Iterable = (delayed(run_job)(job, engine, finish)
                           for job in jobs[start : start + WINDOW_JOBS])
        results = Parallel(n_jobs=n_jobs, return_as="generator_unordered")(tasks)
        try:
            yield from results
        finally:
            results.close()
