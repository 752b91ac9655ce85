"""Executors: each shard an independent task with retries; failures reported with their log."""

import functools
import os
import sys
from pathlib import Path

import pytest

from generator.pipeline.executors import THREAD_ENV, TaskFailed, run_tasks


def flaky_square(task: int, folder: str, fail_times: int) -> int:
    """Fails `fail_times` times per task (counted in files), then returns task**2."""
    marker = Path(folder) / f"attempts-{task}"
    n = int(marker.read_text()) if marker.exists() else 0
    marker.write_text(str(n + 1))
    if n < fail_times:
        raise RuntimeError(f"injected failure {n} of task {task}")
    return task * task


def always_fails(task: int) -> int:
    raise ValueError(f"task {task} is broken")


@pytest.mark.parametrize("executor", ["local", "ray", "slurm"])
def test_tasks_retry_and_finish(tmp_path, executor):
    if executor == "ray":
        ray = pytest.importorskip("ray")
        # the test module is not importable by Ray's workers: ship its functions by value
        ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    if executor == "slurm":
        pytest.importorskip("submitit")
        pytest.importorskip("cloudpickle").register_pickle_by_value(sys.modules[__name__])
    fn = functools.partial(flaky_square, folder=str(tmp_path), fail_times=1)
    seen = []
    results = run_tasks(
        fn,
        range(4),
        executor=executor,
        workers=2,
        retries=1,
        on_done=lambda t, r: seen.append(t),
        slurm_folder=tmp_path / "submitit",
        slurm_cluster="local",
    )
    assert results == {0: 0, 1: 1, 2: 4, 3: 9}
    assert sorted(seen) == [0, 1, 2, 3]
    assert all((tmp_path / f"attempts-{t}").read_text() == "2" for t in range(4))


def thread_settings(task: int) -> dict:
    return {k: os.environ.get(k) for k in THREAD_ENV}


def test_local_workers_hold_their_thread_pools_to_their_share(monkeypatch):
    """N workers whose libraries each start a pool of every CPU would oversubscribe the machine
    N times: each worker's pools get its share, unless the user set their size."""
    from generator.pipeline import executors

    monkeypatch.setattr(executors, "usable_cpus", lambda: 8)  # the parent decides the shares
    for name in executors.THREAD_ENV:
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("OMP_NUM_THREADS", "3")
    got = run_tasks(thread_settings, [0, 1], workers=4)
    want = dict.fromkeys(executors.THREAD_ENV, "2") | {"OMP_NUM_THREADS": "3"}
    assert got == {0: want, 1: want}
    assert "NUMBA_NUM_THREADS" not in os.environ  # this process is left as it was
    assert executors.threads_per_worker(16) == 1


def assigned_cpus(task: int) -> float:
    import ray

    return ray.get_runtime_context().get_assigned_resources().get("CPU", 0.0)


def test_ray_tasks_reserve_the_cpus_they_render_with():
    """A Ray node runs as many tasks as it has CPUs for: each reserves its render threads'."""
    ray = pytest.importorskip("ray")
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    assert run_tasks(assigned_cpus, [0, 1], executor="ray", workers=2, cpus_per_task=2) == {0: 2.0, 1: 2.0}
    with pytest.raises(ValueError, match="cpus_per_task"):
        run_tasks(assigned_cpus, [0], executor="ray", cpus_per_task=0)


def test_failure_is_reported_with_its_log(tmp_path):
    with pytest.raises(TaskFailed) as info:
        run_tasks(always_fails, [3], workers=1, retries=1, log_for=lambda t: f"/logs/shard-{t}.log")
    message = str(info.value)
    assert "task 3" in message and "is broken" in message and "/logs/shard-3.log" in message


def test_bad_executor_name():
    with pytest.raises(ValueError, match="executor"):
        run_tasks(always_fails, [0], executor="kubernetes")
