"""Where batch jobs run.  An executor maps a function over jobs and yields ``(job, result)`` as
each finishes, in any order; the runner only needs that, so a cluster backend (e.g. Ray
tasks with ``ray.wait``) is one more small class with the same method.
"""
from __future__ import annotations

import multiprocessing as mp
import os
import pickle
import signal
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Protocol


class Executor(Protocol):
    def imap_unordered(self, fn: Callable[[Any], Any], jobs: Iterable[Any]) -> Iterator[tuple[Any, Any]]: ...


class SerialExecutor:
    """Runs every job in this process, one after the other (debugging, tests)."""

    def imap_unordered(self, fn, jobs):
        for job in jobs:
            try:
                result = fn(job)
            except Exception as exc:  # same contract as the pool: the exception is the result
                result = exc
            yield job, result


def _die_with_parent(parent: int) -> None:
    """Worker initializer: on Linux, have the kernel kill this worker when the runner dies, so
    a killed run leaves no orphaned drives behind (elsewhere this does nothing)."""
    import os
    import signal

    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return
    if os.getppid() != parent:  # the runner died before the signal was armed
        os._exit(1)


class LocalPoolExecutor:
    """``workers`` spawned processes, each running one SUMO at a time.

    If a worker dies (killed, out of memory, a SUMO crash) the pool is rebuilt and the jobs
    that had not finished are resubmitted, up to ``retries`` times each; a job that keeps
    killing its worker is yielded with a :class:`WorkerDied` result, and a job that raises is
    yielded with its exception as the result.
    """

    def __init__(self, workers: int = 1, retries: int = 2):
        self.workers = workers
        self.retries = retries

    def imap_unordered(self, fn, jobs):
        pending = list(jobs)
        tries = {id(j): 0 for j in pending}
        ctx = mp.get_context("spawn")
        while pending:
            # Workers are born ignoring Ctrl-C (an ignored signal stays ignored across exec, and
            # Python then installs no handler): the runner stops them itself, so an interrupt
            # prints one line, not a traceback per worker starting up.  The runner also blocks it
            # meanwhile, so that a Ctrl-C coming while the workers spawn is held back (a blocked
            # signal is never discarded as ignored) and arrives, once its handler is back and the
            # mask restored, inside the ``try`` below that stops the pool.
            blocked = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
            handler = signal.signal(signal.SIGINT, signal.SIG_IGN)
            try:
                pool = ProcessPoolExecutor(self.workers, mp_context=ctx, initializer=_die_with_parent,
                                           initargs=(os.getpid(),))
                futures = {pool.submit(_call, fn, j): j for j in pending}
            except BaseException:
                signal.signal(signal.SIGINT, handler)
                signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
                raise
            signal.signal(signal.SIGINT, handler)
            with pool:
                broken = False
                running: set = set()
                try:
                    signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
                    while futures and not broken:
                        running = {f for f in futures if f.running()} or running
                        done, _ = wait(futures, return_when=FIRST_COMPLETED)
                        for fut in done:
                            job = futures.pop(fut)
                            try:
                                result = fut.result()
                            except BrokenProcessPool:
                                broken = True
                                futures[fut] = job
                                continue
                            except Exception as exc:  # a failing drive must not stop the others
                                result = exc
                            pending.remove(job)
                            yield job, result
                except BaseException:  # Ctrl-C, or the caller closing us: do not wait for drives
                    _stop(pool)
                    raise
                if broken:
                    # Blame the jobs that were running when the worker died.
                    for fut in (running & futures.keys()) or futures.keys():
                        tries[id(futures[fut])] += 1
                    for job in [j for j in pending if tries[id(j)] > self.retries]:
                        pending.remove(job)
                        yield job, WorkerDied(f"worker died {tries[id(job)]} times on this job")


class JobFailed(Exception):
    """A job's exception that could not cross back from its worker (libsumo's, say), as text."""


def _call(fn: Callable[[Any], Any], job: Any) -> Any:
    """Run ``fn(job)`` in a worker; an exception that does not pickle comes back as
    :class:`JobFailed` with its type and message, so the reason of a failure is never lost."""
    try:
        return fn(job)
    except Exception as exc:
        try:
            pickle.dumps(exc)
        except Exception:
            raise JobFailed(f"{type(exc).__name__}: {exc}") from None
        raise


def _stop(pool: ProcessPoolExecutor) -> None:
    """Kill a pool's workers now: leaving the pool would wait for their drives to finish.
    (The pool keeps its processes in a private mapping; there is no public way to kill them.)"""
    for proc in list(getattr(pool, "_processes", {}).values()):
        proc.kill()
    pool.shutdown(wait=False, cancel_futures=True)


class WorkerDied(Exception):
    """Result of a job whose worker process died every time it was tried."""
