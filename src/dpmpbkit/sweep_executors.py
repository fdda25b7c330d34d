"""Where a sweep's tasks run: ``local`` (threads here) or ``ray`` (Ray tasks, local or a cluster).

An executor is ``execute(func, calls, on_done, stop)``: ``func(*call)`` for every call, ``on_done(call,
result)`` as each one ends, in the order they end. A result is a dict with ``ok``, ``log`` and
``metrics`` (:func:`dpmpbkit.sweep.run_task`); a task lost to Ray becomes a failed one. When the
caller is interrupted (Ctrl-C, SIGTERM), no call that has not started starts, ``stop()`` ends the
running ones, and the interruption goes on up once they have returned.
"""

from __future__ import annotations

from collections.abc import Callable

EXECUTORS = ("local", "ray")
LOG_TAIL = 3000


def local_executor(jobs: int) -> Callable:
    """``jobs`` calls at a time in threads of this process (each call's work is its own processes)."""

    def execute(func: Callable, calls: list[tuple], on_done: Callable, stop: Callable[[], None] = lambda: None) -> None:
        from concurrent.futures import ThreadPoolExecutor, as_completed

        pool = ThreadPoolExecutor(max_workers=jobs)
        futures = {pool.submit(func, *call): call for call in calls}
        try:
            for future in as_completed(futures):
                on_done(futures[future], future.result())
        except BaseException:  # interrupted: nothing queued starts, the running calls are stopped
            for future in futures:
                future.cancel()
            stop()
            pool.shutdown(wait=True, cancel_futures=True)
            raise
        pool.shutdown(wait=True)
    return execute


def ray_executor(jobs: int, address: str | None) -> Callable:
    """Each call a Ray task of one CPU, on the Ray this process has, or a local one of ``jobs`` CPUs, or
    the cluster at ``address`` (else ``RAY_ADDRESS``: :func:`dpmpbkit.parallel.ray_session`); a call that
    raises or whose worker is lost twice gives a failed result."""

    def execute(func: Callable, calls: list[tuple], on_done: Callable, stop: Callable[[], None] = lambda: None) -> None:
        from .parallel import ray_session

        with ray_session(jobs, address) as ray:
            remote = ray.remote(num_cpus=1, max_retries=1)(func)  # a lost worker: its task tried once more
            pending = {remote.remote(*call): call for call in calls}
            try:
                while pending:
                    done, _ = ray.wait(list(pending), num_returns=1)
                    call = pending.pop(done[0])
                    try:
                        result = ray.get(done[0])
                    except Exception as exc:  # noqa: BLE001 (a lost worker, a crashed task: that task fails)
                        result = {"ok": False, "log": f"{type(exc).__name__}: {exc}"[-LOG_TAIL:], "metrics": {}}
                    on_done(call, result)
            except BaseException:  # interrupted: every task not yet done is cancelled (a running one killed)
                for ref in pending:
                    ray.cancel(ref, force=True)
                raise
    return execute
