"""The job system: dependency order, results, fork/join, failures that never hang, close, 1-thread mode, hooks."""

from __future__ import annotations

import contextlib
import os
import threading
import time

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from loligo.errors import LoligoError
from loligo.jobs import JobError, JobSystem
from loligo.profiler import Recorder

DEADLINE_S = 30.0  # far above any test's real duration: reaching it means a hang


def within_deadline(fn, *args):
    """Run ``fn(*args)`` on a fresh thread and fail (instead of hanging the suite) if it does not return in time."""
    outcome: dict = {}

    def target() -> None:
        try:
            outcome["value"] = fn(*args)
        except BaseException as exc:
            outcome["error"] = exc

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(DEADLINE_S)
    assert not thread.is_alive(), f"{fn.__name__} hung for {DEADLINE_S} s"
    if "error" in outcome:
        raise outcome["error"]
    return outcome["value"]


def wait_until(predicate, what: str) -> None:
    """Poll without helping the job system (so that only its workers run jobs)."""
    end = time.monotonic() + DEADLINE_S
    while not predicate():
        assert time.monotonic() < end, f"timed out waiting until {what}"
        time.sleep(0.001)


def new_threads(before: set[threading.Thread]) -> set[str]:
    """Names of the threads alive now that were not in ``before``."""
    return {t.name for t in set(threading.enumerate()) - before}


class EventLog:
    """Thread-safe log of events ("start", i) / ("end", i) in the order they happened."""

    def __init__(self) -> None:
        self.events: list[tuple[str, int]] = []
        self.lock = threading.Lock()

    def job(self, i: int) -> int:
        with self.lock:
            self.events.append(("start", i))
        time.sleep(0)  # let another thread interleave
        with self.lock:
            self.events.append(("end", i))
        return i * i

    def position(self) -> dict[tuple[str, int], int]:
        return {event: k for k, event in enumerate(self.events)}


def check_dag_order(log: EventLog, parents: list[list[int]], ran: set[int]) -> None:
    assert sorted(i for kind, i in log.events if kind == "start") == sorted(ran), "each job runs exactly once"
    pos = log.position()
    for child in ran:
        for parent in parents[child]:
            assert pos[("end", parent)] < pos[("start", child)], f"job {child} started before parent {parent} ended"


@pytest.mark.parametrize("threads", [1, 2, 4])
def test_dag_runs_every_job_once_after_its_parents(threads):
    # A diamond feeding a chain, plus a fan-in of independent jobs.
    parents = [[], [0], [0], [1, 2], [3], [], [], [4, 5, 6]]
    log = EventLog()
    with JobSystem(threads) as js:
        jobs = []
        for i, deps in enumerate(parents):
            jobs.append(js.submit(log.job, i, name=f"node{i}", after=[jobs[p] for p in deps]))
        results = within_deadline(js.wait, jobs)
    assert results == [i * i for i in range(len(parents))]
    check_dag_order(log, parents, set(range(len(parents))))


@st.composite
def random_dags(draw):
    n = draw(st.integers(1, 40))
    parents = [sorted(draw(st.sets(st.integers(0, i - 1), max_size=4))) if i else [] for i in range(n)]
    return parents


def descendants(parents: list[list[int]], root: int) -> set[int]:
    out = {root}
    for i in range(root + 1, len(parents)):
        if out.intersection(parents[i]):
            out.add(i)
    return out


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(parents=random_dags(), threads=st.integers(1, 4), data=st.data())
def test_random_dags_run_in_order_and_a_failure_cancels_exactly_its_descendants(parents, threads, data):
    failing = data.draw(st.none() | st.integers(0, len(parents) - 1), label="failing job")
    log = EventLog()

    def job(i: int) -> int:
        result = log.job(i)
        if i == failing:
            raise ValueError(f"job {i} broke")
        return result

    with JobSystem(threads) as js:
        jobs = []
        for i, deps in enumerate(parents):
            jobs.append(js.submit(job, i, name=f"node{i}", after=[jobs[p] for p in deps]))
        if failing is None:
            assert within_deadline(js.wait, jobs) == [i * i for i in range(len(parents))]
            ran = set(range(len(parents)))
        else:
            with pytest.raises(JobError) as info:
                within_deadline(js.wait, jobs)
            assert info.value.job_name == f"node{failing}"
            assert str(info.value) == f"job 'node{failing}' failed: ValueError: job {failing} broke"
            ran = set(range(len(parents))) - (descendants(parents, failing) - {failing})
            for i, j in enumerate(jobs):
                assert j.done()
                if i in ran and i != failing:
                    assert j.result() == i * i
    check_dag_order(log, parents, ran)


@pytest.mark.parametrize("threads", [1, 2])
def test_wait_returns_results_and_job_result_keeps_them(threads):
    with JobSystem(threads) as js:
        a = js.submit(divmod, 17, 5, name="divmod")
        b = js.submit(lambda x, y: x + y, "ab", "cd")
        assert js.wait(a) == (3, 2)
        assert js.wait([b, a]) == ["abcd", (3, 2)]
        assert a.result() == (3, 2) and a.done()
        assert b.name == "<lambda>" and a.name == "divmod"


def test_many_small_jobs():
    with JobSystem(2) as js:
        jobs = [js.submit(int, str(i)) for i in range(20_000)]
        assert sum(within_deadline(js.wait, jobs)) == sum(range(20_000))


@settings(max_examples=80, deadline=None)
@given(n=st.integers(0, 3000), grain=st.none() | st.integers(1, 3100), threads=st.integers(1, 3))
def test_parallel_for_covers_every_index_exactly_once(n, grain, threads):
    chunks: list[tuple[int, int]] = []
    with JobSystem(threads) as js:
        within_deadline(js.parallel_for, n, lambda start, stop: chunks.append((start, stop)), grain)
    chunks.sort()
    covered = [i for start, stop in chunks for i in range(start, stop)]
    assert covered == list(range(n))
    if grain is not None and chunks:
        assert all(stop - start == grain for start, stop in chunks[:-1])
        assert 1 <= chunks[-1][1] - chunks[-1][0] <= grain


def test_failing_job_in_a_chain_cancels_the_rest_and_names_the_job():
    ran: list[str] = []
    boom = ValueError("negative scale")

    def step(name: str) -> str:
        ran.append(name)
        if name == "b":
            raise boom
        return name

    with JobSystem(2) as js:
        a = js.submit(step, "a", name="a")
        b = js.submit(step, "b", name="b", after=[a])
        c = js.submit(step, "c", name="c", after=[b])
        d = js.submit(step, "d", name="d", after=[c, a])
        with pytest.raises(JobError) as info:
            within_deadline(js.wait, d)
        assert str(info.value) == "job 'b' failed: ValueError: negative scale"
        assert info.value.job_name == "b"
        assert info.value.__cause__ is boom
        assert isinstance(info.value, LoligoError)
        assert ran == ["a", "b"], "dependants of a failed job never run"
        assert a.result() == "a"
        for job in (b, c, d):
            with pytest.raises(JobError, match="job 'b' failed"):
                job.result()
        # A job submitted after a failed one is cancelled at once; the system keeps working.
        e = js.submit(step, "e", name="e", after=[c])
        assert e.done()
        with pytest.raises(JobError, match="job 'b' failed"):
            js.wait(e)
        assert js.wait(js.submit(step, "f")) == "f"


@pytest.mark.parametrize("threads", [1, 2, 3])
def test_failing_chunks_among_many_parallel_ones(threads):
    ran: set[int] = set()

    def chunk(start: int, stop: int) -> None:
        time.sleep(0.0002)
        if start in (570, 1230):
            raise KeyError(start)
        ran.add(start)

    with JobSystem(threads) as js:
        with pytest.raises(JobError) as info:
            within_deadline(js.parallel_for, 2000, chunk, 10, "animation_player_kernel")
        # Every chunk has settled when the error arrives, and the first failing one (in index order) is named.
        assert str(info.value) == "job 'animation_player_kernel[57]' failed: KeyError: 570"
        assert ran == set(range(0, 2000, 10)) - {570, 1230}
        within_deadline(js.parallel_for, 100, lambda start, stop: None)


def test_exception_in_the_waiting_threads_own_job():
    release = threading.Event()
    started = threading.Event()

    def blocker() -> str:
        started.set()
        release.wait(DEADLINE_S)
        return "blocked"

    def fails() -> None:
        raise ZeroDivisionError(threading.current_thread().name)

    with JobSystem(2) as js:
        busy = js.submit(blocker)
        wait_until(started.is_set, "the only worker runs the blocker")
        bad = js.submit(fails, name="helped")
        # Only the waiting thread is free, so it runs the failing job itself.
        with pytest.raises(JobError) as info:
            within_deadline(js.wait, bad)
        waiter_name = str(info.value.__cause__)
        assert not waiter_name.startswith("loligo-worker-")
        assert str(info.value) == f"job 'helped' failed: ZeroDivisionError: {waiter_name}"
        release.set()
        assert within_deadline(js.wait, busy) == "blocked"


def test_exception_on_a_worker_reaches_the_waiter():
    def fails() -> None:
        raise RuntimeError(f"from {threading.current_thread().name}\nsecond line")

    with JobSystem(2) as js:
        job = js.submit(fails, name="remote")
        wait_until(job.done, "the worker ran the job")  # the caller never helps here
        with pytest.raises(JobError) as info:
            js.wait(job)
        assert str(info.value) == "job 'remote' failed: RuntimeError: from loligo-worker-0"


@pytest.mark.parametrize("threads", [2, 3])
def test_nested_parallel_for_inside_jobs_does_not_deadlock(threads):
    # Every worker ends up waiting inside a job for inner chunks; the waiters must run them.
    with JobSystem(threads) as js:

        def leaf(start: int, stop: int, out: list[int]) -> None:
            out.append(stop - start)

        def middle(start: int, stop: int, out: list[int]) -> None:
            for _ in range(start, stop):
                js.parallel_for(30, lambda s, e: leaf(s, e, out), grain=4, name="leaf")

        def outer(i: int) -> int:
            out: list[int] = []
            js.parallel_for(5, lambda s, e: middle(s, e, out), grain=1, name=f"middle{i}")
            return sum(out)

        jobs = [js.submit(outer, i, name=f"outer{i}") for i in range(12)]
        assert within_deadline(js.wait, jobs) == [5 * 30] * 12


def test_every_thread_waiting_inside_a_job_still_runs_the_jobs_their_jobs_need():
    # Each outer job waits for `child`, whose parent sits in the queue and is waited for by nobody directly:
    # with both threads inside outer jobs, only a waiter running any ready job avoids a deadlock.
    with JobSystem(2) as js:

        def outer(i: int) -> int:
            parent = js.submit(lambda: i, name=f"parent{i}")
            child = js.submit(lambda: 10 * i, name=f"child{i}", after=[parent])
            return js.wait(child) + parent.result()

        jobs = [js.submit(outer, i, name=f"outer{i}") for i in range(2)]
        assert within_deadline(js.wait, jobs) == [0, 11]


def test_many_jobs_with_nested_parallel_for_stay_shallow():
    # A waiter prefers the chunks it waits for; taking other outer jobs first would nest them until RecursionError.
    depth = threading.local()
    deepest = [0]

    @contextlib.contextmanager
    def scope(name: str):
        depth.value = getattr(depth, "value", 0) + 1
        deepest[0] = max(deepest[0], depth.value)
        try:
            yield
        finally:
            depth.value -= 1

    with JobSystem(2, scope=scope) as js:

        def outer(i: int) -> int:
            js.parallel_for(4, lambda start, stop: time.sleep(0.0001), grain=1, name=f"inner{i}")
            return i

        assert within_deadline(js.wait, [js.submit(outer, i) for i in range(400)]) == list(range(400))
    assert 2 <= deepest[0] < 20


def test_failure_in_a_nested_parallel_for_names_both_jobs():
    with JobSystem(2) as js:

        def inner(start: int, stop: int) -> None:
            if start == 2:
                raise ValueError("bad bone")

        def outer() -> None:
            js.parallel_for(4, inner, grain=1, name="inner")

        with pytest.raises(JobError) as info:
            within_deadline(js.wait, js.submit(outer, name="outer"))
        assert str(info.value) == "job 'outer' failed: JobError: job 'inner[2]' failed: ValueError: bad bone"
        assert isinstance(info.value.__cause__, JobError)
        assert isinstance(info.value.__cause__.__cause__, ValueError)


def test_close_with_pending_jobs_cancels_them_and_lets_running_ones_finish():
    release = threading.Event()
    started = threading.Event()
    ran: list[int] = []

    def blocker() -> str:
        started.set()
        release.wait(DEADLINE_S)
        return "finished"

    threads_before = set(threading.enumerate())
    js = JobSystem(2)
    busy = js.submit(blocker, name="busy")
    wait_until(started.is_set, "the worker runs the blocker")
    after_busy = [js.submit(ran.append, i, name=f"after{i}", after=[busy]) for i in range(50)]
    ready = [js.submit(ran.append, i, name=f"ready{i}") for i in range(50)]
    chained = js.submit(ran.append, -1, name="chained", after=[ready[3], after_busy[7]])
    closer = threading.Thread(target=js.close)
    closer.start()
    wait_until(lambda: all(job.done() for job in ready + [chained]), "close cancels the jobs not started")
    assert closer.is_alive(), "close waits for the running job"
    release.set()
    closer.join(DEADLINE_S)
    assert not closer.is_alive()
    assert set(threading.enumerate()) <= threads_before, "close stops the workers"
    assert ran == [], "no pending job runs after close"
    assert busy.result() == "finished"
    for job in after_busy + ready + [chained]:
        with pytest.raises(JobError, match=rf"job '{job.name}' cancelled: the job system was closed before it ran"):
            js.wait(job)
    with pytest.raises(RuntimeError, match="closed"):
        js.submit(print)
    js.close()  # closing twice is harmless


def test_close_wakes_a_thread_waiting_on_a_cancelled_job():
    release = threading.Event()
    started = threading.Event()

    def blocker() -> None:
        started.set()
        release.wait(DEADLINE_S)

    js = JobSystem(2)
    busy = js.submit(blocker)
    wait_until(started.is_set, "the worker runs the blocker")
    later = js.submit(print, name="later", after=[busy])
    outcome: list[BaseException] = []

    def waiter() -> None:
        try:
            js.wait(later)
        except JobError as exc:
            outcome.append(exc)

    waiting = threading.Thread(target=waiter)
    waiting.start()
    closer = threading.Thread(target=js.close)
    closer.start()
    time.sleep(0.01)
    release.set()
    for thread in (waiting, closer):
        thread.join(DEADLINE_S)
        assert not thread.is_alive()
    assert [str(exc) for exc in outcome] == ["job 'later' cancelled: the job system was closed before it ran"]


def test_one_thread_mode_runs_inline_in_submission_order():
    before = set(threading.enumerate())
    order: list[int] = []
    caller = threading.current_thread()
    threads_seen: set[threading.Thread] = set()

    def job(i: int) -> None:
        threads_seen.add(threading.current_thread())
        order.append(i)

    with JobSystem(1) as js:
        assert new_threads(before) == set(), "no worker threads in 1-thread mode"
        first = js.submit(job, 0)
        assert first.done(), "an inline job runs inside submit"
        for i in range(1, 20):
            js.submit(job, i, after=[first])
        js.parallel_for(10, lambda start, stop: order.extend(range(100 + start, 100 + stop)), grain=3)
    assert order == list(range(20)) + list(range(100, 110))
    assert threads_seen == {caller}


def test_default_threads_and_worker_names():
    before = set(threading.enumerate())
    with JobSystem() as js:
        assert js.threads == os.cpu_count()
        assert new_threads(before) == {f"loligo-worker-{i}" for i in range(js.threads - 1)}
    assert new_threads(before) == set(), "close stops the workers"


@pytest.mark.parametrize("threads", [1, 2])
def test_scope_hook_wraps_every_job_on_the_thread_that_runs_it(threads):
    seen: list[tuple[str, str, str]] = []
    lock = threading.Lock()

    @contextlib.contextmanager
    def scope(name: str):
        with lock:
            seen.append(("enter", name, threading.current_thread().name))
        yield
        with lock:
            seen.append(("exit", name, threading.current_thread().name))

    ran_on: dict[int, str] = {}

    def chunk(start: int, stop: int) -> None:
        ran_on[start] = threading.current_thread().name

    with JobSystem(threads, scope=scope) as js:
        js.parallel_for(8, chunk, grain=1, name="animation_player_kernel")
    entered = {name: thread for kind, name, thread in seen if kind == "enter"}
    exited = {name: thread for kind, name, thread in seen if kind == "exit"}
    assert len(seen) == 16
    assert entered == exited == {f"animation_player_kernel[{i}]": ran_on[i] for i in range(8)}


def test_waiting_on_a_dependant_from_inside_its_parent_is_an_error_not_a_hang():
    # Only possible with workers: inline, a job's handle exists only after it has run.
    gate = threading.Event()
    handle: list = []

    def parent() -> None:
        gate.wait(DEADLINE_S)
        js.wait(js.submit(print, name="child", after=handle))

    with JobSystem(2) as js:
        handle.append(js.submit(parent, name="parent"))
        gate.set()
        with pytest.raises(JobError) as info:
            within_deadline(js.wait, handle[0])
        assert (
            str(info.value) == "job 'parent' failed: RuntimeError: job 'parent' waits for 'child', which runs after it"
        )


def test_waiting_on_a_dependant_of_a_job_lower_on_the_same_thread_is_an_error_not_a_hang():
    release = threading.Event()
    started = threading.Event()
    gate = threading.Event()
    handle: list = []

    def blocker() -> None:
        started.set()
        release.wait(DEADLINE_S)

    def inner() -> None:
        js.wait(js.submit(print, name="needs_outer", after=handle))

    def outer() -> None:
        gate.wait(DEADLINE_S)
        js.wait(js.submit(inner, name="inner"))  # the only free thread runs `inner` on top of `outer`

    with JobSystem(2) as js:
        busy = js.submit(blocker)
        wait_until(started.is_set, "the only worker runs the blocker")
        handle.append(js.submit(outer, name="outer"))
        gate.set()
        with pytest.raises(JobError) as info:
            within_deadline(js.wait, handle[0])
        release.set()
        js.wait(busy)
    assert str(info.value) == (
        "job 'outer' failed: JobError: job 'inner' failed: RuntimeError: "
        "job 'inner' waits for 'needs_outer', which runs after 'outer', running below it on this thread"
    )


def test_keyboard_interrupt_in_an_inline_job_settles_it_and_propagates():
    def interrupted() -> None:
        raise KeyboardInterrupt

    with JobSystem(1) as js:
        with pytest.raises(KeyboardInterrupt):
            js.submit(interrupted, name="interrupted")
        # The job still settled, so nothing waits on it forever.
        assert js.parallel_for(3, lambda start, stop: None) is None


def test_bad_arguments():
    with pytest.raises(ValueError, match="threads"):
        JobSystem(0)
    with JobSystem(2) as js, JobSystem(1) as other:
        with pytest.raises(ValueError, match="grain"):
            js.parallel_for(10, lambda start, stop: None, grain=0)
        foreign = other.submit(print)
        with pytest.raises(ValueError, match="another job system"):
            js.submit(print, after=[foreign])
        with pytest.raises(ValueError, match="another job system"):
            js.wait(foreign)
        release = threading.Event()
        job = js.submit(release.wait, DEADLINE_S)
        wait_until(lambda: "running" in repr(job), "the worker runs the job")
        with pytest.raises(RuntimeError, match="has not finished"):
            job.result()
        ran: list[int] = []
        with pytest.raises(ValueError, match="another job system"):
            js.submit(ran.append, 1, after=[job, foreign])
        release.set()
        assert js.wait(job) is True
        js.wait(js.submit(ran.append, 2, after=[job]))
        assert ran == [2], "a refused job is not left behind as a dependant"

        def closes() -> None:
            js.close()

        with pytest.raises(JobError, match=r"RuntimeError: close\(\) called from inside a job"):
            js.wait(js.submit(closes))


def test_jobs_appear_as_profiler_scopes_on_the_threads_that_ran_them():
    recorder = Recorder()  # a private profiler recorder, so other tests' profiling cannot mix in
    recorder.enable()
    ran_on: dict[str, str] = {}

    def chunk(start: int, stop: int) -> None:
        ran_on[f"animation_player_kernel[{start}]"] = threading.current_thread().name
        time.sleep(0.001)

    with JobSystem(2, scope=recorder.scope) as js, recorder.scope("AnimationPlayer::update"):
        js.parallel_for(8, chunk, grain=1, name="animation_player_kernel")
    frame = recorder.frame_end()
    kernels = {
        name: (track.name, start, end)
        for track in frame.threads
        for name, start, end, _core in track.scopes
        if name.startswith("animation_player_kernel")
    }
    assert {name: thread for name, (thread, _, _) in kernels.items()} == ran_on
    assert len(ran_on) == 8
    (update,) = [s for t in frame.threads for s in t.scopes if s[0] == "AnimationPlayer::update"]
    for _thread, start, end in kernels.values():
        assert update[1] <= start <= end <= update[2]
