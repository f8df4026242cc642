"""Worker threads that run jobs with dependencies; a thread that waits runs pending jobs instead of sleeping.

Python threads only run in parallel while the GIL is released, so a job's real work should be a Numba
``nogil=True`` kernel (or NumPy calls that release the GIL); the scheduler itself is plain Python.
"""

from __future__ import annotations

import math
import os
import threading
from collections import deque
from collections.abc import Callable, Iterable
from contextlib import AbstractContextManager
from typing import Any

from loligo.errors import LoligoError

# Job states; every state from _DONE on is final ("settled").
_PENDING, _READY, _RUNNING, _DONE, _FAILED, _CANCELLED = range(6)

Scope = Callable[[str], AbstractContextManager[Any]]


class JobError(LoligoError, RuntimeError):
    """A job raised (or was cancelled); ``job_name`` names it and ``__cause__`` is the original exception.

    The message is one line: ``job 'animation_player_kernel[3]' failed: ValueError: ...``.
    """

    def __init__(self, job_name: str, what: str) -> None:
        self.job_name = job_name
        super().__init__(f"job {job_name!r} {what}")


class Job:
    """One call ``fn(*args)`` scheduled on a :class:`JobSystem`; made by :meth:`JobSystem.submit`."""

    __slots__ = ("name", "_system", "_fn", "_args", "_state", "_result", "_error", "_root", "_pending", "_dependants")

    def __init__(self, system: JobSystem, name: str, fn: Callable[..., Any], args: tuple) -> None:
        self.name = name
        self._system = system
        self._fn: Callable[..., Any] | None = fn
        self._args: tuple | None = args
        self._state = _PENDING
        self._result: Any = None
        self._error: BaseException | None = None  # what the job raised (state _FAILED)
        self._root: Job | None = None  # the failed ancestor of a cancelled job (None: cancelled by close)
        self._pending = 0  # parents not done yet
        self._dependants: list[Job] = []

    def done(self) -> bool:
        """True once the job has finished, failed or been cancelled."""
        return self._state >= _DONE

    def result(self) -> Any:
        """The job's return value; raises :class:`JobError` if it (or a parent) failed or it was cancelled."""
        if self._state < _DONE:
            raise RuntimeError(f"job {self.name!r} has not finished: wait for it first")
        if self._state != _DONE:
            self._raise_error()
        return self._result

    def _raise_error(self) -> None:
        root = self if self._state == _FAILED else self._root
        if root is None:
            raise JobError(self.name, "cancelled: the job system was closed before it ran")
        exc = root._error
        assert exc is not None
        lines = str(exc).splitlines()
        kind = type(exc).__name__
        raise JobError(root.name, f"failed: {kind}: {lines[0]}" if lines else f"failed: {kind}") from exc

    def __repr__(self) -> str:
        state = ("pending", "ready", "running", "done", "failed", "cancelled")[self._state]
        return f"<Job {self.name!r} {state}>"


class JobSystem:
    """A pool of ``threads - 1`` worker threads plus the thread that calls :meth:`wait`, which helps.

    ``threads=None`` uses one thread per core (``os.cpu_count()``). ``threads=1`` starts no worker: a job runs
    on the caller inside :meth:`submit` (in submission order, deterministic). ``scope``, if given, is called as
    ``scope(job.name)`` and the context manager it returns is entered around each job on the thread that runs
    it (a profiler hook, e.g. ``profiler.scope``); without it nothing extra is done per job.
    Use it as a context manager, or call :meth:`close`.
    """

    def __init__(self, threads: int | None = None, scope: Scope | None = None) -> None:
        threads = (os.cpu_count() or 1) if threads is None else threads
        if threads < 1:
            raise ValueError(f"threads must be at least 1, got {threads}")
        self.threads = threads
        self._scope = scope
        self._cond = threading.Condition(threading.Lock())
        # Jobs whose parents are done. A waiter may claim a job out of order: entries no longer _READY are skipped.
        self._ready: deque[Job] = deque()
        self._waiters = 0  # threads sleeping in wait(): a finished job must wake them
        self._closed = False
        self._local = threading.local()  # .stack: the jobs running on this thread, outermost first
        self._workers = [
            threading.Thread(target=self._work, name=f"loligo-worker-{i}", daemon=True) for i in range(threads - 1)
        ]
        for worker in self._workers:
            worker.start()

    def __enter__(self) -> JobSystem:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def submit(self, fn: Callable[..., Any], *args: Any, name: str | None = None, after: Iterable[Job] = ()) -> Job:
        """Schedule ``fn(*args)`` to run once every job in ``after`` is done; returns its :class:`Job`.

        ``name`` (default ``fn.__name__``) is what errors and the profiler show. If a job in ``after`` fails or
        is cancelled, this one is cancelled and never runs.
        """
        parents = list(after)
        for parent in parents:
            if parent._system is not self:
                raise ValueError(f"job {parent.name!r} belongs to another job system")
        job = Job(self, name or getattr(fn, "__name__", "job"), fn, args)
        with self._cond:
            if self._closed:
                raise RuntimeError("the job system is closed")
            failed = next((parent for parent in parents if parent._state >= _FAILED), None)
            if failed is not None:
                self._cancel(job, failed if failed._state == _FAILED else failed._root)
                return job
            for parent in parents:
                if parent._state != _DONE:
                    parent._dependants.append(job)
                    job._pending += 1
            if job._pending == 0:
                if self.threads == 1:
                    job._state = _RUNNING
                else:
                    self._make_ready(job)
                    self._cond.notify()
        if job._state == _RUNNING:  # inline mode: the caller runs it now
            self._execute(job)
        return job

    def wait(self, jobs: Job | Iterable[Job]) -> Any:
        """Block until the job(s) have settled, running pending jobs meanwhile; return the result(s).

        Given one job, returns its result; given several, the list of their results in order. If any of them
        failed or was cancelled, raises :class:`JobError` for the first one (in the order given), naming the job
        that raised, once all of them have settled (so none is still writing into shared arrays).
        """
        single = isinstance(jobs, Job)
        todo = [jobs] if single else list(jobs)
        for job in todo:
            if job._system is not self:
                raise ValueError(f"job {job.name!r} belongs to another job system")
        self._help_until(todo)
        for job in todo:
            if job._state != _DONE:
                job._raise_error()
        return todo[0]._result if single else [job._result for job in todo]

    def parallel_for(
        self, n: int, fn: Callable[[int, int], Any], grain: int | None = None, name: str = "parallel_for"
    ) -> None:
        """Run ``fn(start, stop)`` over chunks covering ``range(n)`` exactly once, in parallel; return when done.

        Chunks hold ``grain`` indices (the last may hold fewer); by default about four chunks per thread, so a
        thread slowed down by others does not hold up the rest. Chunk ``i`` is named ``f"{name}[{i}]"``. The
        caller runs chunks too. Raises :class:`JobError` if a chunk raised, after every chunk has settled.
        """
        if n <= 0:
            return
        if grain is None:
            grain = math.ceil(n / (4 * self.threads))
        if grain < 1:
            raise ValueError(f"grain must be at least 1, got {grain}")
        chunks = [
            self.submit(fn, start, min(start + grain, n), name=f"{name}[{i}]")
            for i, start in enumerate(range(0, n, grain))
        ]
        self.wait(chunks)

    def close(self) -> None:
        """Cancel every job not started yet, let running ones finish, and stop the workers.

        Waiting on a cancelled job raises :class:`JobError`; :meth:`submit` afterwards raises ``RuntimeError``.
        """
        if getattr(self._local, "stack", None):
            raise RuntimeError("close() called from inside a job, which would wait for itself")
        with self._cond:
            self._closed = True
            while self._ready:
                job = self._ready.popleft()
                if job._state == _READY:
                    self._cancel(job, None)
            self._cond.notify_all()
        for worker in self._workers:
            worker.join()

    # Internals. Methods named _make_ready, _cancel, _take_* and _settle run with self._cond held.

    def _work(self) -> None:
        while True:
            with self._cond:
                job = self._take_ready()
                while job is None:
                    if self._closed:
                        return
                    self._cond.wait()
                    job = self._take_ready()
            self._execute(job)

    def _help_until(self, todo: list[Job]) -> None:
        settled = 0  # todo[:settled] have settled
        scan = 0  # todo[:scan] were looked at for a ready job to prefer
        checked_self_wait = False
        while True:
            with self._cond:
                while True:
                    while settled < len(todo) and todo[settled]._state >= _DONE:
                        settled += 1
                    if settled == len(todo):
                        return
                    # Prefer the jobs we wait for (keeps nested parallel_for shallow), then any ready job: the
                    # waited jobs may need it, and every worker may be waiting too.
                    while scan < len(todo) and todo[scan]._state != _READY:
                        scan += 1
                    if scan < len(todo):
                        job = todo[scan]
                        job._state = _RUNNING
                        break
                    job = self._take_ready()
                    if job is not None:
                        break
                    if not checked_self_wait:
                        self._check_not_waiting_on_self(todo[settled:])
                        checked_self_wait = True
                    self._waiters += 1
                    self._cond.wait()
                    self._waiters -= 1
            self._execute(job)

    def _check_not_waiting_on_self(self, todo: list[Job]) -> None:
        """Raise instead of sleeping forever if a waited job needs a job this thread is running (stack below)."""
        stack = getattr(self._local, "stack", None)
        if not stack:
            return
        waited = {id(job) for job in todo if job._state < _DONE}
        seen: set[int] = set()
        for holder in reversed(stack):
            frontier = [holder]
            while frontier:
                for child in frontier.pop()._dependants:
                    if id(child) in waited:
                        after = "it" if holder is stack[-1] else f"{holder.name!r}, running below it on this thread"
                        raise RuntimeError(f"job {stack[-1].name!r} waits for {child.name!r}, which runs after {after}")
                    if id(child) not in seen:
                        seen.add(id(child))
                        frontier.append(child)

    def _take_ready(self) -> Job | None:
        while self._ready:
            job = self._ready.popleft()
            if job._state == _READY:
                job._state = _RUNNING
                return job
        return None

    def _make_ready(self, job: Job) -> None:
        job._state = _READY
        self._ready.append(job)

    def _execute(self, job: Job) -> None:
        """Run a job this thread has claimed (state _RUNNING), outside the lock, and settle it."""
        stack = getattr(self._local, "stack", None)
        if stack is None:
            stack = self._local.stack = []
        stack.append(job)
        fn, args = job._fn, job._args
        job._fn = job._args = None  # drop references to inputs as soon as possible
        assert fn is not None and args is not None
        try:
            if self._scope is None:
                result = fn(*args)
            else:
                with self._scope(job.name):
                    result = fn(*args)
        except BaseException as exc:
            stack.pop()
            with self._cond:
                self._settle(job, _FAILED, None, exc)
            if not isinstance(exc, Exception):  # KeyboardInterrupt, SystemExit: settle, then let it through
                raise
        else:
            stack.pop()
            with self._cond:
                self._settle(job, _DONE, result, None)

    def _settle(self, job: Job, state: int, result: Any, error: BaseException | None) -> None:
        job._state = state
        job._result = result
        job._error = error
        woken = 0
        for child in job._dependants:
            if child._state != _PENDING:
                continue  # already cancelled through another parent
            if state == _FAILED or self._closed:
                self._cancel(child, job if state == _FAILED else None)
            else:
                child._pending -= 1
                if child._pending == 0:
                    self._make_ready(child)
                    woken += 1
        job._dependants = []
        if self._waiters:
            self._cond.notify_all()
        elif woken:
            self._cond.notify(woken)

    def _cancel(self, job: Job, root: Job | None) -> None:
        """Cancel ``job`` and all its dependants; ``root`` is the failed job that caused it (None: close)."""
        frontier = [job]
        while frontier:
            victim = frontier.pop()
            if victim._state >= _DONE:
                continue
            victim._state = _CANCELLED
            victim._root = root
            victim._fn = victim._args = None
            frontier.extend(victim._dependants)
            victim._dependants = []
