"""Many playing instances at once (a crowd), and one clip at many times at once (for learning).

:class:`BatchPlayer` keeps every instance's cursor and window in struct-of-arrays state and moves a range of
instances in one call of a Numba ``nogil`` kernel, so that threads of the job system can run disjoint ranges at
the same time. :func:`sample_many` evaluates one clip at many times, walking one cursor through the sorted times.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence

import numpy as np

from loligo.anim.runtime.compressed_clip import CompressedClip
from loligo.anim.runtime.cursor import (
    CursorState,
    Pose,
    advance_range,
    build_tables,
    new_state,
    place,
    raise_for,
    sample_times,
    seek_range,
    state_bytes,
)


class BatchPlayer:
    """Instances of ``clips`` (the distinct clips they play), each at its own time, speed and loop mode.

    Add every instance with :meth:`add` first: the state and the output arrays are built on first use and
    built again (new arrays, every instance re-placed at its time) if instances are added later. Instance
    ``i``'s bones are rows ``bone_offsets[i]:bone_offsets[i+1]`` of ``rotations (total_bones, 4)``,
    ``translations`` and ``scales`` ``(total_bones, 3)`` (float32, local space, parents first); ``parents`` gives
    each row's parent row (``-1`` for roots). :meth:`advance` writes the poses of the instances it moves; the
    rows of default and constant sub-tracks are written when an instance is placed or restarts at a jump frame
    only, so the output arrays are the player's: read them, do not write into them.
    """

    def __init__(self, clips: Sequence[CompressedClip]) -> None:
        self.clips = list(clips)
        self._tables = build_tables(self.clips)
        self._clip: list[int] = []
        self._time: list[float] = []
        self._speed: list[float] = []
        self._loop: list[bool] = []
        self._state: CursorState | None = None
        self._building = threading.Lock()  # the first advance may come from several threads at once

    def add(self, clip_index: int, time: float = 0.0, speed: float = 1.0, loop: bool = True) -> int:
        """A new instance of ``clips[clip_index]`` at ``time`` seconds playing at ``speed``; returns its id."""
        if not 0 <= clip_index < len(self.clips):
            raise IndexError(f"clip index {clip_index} outside 0..{len(self.clips) - 1}")
        if self._state is not None:  # keep where the existing instances are
            self._time = [float(t) for t in self._state.time]
            self._speed = [float(s) for s in self._state.speed]
            self._loop = [bool(b) for b in self._state.loop]
            self._state = None
        self._clip.append(int(clip_index))
        self._time.append(float(time))
        self._speed.append(float(speed))
        self._loop.append(bool(loop))
        return len(self._clip) - 1

    def _built(self) -> CursorState:
        if self._state is None:
            with self._building:
                if self._state is None:
                    self._build()
        return self._state

    def _build(self) -> None:
        st = new_state(self._tables, np.array(self._clip, np.int64), self._time, self._speed, self._loop)
        n = int(st.bone_start[-1])
        self._out = (np.zeros((n, 4), np.float32), np.zeros((n, 3), np.float32), np.zeros((n, 3), np.float32))
        err, i = place(self._tables, st, 0, len(self._clip), st.time.copy(), self._out)
        if err:
            raise_for(err, self.clips[self._clip[i]], i)
        parents = [np.zeros(0, np.int64)]
        for i, c in enumerate(self._clip):
            p = self.clips[c].layout.parents
            parents.append(np.where(p >= 0, p + st.bone_start[i], -1))
        self._parents = np.concatenate(parents).astype(np.int32)
        self._state = st

    # -- the interface of the engine ----------------------------------------------------------------------

    @property
    def num_instances(self) -> int:
        return len(self._clip)

    @property
    def num_bones(self) -> int:
        """Bones over all instances (rows of the output arrays)."""
        return int(self._built().bone_start[-1])

    @property
    def bone_offsets(self) -> np.ndarray:
        """``(N + 1,)`` int64: instance ``i``'s rows are ``bone_offsets[i]:bone_offsets[i+1]``."""
        return self._built().bone_start

    @property
    def parents(self) -> np.ndarray:
        """``(total_bones,)`` int32: the row of each bone's parent, ``-1`` for roots (parents come first)."""
        self._built()
        return self._parents

    @property
    def rotations(self) -> np.ndarray:
        """``(total_bones, 4)`` float32 local rotations (x, y, z, w)."""
        self._built()
        return self._out[0]

    @property
    def translations(self) -> np.ndarray:
        """``(total_bones, 3)`` float32 local translations (metres)."""
        self._built()
        return self._out[1]

    @property
    def scales(self) -> np.ndarray:
        """``(total_bones, 3)`` float32 local scales."""
        self._built()
        return self._out[2]

    @property
    def clip_indices(self) -> np.ndarray:
        """``(N,)`` int64: the clip each instance plays."""
        return self._built().clip

    @property
    def times(self) -> np.ndarray:
        """``(N,)`` seconds: where each instance is (a read-only view; move instances with :meth:`seek`)."""
        view = self._built().time.view()
        view.flags.writeable = False
        return view

    @property
    def speeds(self) -> np.ndarray:
        """``(N,)`` playback speeds; writeable (a negative speed plays backwards, by seeks)."""
        return self._built().speed

    @property
    def loops(self) -> np.ndarray:
        """``(N,)`` bool loop modes (``False``: clamp at the ends); writeable."""
        return self._built().loop

    @property
    def state_bytes(self) -> int:
        """Bytes of the state of every instance (cursors, decoder places, windows), outputs not counted."""
        return state_bytes(self._built())

    @property
    def stream_bits_read(self) -> int:
        """Bits of clip stream every cursor has read so far (segment records and keys): the clip data touched."""
        return int(self._built().bits_used.sum())

    def _range(self, start: int, stop: int | None) -> tuple[int, int]:
        n = self.num_instances
        stop = n if stop is None else stop
        if not 0 <= start <= stop <= n:
            raise IndexError(f"instance range {start}..{stop} outside 0..{n}")
        return start, stop

    def advance(self, dt: float, start: int = 0, stop: int | None = None) -> None:
        """Move instances ``start .. stop-1`` by ``dt`` seconds times their speeds and write their poses.
        Disjoint ranges may run on different threads at once (the kernel releases the GIL)."""
        st = self._built()
        start, stop = self._range(start, stop)
        err, i = advance_range(self._tables, st, float(dt), start, stop, self._out, rest=False)
        if err:
            raise_for(err, self.clips[self._clip[i]], i)

    def seek(self, i: int, t: float) -> None:
        """Put instance ``i`` at ``t`` seconds (wrapped or clamped by its loop mode) and write its pose."""
        self.seek_many(np.array([float(t)]), i, i + 1)

    def seek_many(self, times: np.ndarray, start: int = 0, stop: int | None = None) -> None:
        """Put instances ``start .. stop-1`` at ``times (stop - start,)`` seconds and write their poses."""
        st = self._built()
        start, stop = self._range(start, stop)
        times = np.ascontiguousarray(times, dtype=np.float64)
        if times.shape != (stop - start,):
            raise ValueError(f"times: expected shape ({stop - start},), got {times.shape}")
        err, i = seek_range(self._tables, st, times, start, stop, self._out, rest=False)
        if err:
            raise_for(err, self.clips[self._clip[i]], i)


def sample_many(clip: CompressedClip, times: np.ndarray, dtype: type = np.float32) -> Pose:
    """Local poses of ``clip`` at ``times (M,)`` seconds (clamped to the clip): ``(M, B, 4)``, ``(M, B, 3)``,
    ``(M, B, 3)`` of ``dtype`` (float32 or float64), equal to :meth:`CompressedClip.sample` at each time."""
    times = np.ascontiguousarray(times, dtype=np.float64)
    if times.ndim != 1:
        raise ValueError(f"times: expected a 1-D array, got shape {times.shape}")
    if np.dtype(dtype) not in (np.float32, np.float64):
        raise ValueError(f"dtype: expected float32 or float64, got {np.dtype(dtype)}")
    b = clip.layout.parents.shape[0]
    m = times.shape[0]
    out = (np.empty((m, b, 4), dtype), np.empty((m, b, 3), dtype), np.empty((m, b, 3), dtype))
    if m and b:
        tables = build_tables([clip])
        state = new_state(tables, np.zeros(1, np.int64), [0.0], [1.0], [False])
        err, _ = sample_times(tables, state, times, tuple(a.reshape(m * b, -1) for a in out))
        raise_for(err, clip, 0)
    return out
