"""Several batch runs at once, one spawned process each: whole configurations side by side.

A campaign shards its runs over Dask workers; the acceptance tests and the steady-wind check
need only a handful of configurations (two or three control laws or observers, each one batch
of a few seeds) and nothing of a cluster, so :func:`run_batches` flies them in a
``ProcessPoolExecutor`` of at most one worker per CPU. Each worker is *spawned* (a fresh
interpreter, nothing inherited from a parent that may hold rclpy/DDS threads) with one BLAS
thread (the loop's arrays are a few elements: BLAS threads only compete for the cores). A job
is :func:`stvtol_campaign.loop.run_batch` of a planned :class:`LoopSetup` (picklable), the same
code as in the calling process, so its traces equal those of running it here.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from dataclasses import dataclass

from stvtol_campaign.loop import BatchTraces, run_batch
from stvtol_campaign.nodeconfig import LoopSetup

#: Environment variables that give a spawned worker's numpy one BLAS thread.
_SINGLE_THREAD = {name: "1" for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS",
                                         "MKL_NUM_THREADS")}


@dataclass(frozen=True)
class BatchJob:
    """One configuration (:func:`stvtol_campaign.planning.setup_for`) flown on ``seeds``;
    ``n_ticks`` (one control period each) cuts the run short (default: the whole run)."""

    setup: LoopSetup
    seeds: tuple[int, ...]
    n_ticks: int | None = None


def run_job(job: BatchJob) -> BatchTraces:
    """Fly one job here (what a worker does)."""
    return run_batch(job.setup, job.seeds, job.n_ticks)


@contextmanager
def _environment(values: dict[str, str]) -> Iterator[None]:
    saved = {name: os.environ.get(name) for name in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def run_batches(jobs: Sequence[BatchJob], workers: int | None = None,
                done: Callable[[BatchJob], None] | None = None) -> list[BatchTraces]:
    """The traces of every job, in the order given; ``workers`` defaults to
    min(len(jobs), CPUs). ``done(job)`` is called as each job finishes (progress). One job, or
    one worker, runs in this process."""
    jobs = list(jobs)
    count = min(len(jobs), workers or os.cpu_count() or 1)
    if count <= 1:
        results = []
        for job in jobs:
            results.append(run_job(job))
            if done is not None:
                done(job)
        return results
    traces: dict[int, BatchTraces] = {}
    context = multiprocessing.get_context("spawn")
    # Workers start at submit time and inherit the environment then.
    with _environment(_SINGLE_THREAD), ProcessPoolExecutor(count, mp_context=context) as pool:
        futures = {pool.submit(run_job, job): index for index, job in enumerate(jobs)}
        for future in as_completed(futures):
            index = futures[future]
            traces[index] = future.result()
            if done is not None:
                done(jobs[index])
    return [traces[i] for i in range(len(jobs))]
