"""Executors: each shard an independent task with retries; failures reported with their log."""

import functools
import sys
from pathlib import Path

import pytest

from generator.pipeline.executors import TaskFailed, run_tasks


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


def test_failure_is_reported_with_its_log(tmp_path):
    with pytest.raises(TaskFailed) as info:
        run_tasks(always_fails, [3], workers=1, retries=1, log_for=lambda t: f"/logs/shard-{t}.log")
    message = str(info.value)
    assert "task 3" in message and "is broken" in message and "/logs/shard-3.log" in message


def test_bad_executor_name():
    with pytest.raises(ValueError, match="executor"):
        run_tasks(always_fails, [0], executor="kubernetes")
