"""Configurations side by side in spawned processes give what they give in this process."""

from __future__ import annotations

import dataclasses

import numpy as np

from stvtol_campaign.parallel import BatchJob, run_batches, run_job
from stvtol_campaign.planning import setup_for


def _setup(controller: str, observer: str):
    return setup_for("paper_observers", controller, observer, {})


def test_spawned_jobs_equal_the_same_jobs_run_here_bit_for_bit():
    jobs = [BatchJob(_setup("ssmc", "scfo"), (3, 4), n_ticks=60),
            BatchJob(_setup("pid", "scfo"), (5,), n_ticks=40),
            BatchJob(_setup("ssmc", "leso"), (3,), n_ticks=50)]
    finished = []
    spawned = run_batches(jobs, workers=2, done=finished.append)
    assert sorted(finished, key=jobs.index) == jobs  # every job reported once
    for job, traces in zip(jobs, spawned, strict=True):
        here = run_job(job)
        assert traces.truth.shape == (job.n_ticks, len(job.seeds), 6)
        for field in dataclasses.fields(here):
            a, b = getattr(here, field.name), getattr(traces, field.name)
            if isinstance(a, np.ndarray):
                np.testing.assert_array_equal(a, b, err_msg=field.name)
            else:
                assert a == b, field.name


def test_one_worker_runs_in_this_process_in_order():
    jobs = [BatchJob(_setup("ssmc", "leso"), (1,), n_ticks=20),
            BatchJob(_setup("pid", "scfo"), (2,), n_ticks=20)]
    order = []
    traces = run_batches(jobs, workers=1, done=order.append)
    assert order == jobs and [t.truth.shape[1] for t in traces] == [1, 1]
