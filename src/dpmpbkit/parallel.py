"""Independent jobs over several cores: forked processes here, or Ray tasks (here or on a cluster).

:func:`ordered_map` runs ``func(context, job)`` for every job and returns the results in the jobs'
order, whichever worker ran each: the results do not depend on the executor. ``context`` (what
every job reads: models, controllers, a plant) reaches each worker once: inherited through fork
(``processes``), or put once into Ray's object store and fetched once per worker (``ray``).
:func:`ray_session` starts a local Ray, or joins the cluster at ``address`` (or ``RAY_ADDRESS``).
"""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Callable, Iterator

from .config import GENERALISATION_EXECUTORS as EXECUTORS

_FORKED: dict = {}  # the context of a forked pool's workers (set before they fork)
_FETCHED: dict = {}  # per Ray worker: the contexts it fetched, by object id


@contextlib.contextmanager
def ray_session(cpus: int, address: str | None = None) -> Iterator:
    """Ray, started here with ``cpus`` CPUs (no dashboard, workers' logs kept out of this process's
    output) or joined at ``address`` (else ``RAY_ADDRESS`` if set); shut down after only if started here."""
    try:
        import ray
    except ImportError as exc:
        raise RuntimeError("the ray executor needs Ray: pip install 'dpmpbkit[cluster]' (make setup installs it)") \
            from exc
    started = not ray.is_initialized()
    if started:
        address = address or os.environ.get("RAY_ADDRESS")
        quiet = {"include_dashboard": False, "log_to_driver": False, "logging_level": logging.WARNING}
        if address:
            ray.init(address=address, **quiet)
        else:
            ray.init(num_cpus=cpus, **quiet)
    try:
        yield ray
    finally:
        if started:
            ray.shutdown()


def die_with_parent() -> None:
    """In a child process (Linux; a ``preexec_fn``): SIGTERM when its parent dies (a lost Ray
    worker), so that what it runs (a DVC run, and with it a stage) stops too."""
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, 15)  # PR_SET_PDEATHSIG, SIGTERM
    except (OSError, AttributeError):
        pass


def _forked_call(call: tuple[Callable, object]):
    func, job = call
    return func(_FORKED["context"], job)


def _fetched_call(func: Callable, boxed_context: list, job):
    """In a Ray worker: the context fetched from the object store once, then ``func(context, job)``."""
    import ray

    ref = boxed_context[0]  # in a list, so that Ray passes the reference and not the value to every task
    key = ref.hex()
    if key not in _FETCHED:
        _FETCHED.clear()
        _FETCHED[key] = ray.get(ref)
    return func(_FETCHED[key], job)


def ordered_map(func: Callable, context, jobs: list, executor: str, workers: int,
                on_result: Callable[[int], None] = lambda done: None, address: str | None = None) -> list:
    """``[func(context, job) for job in jobs]`` on ``workers`` processes (fork; 1: in this process)
    or Ray tasks of one CPU each; ``on_result(n done)`` as results arrive. ``func`` must be a
    module-level function (it is pickled by reference)."""
    if executor not in EXECUTORS:
        raise ValueError(f"executor {executor!r}: choose one of {', '.join(EXECUTORS)}")
    results: list = []
    if executor == "processes" and workers == 1:
        for job in jobs:
            results.append(func(context, job))
            on_result(len(results))
        return results
    if executor == "processes":
        import multiprocessing

        _FORKED["context"] = context
        try:
            with multiprocessing.get_context("fork").Pool(workers) as pool:
                for row in pool.imap(_forked_call, [(func, job) for job in jobs]):  # in order
                    results.append(row)
                    on_result(len(results))
        finally:
            _FORKED.clear()
        return results
    with ray_session(workers, address) as ray:
        remote = ray.remote(num_cpus=1)(_fetched_call)
        boxed = [ray.put(context)]
        refs = [remote.remote(func, boxed, job) for job in jobs]
        index = {ref: i for i, ref in enumerate(refs)}
        out: list = [None] * len(refs)
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            out[index[done[0]]] = ray.get(done[0])
            on_result(len(refs) - len(pending))
        return out
