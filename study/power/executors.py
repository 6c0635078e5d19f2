"""Where the tasks of a power sweep run: in this process, a local process pool, or Dask.

Every executor takes picklable ``(key, function, argument)`` tasks and yields ``(key, result)``
as tasks finish, in any order; the sweep writes each result the moment it arrives, so what
finished is kept whatever happens later. A task lost with its worker (a killed process, a
Dask worker that died) is resubmitted, up to ``attempts`` times in all. Results never depend on
the executor: every task carries its own seeds.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from multiprocessing import get_all_start_methods, get_context
from typing import Any

__all__ = [
    "EXECUTORS",
    "DaskExecutor",
    "ExecutorError",
    "LocalExecutor",
    "Task",
    "make_executor",
]

#: the accepted values of --executor
EXECUTORS = ("local", "dask")
Task = tuple[str, Callable[[Any], Any], Any]

DASK_MISSING = (
    "the dask executor needs Dask distributed, which is not installed; install the extra with "
    "`pip install surfstudy[dask]` (or `pip install 'dask[distributed]'`), or use --executor local"
)


class ExecutorError(RuntimeError):
    """A task failed on every attempt, or the executor cannot start."""


class LocalExecutor:
    """``workers`` processes of this machine (``concurrent.futures``); 1 = this process.

    Workers are forked where the platform allows (they inherit the imported modules; spawning
    one costs a full import of the project, seconds), else spawned; ``start_method`` overrides.
    A worker process that dies breaks the whole pool (`BrokenProcessPool`): the pool is then
    rebuilt and every unfinished task resubmitted.
    """

    name = "local"

    def __init__(
        self, workers: int = 1, *, attempts: int = 3, start_method: str | None = None
    ) -> None:
        if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
            raise ValueError(f"workers must be an integer >= 1; got {workers!r}")
        methods = get_all_start_methods()
        if start_method is None:
            start_method = "fork" if "fork" in methods else "spawn"
        if start_method not in methods:
            raise ValueError(
                f"start_method {start_method!r} is not available here; accepted: {methods}"
            )
        self.start_method = start_method
        self.workers = workers
        self.attempts = attempts
        self.pool: ProcessPoolExecutor | None = None
        self.restarts = 0
        """How often a broken pool was rebuilt (a worker process died)."""

    def run(self, tasks: Sequence[Task]) -> Iterator[tuple[str, Any]]:
        if self.workers == 1:
            for key, fn, arg in tasks:
                yield key, fn(arg)
            return
        todo = {key: (fn, arg) for key, fn, arg in tasks}
        tries = dict.fromkeys(todo, 0)
        while todo:
            self.pool = ProcessPoolExecutor(
                max_workers=min(self.workers, len(todo)), mp_context=get_context(self.start_method)
            )
            broken = False
            try:
                futures: dict[Future[Any], str] = {}
                for key, (fn, arg) in todo.items():
                    tries[key] += 1
                    futures[self.pool.submit(fn, arg)] = key
                pending = set(futures)
                while pending:
                    done, pending = wait(pending, return_when=FIRST_COMPLETED)
                    for fut in done:
                        key = futures[fut]
                        try:
                            result = fut.result()
                        except BrokenProcessPool:
                            broken = True
                            continue
                        todo.pop(key)
                        yield key, result
                    if broken:
                        break
            finally:
                self.pool.shutdown(wait=not broken, cancel_futures=True)
                self.pool = None
            if broken:
                self.restarts += 1
                lost = [k for k in todo if tries[k] >= self.attempts]
                if lost:
                    raise ExecutorError(
                        f"a worker process died {self.attempts} times while running {lost[0]}; "
                        "the finished tasks are kept, run the command again to resume"
                    )

    def worker_pids(self) -> list[int]:
        """Process ids of the live pool (for tests that kill one)."""
        pool = self.pool
        procs = getattr(pool, "_processes", None) or {}
        return [int(p) for p in procs]

    def close(self) -> None:
        pass


class DaskExecutor:
    """A Dask distributed cluster: the scheduler at ``scheduler`` (``tcp://HOST:PORT``), or a
    `LocalCluster` of ``workers`` single-threaded worker processes when none is given.

    The workers must import this project (same environment) and, for the profile stage, see
    the output directory (a shared filesystem); the replicate tasks need neither: they get
    everything with the task and return their verdicts to this process, which writes them.
    A task whose worker died is rescheduled by Dask itself; one that still fails (Dask's
    ``KilledWorker``) is resubmitted here.
    """

    name = "dask"

    def __init__(
        self, scheduler: str | None = None, workers: int = 2, *, attempts: int = 3
    ) -> None:
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            raise ExecutorError(DASK_MISSING) from None
        self.attempts = attempts
        self.resubmitted = 0
        """Tasks resubmitted here after Dask gave up on them (``KilledWorker``)."""
        self.cluster: Any = None
        if scheduler:
            try:
                self.client = Client(scheduler, timeout="20s")
            except (OSError, TimeoutError) as exc:
                raise ExecutorError(
                    f"cannot reach the Dask scheduler at {scheduler!r} ({exc}); start one "
                    "(`dask scheduler`) or omit --scheduler for a local cluster"
                ) from None
        else:
            self.cluster = LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                env={"PYTHONPATH": os.environ.get("PYTHONPATH", "")},
            )
            self.client = Client(self.cluster)

    def run(self, tasks: Sequence[Task]) -> Iterator[tuple[str, Any]]:
        from dask.distributed import as_completed

        spec = {key: (fn, arg) for key, fn, arg in tasks}
        tries = dict.fromkeys(spec, 1)
        futures = {
            self.client.submit(fn, arg, key=f"surfstudy-{key}", pure=False): key
            for key, (fn, arg) in spec.items()
        }
        queue = as_completed(list(futures))
        for fut in queue:
            key = futures.pop(fut)
            try:
                result = fut.result()
            except Exception as exc:
                if type(exc).__name__ != "KilledWorker" or tries[key] >= self.attempts:
                    raise ExecutorError(f"task {key} failed: {type(exc).__name__}: {exc}") from exc
                tries[key] += 1
                self.resubmitted += 1
                fn, arg = spec[key]
                again = self.client.submit(fn, arg, key=f"surfstudy-{key}-{tries[key]}", pure=False)
                futures[again] = key
                queue.add(again)
                continue
            yield key, result

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def make_executor(
    kind: str | LocalExecutor | DaskExecutor, *, workers: int = 1, scheduler: str | None = None
) -> LocalExecutor | DaskExecutor:
    """The executor ``kind`` (one of `EXECUTORS`), or ``kind`` itself when it is one."""
    if isinstance(kind, LocalExecutor | DaskExecutor):
        return kind
    if kind == "local":
        if scheduler:
            raise ValueError("--scheduler is for --executor dask; the local executor has none")
        return LocalExecutor(workers)
    if kind == "dask":
        return DaskExecutor(scheduler, workers)
    raise ValueError(f"unknown executor {kind!r}; accepted: {', '.join(EXECUTORS)}")
