"""Run independent shard tasks on one machine or a cluster, with retries.

A task is `fn(task_index) -> result` where `fn` is a picklable callable (a top-level function or
a `functools.partial` of one) that does all its own I/O: it writes its shard atomically and its
log to a file, so a task that dies leaves nothing half-written and can simply run again.

- `local`: a process pool on this machine (the default); each worker runs one task at a time,
  and a task runs one Blender process at a time; the workers' thread pools share the CPUs out
  (`THREAD_ENV`, `threads_per_worker`).
- `ray`: Ray tasks (`pip install synthhands[cluster]`), each reserving `cpus_per_task` CPUs;
  connects to `RAY_ADDRESS` if set, else starts a local Ray instance on loopback.
- `slurm`: job arrays through submitit (`pip install synthhands[cluster]`), `cpus_per_task` CPUs
  a task; `cluster="local"` runs the same submission path on this machine (submitit's
  LocalExecutor), which the tests use.

Every executor retries a failed task up to `retries` more times and finally raises `TaskFailed`
naming every task that failed, its last error and its log file.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import os
import time
import traceback
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

EXECUTORS = ("local", "ray", "slurm")
THREAD_ENV = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS",
              "OPENCV_FOR_THREADS_NUM")  # fmt: skip
"""The thread pools a local worker's libraries size from the environment when they load (OpenMP,
the BLASes, numba, OpenCV): each is held to the worker's share of the CPUs
(`threads_per_worker`)."""


def usable_cpus() -> int:
    """The CPUs this process may run on (its affinity: `taskset` and cgroup pinning count)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def threads_per_worker(workers: int) -> int:
    """Each of `workers` local workers' share of the CPUs, at least one."""
    return max(1, usable_cpus() // workers)


@dataclass
class Failure:
    task: int
    error: str
    log: str | None


class TaskFailed(RuntimeError):
    """One or more tasks failed after all retries."""

    def __init__(self, failures: list[Failure]):
        self.failures = failures
        lines = [f"{len(failures)} task(s) failed after retries:"]
        for f in failures:
            where = f" (log: {f.log})" if f.log else ""
            lines.append(
                f"  task {f.task}: {f.error.strip().splitlines()[-1] if f.error else 'unknown'}{where}"
            )
        super().__init__("\n".join(lines))


def run_tasks(
    fn: Callable[[int], object],
    tasks: Iterable[int],
    *,
    executor: str = "local",
    workers: int = 1,
    retries: int = 2,
    log_for: Callable[[int], str | None] | None = None,
    on_done: Callable[[int, object], None] | None = None,
    slurm_folder: str | Path | None = None,
    slurm_cluster: str | None = None,
    slurm_parameters: dict | None = None,
    cpus_per_task: int = 1,
) -> dict[int, object]:
    """Run `fn` on every task index, `workers` at a time; returns {task: result}.

    on_done(task, result) is called in this process as each task finishes (progress, manifest).
    cpus_per_task: what a Ray or Slurm task reserves (Ray's `num_cpus`, Slurm's `--cpus-per-task`),
    so that a node runs only as many tasks as it has CPUs for; the local pool shares this
    machine's CPUs out over its workers instead (`threads_per_worker`).
    """
    tasks = list(tasks)
    if executor not in EXECUTORS:
        raise ValueError(f"executor must be one of {', '.join(EXECUTORS)}, got {executor!r}")
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if cpus_per_task < 1:
        raise ValueError(f"cpus_per_task must be >= 1, got {cpus_per_task}")
    if not tasks:
        return {}
    runner = {"local": _run_local, "ray": _run_ray, "slurm": _run_slurm}[executor]
    kwargs = {} if executor == "local" else {"cpus_per_task": cpus_per_task}
    if executor == "slurm":
        kwargs.update(folder=slurm_folder, cluster=slurm_cluster, parameters=slurm_parameters or {})
    results, failures = runner(fn, tasks, workers, retries, on_done or (lambda t, r: None), **kwargs)
    if failures:
        for f in failures:
            f.log = log_for(f.task) if log_for else None
        raise TaskFailed(failures)
    return results


def _format(err: BaseException) -> str:
    return "".join(traceback.format_exception(type(err), err, err.__traceback__))


def _run_local(fn, tasks, workers, retries, on_done):
    # each worker's thread pools get its share of the CPUs, unless the user set them: N workers
    # with pools of every CPU each would oversubscribe the machine N times
    share = str(threads_per_worker(workers))
    unset = [k for k in THREAD_ENV if k not in os.environ]
    os.environ.update(dict.fromkeys(unset, share))  # spawned workers inherit it
    try:
        return _pool(fn, tasks, workers, retries, on_done)
    finally:
        for k in unset:
            os.environ.pop(k, None)


def _pool(fn, tasks, workers, retries, on_done):
    results: dict[int, object] = {}
    failures: list[Failure] = []
    attempts = dict.fromkeys(tasks, 0)
    # spawn: workers start clean (no inherited threads or open files of the parent)
    with cf.ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
        pending = {pool.submit(fn, t): t for t in tasks}
        while pending:
            done, _ = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
            for future in done:
                task = pending.pop(future)
                try:
                    result = future.result()
                except Exception as err:  # noqa: BLE001 - a task's failure is reported, not raised here
                    attempts[task] += 1
                    if attempts[task] <= retries:
                        pending[pool.submit(fn, task)] = task
                    else:
                        failures.append(Failure(task, _format(err), None))
                    continue
                results[task] = result
                on_done(task, result)
    return results, failures


def _run_ray(fn, tasks, workers, retries, on_done, cpus_per_task=1):
    try:
        import ray
    except ImportError as err:
        raise RuntimeError("executor 'ray' needs Ray: pip install 'synthhands[cluster]'") from err
    started = False
    if not ray.is_initialized():
        address = os.environ.get("RAY_ADDRESS")
        if address:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(
                num_cpus=workers * cpus_per_task, include_dashboard=False, log_to_driver=False,
                _node_ip_address="127.0.0.1",
            )  # fmt: skip
        started = True
    try:
        remote = ray.remote(num_cpus=cpus_per_task, max_retries=retries, retry_exceptions=True)(_call)
        refs = {remote.remote(fn, t): t for t in tasks}
        results: dict[int, object] = {}
        failures: list[Failure] = []
        while refs:
            ready, _ = ray.wait(list(refs), num_returns=1)
            ref = ready[0]
            task = refs.pop(ref)
            try:
                result = ray.get(ref)
            except Exception as err:  # noqa: BLE001
                failures.append(Failure(task, _format(err), None))
                continue
            results[task] = result
            on_done(task, result)
        return results, failures
    finally:
        if started:
            ray.shutdown()


def _call(fn, task):
    return fn(task)


def _run_slurm(
    fn, tasks, workers, retries, on_done, folder=None, cluster=None, parameters=None, cpus_per_task=1
):
    try:
        import submitit
    except ImportError as err:
        raise RuntimeError("executor 'slurm' needs submitit: pip install 'synthhands[cluster]'") from err
    folder = Path(folder or "submitit")
    executor = submitit.AutoExecutor(folder=str(folder), cluster=cluster)
    params = {"slurm_array_parallelism": workers, "timeout_min": 24 * 60, "cpus_per_task": cpus_per_task}
    params.update(parameters)
    if executor.cluster != "slurm":
        params = {k: v for k, v in params.items() if not k.startswith("slurm_")}
    executor.update_parameters(**params)
    results: dict[int, object] = {}
    failures: list[Failure] = []
    attempts = dict.fromkeys(tasks, 0)
    todo = list(tasks)
    while todo:
        jobs = executor.map_array(_call, [fn] * len(todo), todo)
        retry = []
        for job, task in zip(jobs, todo):
            try:
                result = job.result()
            except Exception as err:  # noqa: BLE001
                attempts[task] += 1
                if attempts[task] <= retries:
                    retry.append(task)
                else:
                    failures.append(Failure(task, _format(err), str(job.paths.stderr)))
                continue
            results[task] = result
            on_done(task, result)
        todo = retry
        if todo:
            time.sleep(0.1)
    return results, failures
