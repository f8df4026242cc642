"""One gameplay frame: the events of all types in emission order, their islands, the islands packed onto the
job system's workers (largest first), each job running its events in order through their handlers, then the
queued commands of all jobs applied in the order (island, event, push)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from time import perf_counter, thread_time

import numpy as np

from loligo import profiler
from loligo.gameplay import commands
from loligo.gameplay.entities import INDEX_MASK, Entities
from loligo.gameplay.events import EventQueue, EventType
from loligo.gameplay.handlers import Handler, HandlerError, Run
from loligo.gameplay.islands import IslandBuilder, Islands
from loligo.jobs import JobSystem

JOB_NAME = "gameplay_islands"


@dataclass
class FrameStats:
    """One frame's figures: events run (``stale``: dropped, an entity was destroyed since they were emitted),
    islands, the largest island's events and share, wall seconds of the island build, of the jobs (from the
    first submit to the last result) and of applying the commands, each job's own wall and CPU seconds, the
    CPU seconds of the serial parts on the caller (build and apply), and the commands."""

    events: int = 0
    stale: int = 0
    islands: int = 0
    largest: int = 0
    largest_share: float = 0.0
    build_seconds: float = 0.0
    run_seconds: float = 0.0
    apply_seconds: float = 0.0
    job_seconds: list[float] = field(default_factory=list)
    job_cpu_seconds: list[float] = field(default_factory=list)
    serial_cpu_seconds: float = 0.0
    commands: int = 0
    threads: int = 1

    @property
    def seconds(self) -> float:
        return self.build_seconds + self.run_seconds + self.apply_seconds

    @property
    def efficiency(self) -> float:
        """Busy share of the threads while the jobs ran: sum of job seconds / (threads x jobs' wall seconds)."""
        if not self.run_seconds:
            return 1.0
        return sum(self.job_seconds) / (self.threads * self.run_seconds)

    def parallel_bound(self, threads: int, serial_cpu_seconds: float = 0.0) -> float:
        """The speed-up ``threads`` free cores could give this frame over one, from CPU times (so other
        processes' load does not enter): all the work over the serial part plus the busiest thread's share,
        no less than the largest job. ``serial_cpu_seconds`` adds serial work done outside (the systems)."""
        serial = self.serial_cpu_seconds + serial_cpu_seconds
        jobs = sum(self.job_cpu_seconds)
        busiest = max(max(self.job_cpu_seconds, default=0.0), jobs / threads)
        return (serial + jobs) / (serial + busiest) if serial + busiest > 0 else 1.0


@dataclass
class FrameTrace:
    """What a traced frame ran: the frame's entity slots per event, the islands and each job's events."""

    index: np.ndarray
    joins: np.ndarray
    islands: Islands
    jobs: list[np.ndarray]


class Gameplay:
    """Events of ``types`` on ``entities``, processed each frame on ``jobs``.

    ``jobs_per_thread`` jobs per thread share the islands (several, so that a thread slowed down by another
    process does not hold up the frame); ``debug=True`` checks every handler's accesses and runs the jobs one
    after another on the caller. ``trace=True`` keeps the last frame's :class:`FrameTrace`."""

    def __init__(
        self,
        entities: Entities,
        types: Sequence[EventType],
        jobs: JobSystem,
        debug: bool = False,
        jobs_per_thread: int = 2,
        recorder: profiler.Recorder = profiler.recorder,
        trace: bool = False,
    ) -> None:
        self.entities = entities
        self.events = EventQueue(types)
        self.jobs = jobs
        self.debug = debug
        self.jobs_per_thread = jobs_per_thread
        self.recorder = recorder
        self.trace = trace
        self.last_trace: FrameTrace | None = None
        self.handlers: dict[str, Handler] = {}
        self.log = commands.GlobalLog()
        self._types = list(types)
        self._builder = IslandBuilder(entities.capacity)

    def on(self, event_type: str, handler: Handler) -> None:
        """Handle events of ``event_type`` with ``handler`` (one handler per type)."""
        self.events.buffer(event_type)  # an unknown type is a one-line error
        self.handlers[event_type] = handler

    def _flatten(self) -> tuple[np.ndarray, ...]:
        """The frame's live events in emission order: type number, row in its buffer, entity slots (-1 past a
        type's slots), whether each slot joins islands; plus each type's slot table and the stale count."""
        width = max(len(t.slots) for t in self._types)
        parts, tables = [], {}
        stale = 0
        for number, kind in enumerate(self._types):
            buffer = self.events.buffers[kind.name]
            if not buffer.count:
                continue
            if kind.name not in self.handlers:
                raise HandlerError(f"events of type {kind.name!r} were emitted but no handler is registered")
            ids = buffer.ids[: buffer.count]
            index = (ids & INDEX_MASK).astype(np.int32)
            tables[kind.name] = index
            live = np.flatnonzero(self.entities.valid(ids).all(axis=1))
            stale += buffer.count - len(live)
            padded = np.full((len(live), width), -1, dtype=np.int32)
            padded[:, : index.shape[1]] = index[live]
            joins = np.zeros((len(live), width), dtype=np.bool_)
            joins[:, : index.shape[1]] = kind.joining & ~self.entities.is_global[index[live]]
            parts.append((buffer.seq[live], np.full(len(live), number, dtype=np.int32), live.astype(np.int32),
                          padded, joins))  # fmt: skip
        if not parts:
            return (np.zeros(0, np.int32), np.zeros(0, np.int32), np.zeros((0, width), np.int32),
                    np.zeros((0, width), np.bool_), tables, stale)  # fmt: skip
        seq, kinds, rows, index, joins = (np.concatenate(p) for p in zip(*parts, strict=True))
        order = np.argsort(seq, kind="stable")
        return kinds[order], rows[order], index[order], joins[order], tables, stale

    def _run_job(self, name: str, events: np.ndarray, kinds: np.ndarray, rows: np.ndarray, tables: dict) -> tuple:
        """Run one job's events (frame numbers, in order) type run by type run, inside the profiler scope
        ``name``; returns its commands and seconds."""
        with self.recorder.scope(name):
            began, cpu = perf_counter(), thread_time()
            out = self._run_events(events, kinds, rows, tables)
            return out, perf_counter() - began, thread_time() - cpu

    def _run_events(self, events: np.ndarray, kinds: np.ndarray, rows: np.ndarray, tables: dict) -> np.ndarray:
        mine = kinds[events]
        cuts = [0, *(np.flatnonzero(np.diff(mine)) + 1).tolist(), len(events)]
        runs = list(zip(cuts[:-1], cuts[1:], strict=True))
        capacity = sum((b - a) * self.handlers[self._types[mine[a]].name].max_commands for a, b in runs)
        out = np.zeros((capacity, commands.WIDTH))
        n = 0
        for a, b in runs:
            kind = self._types[mine[a]]
            handler = self.handlers[kind.name]
            buffer = self.events.buffers[kind.name]
            run = Run(kind, rows[events[a:b]], tables[kind.name], buffer.payload, out, n, self.entities, self.debug)
            end = handler.run(run)
            if end - n > (b - a) * handler.max_commands:
                raise HandlerError(
                    f"handler {handler.name!r} pushed {end - n} commands for {b - a} {kind.name!r} events: "
                    f"more than its max_commands={handler.max_commands} per event"
                )
            out[n:end, 0] = events[a:b][out[n:end, 0].astype(np.int64)]
            n = end
        return out[:n]

    def process(self) -> FrameStats:
        """Run the frame's events and apply their commands; the queue is empty afterwards, also when a handler
        failed (its frame is not run again)."""
        try:
            return self._process()
        finally:
            self.events.clear()

    def _process(self) -> FrameStats:
        stats = FrameStats(threads=1 if self.debug else self.jobs.threads)
        began, cpu = perf_counter(), thread_time()
        with self.recorder.scope("Gameplay::islands"):
            kinds, rows, index, joins, tables, stale = self._flatten()
            islands = self._builder.build(index, joins)
            bins = 1 if stats.threads == 1 else stats.threads * self.jobs_per_thread
            jobs = [events for events in islands.pack(bins) if len(events)]
        stats.build_seconds = perf_counter() - began
        stats.serial_cpu_seconds = thread_time() - cpu
        began = perf_counter()
        with self.recorder.scope("Gameplay::events"):
            if self.debug:
                results = [
                    self._run_job(f"{JOB_NAME}[{j}]", events, kinds, rows, tables) for j, events in enumerate(jobs)
                ]
            else:
                submitted = [
                    self.jobs.submit(
                        self._run_job, f"{JOB_NAME}[{j}]", events, kinds, rows, tables, name=f"{JOB_NAME}[{j}]"
                    )
                    for j, events in enumerate(jobs)
                ]
                results = self.jobs.wait(submitted)
        stats.run_seconds = perf_counter() - began
        began, cpu = perf_counter(), thread_time()
        with self.recorder.scope("Gameplay::commands"):
            queued = np.concatenate([r[0] for r in results]) if results else np.zeros((0, commands.WIDTH))
            commands.apply(queued, islands.event_rank, self.entities, self.log)
        stats.apply_seconds = perf_counter() - began
        stats.serial_cpu_seconds += thread_time() - cpu
        stats.events, stats.stale, stats.islands = len(kinds), stale, islands.count
        stats.largest = int(islands.sizes[0]) if islands.count else 0
        stats.largest_share = islands.largest_share
        stats.job_seconds = [r[1] for r in results]
        stats.job_cpu_seconds = [r[2] for r in results]
        stats.commands = len(queued)
        self.recorder.counter("islands", stats.islands)
        self.recorder.counter("largest_island_share", stats.largest_share)
        if self.trace:
            self.last_trace = FrameTrace(index, joins, islands, jobs)
        return stats
