"""Many playing instances at once (a crowd), and one clip at many times at once (for learning).

:class:`BatchPlayer` keeps every instance's cursor and window in struct-of-arrays state (the context of a
:class:`~loligo.anim.runtime.playback_job.PlaybackJob`) and moves a range of instances in one call of a Numba
``nogil`` kernel, so that threads of the job system can run disjoint ranges at the same time.
:func:`sample_many` evaluates one clip at many times, walking one cursor through the sorted times.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from loligo.anim.runtime.compressed_clip import CompressedClip
from loligo.anim.runtime.cursor import WINDOW, CursorState, Pose, new_state, state_bytes
from loligo.anim.runtime.playback_job import PlaybackJob
from loligo.anim.runtime.tables import build_tables

# How each array of a CursorState grows with the instances: one row per instance, per instance track, per
# window row; ``track_start`` and ``bone_start`` are running offsets (one more row than instances).
_PER_INSTANCE = ("clip", "time", "speed", "loop", "block", "pos", "scratch")
_OFFSETS = ("track_start", "bone_start")
_PER_WINDOW_ROW = ("key_time", "key_fields", "key_values")


class BatchPlayer:
    """Instances of ``clips`` (the distinct clips they play), each at its own time, speed and loop mode.

    Build it with its instances, ``BatchPlayer.build(clips, clip_indices, times=..., speeds=..., loops=...)``
    (every instance placed at once), or start empty, ``BatchPlayer(clips)``, and :meth:`add` instances one at a
    time (each placed when added; the arrays grow by doubling, so adding ``n`` costs ``O(n)`` in all).

    Instance ``i``'s bones are rows ``bone_offsets[i]:bone_offsets[i+1]`` of ``rotations (total_bones, 4)``,
    ``translations`` and ``scales`` ``(total_bones, 3)`` (float32, local space, parents first); ``parents`` gives
    each row's parent row (``-1`` for roots). These are views of the player's buffers: read them again after an
    :meth:`add` (a growth moves them). :meth:`advance` writes the poses of the instances it moves; the rows of
    default and constant sub-tracks are written when an instance is placed or restarts at a jump frame only, so
    the output arrays are the player's: read them, do not write into them.
    """

    def __init__(self, clips: Sequence[CompressedClip]) -> None:
        self.clips = list(clips)
        self._tables = build_tables(self.clips)
        self._n = 0
        self._use(new_state(self._tables, np.zeros(0, np.int64), [], [], []), _outputs(0), np.zeros(0, np.int32))

    @classmethod
    def build(
        cls, clips: Sequence[CompressedClip], clip_indices: Sequence[int] | np.ndarray, *,
        times: float | np.ndarray = 0.0, speeds: float | np.ndarray = 1.0, loops: bool | np.ndarray = True,
    ) -> BatchPlayer:  # fmt: skip
        """A player of instances of ``clips``, every instance placed.

        Parameters
        ----------
        clips : sequence of CompressedClip
            The distinct clips the instances play.
        clip_indices : (N,) int
            Instance ``i`` plays ``clips[clip_indices[i]]``.
        times, speeds : float or (N,) float
            Start time in seconds and playback speed, one for all or one per instance.
        loops : bool or (N,) bool
            Loop (wrap the time) or clamp at the ends.

        Returns
        -------
        BatchPlayer
            Its ``rotations (total_bones, 4)``, ``translations`` and ``scales (total_bones, 3)`` hold the pose.

        Examples
        --------
        >>> import numpy as np
        >>> from loligo import Clip, Skeleton, compress
        >>> t = np.linspace(0.0, 1.0, 31)[:, None]
        >>> rot = np.concatenate((np.zeros((31, 2, 2)), np.sin(t / 2)[..., None].repeat(2, 1),
        ...                       np.cos(t / 2)[..., None].repeat(2, 1)), axis=-1)
        >>> clip = Clip(Skeleton(["hips", "spine"], [-1, 0]), 30.0, rot, np.zeros((31, 2, 3)))
        >>> player = BatchPlayer.build([compress(clip)], [0, 0, 0], times=[0.0, 0.25, 0.5])
        >>> player.advance(1 / 60)
        >>> player.rotations.shape, player.bone_offsets.tolist()
        ((6, 4), [0, 2, 4, 6])
        """
        player = cls(clips)
        clip = np.asarray(clip_indices, dtype=np.int64).reshape(-1)
        n = clip.shape[0]
        if n and not (clip.min() >= 0 and clip.max() < len(player.clips)):
            raise IndexError(f"clip index outside 0..{len(player.clips) - 1}")
        times, speeds, loops = (np.broadcast_to(np.asarray(v, dtype), (n,)) for v, dtype in
                                ((times, np.float64), (speeds, np.float64), (loops, np.bool_)))  # fmt: skip
        player._append(new_state(player._tables, clip, times, speeds, loops))
        return player

    def add(self, clip_index: int, time: float = 0.0, speed: float = 1.0, loop: bool = True) -> int:
        """A new instance of ``clips[clip_index]`` at ``time`` seconds playing at ``speed``, placed now; returns
        its id. The other instances stay where they are."""
        if not 0 <= clip_index < len(self.clips):
            raise IndexError(f"clip index {clip_index} outside 0..{len(self.clips) - 1}")
        self._append(new_state(self._tables, np.array([clip_index], np.int64), [time], [speed], [loop]))
        return self._n - 1

    # -- growth: buffers with room, the state and outputs as views of their used rows ------------------------

    def _use(self, state: CursorState, out: Pose, parents: np.ndarray) -> None:
        self._buffers, self._out_buffers, self._parent_buffer = state, out, parents
        self._views()

    def _views(self) -> None:
        n, b = self._n, self._bones
        st = self._buffers
        t = int(st.track_start[n])
        rows = {**dict.fromkeys(_PER_INSTANCE, n), **dict.fromkeys(_OFFSETS, n + 1),
                **dict.fromkeys(_PER_WINDOW_ROW, WINDOW * t)}  # fmt: skip
        self._state = CursorState(*(a[: rows.get(name, t)] for name, a in zip(CursorState._fields, st, strict=True)))
        self._out = tuple(a[:b] for a in self._out_buffers)
        self._parents = self._parent_buffer[:b]
        self._job = PlaybackJob(self._tables, self._state, self._out, self.clips, rest=False).validate()

    @property
    def _bones(self) -> int:
        return int(self._buffers.bone_start[self._n])

    def _append(self, new: CursorState) -> None:
        """Instances of ``new`` (a fresh state) after the current ones, placed."""
        n, k = self._n, new.clip.shape[0]
        old = self._buffers
        t, b = int(old.track_start[n]), self._bones
        used = {"n": n, "t": t, "b": b}
        need = {"n": n + k, "t": t + int(new.track_start[-1]), "b": b + int(new.bone_start[-1])}
        room = {"n": old.clip.shape[0], "t": old.next_key.shape[0], "b": self._out_buffers[0].shape[0]}
        if any(need[x] > room[x] for x in need):
            self._use(*_grown(old, self._out_buffers, self._parent_buffer, used, need))
        st = self._buffers
        for name, a, src in zip(CursorState._fields, st, new, strict=True):
            if name in _OFFSETS:
                base = a[n]
                a[n + 1 : n + k + 1] = src[1:] + base
            elif name in _PER_INSTANCE:
                a[n : n + k] = src
            elif name in _PER_WINDOW_ROW:
                a[WINDOW * t : WINDOW * t + src.shape[0]] = src
            else:
                a[t : t + src.shape[0]] = src
        for i in range(k):
            p = self.clips[int(new.clip[i])].layout.parents
            o = b + int(new.bone_start[i])
            self._parent_buffer[o : o + p.shape[0]] = np.where(p >= 0, p + o, -1)
        self._n = n + k
        self._views()
        self._job.place(n, n + k)

    # -- the interface of the engine ----------------------------------------------------------------------

    @property
    def num_instances(self) -> int:
        return self._n

    @property
    def num_bones(self) -> int:
        """Bones over all instances (rows of the output arrays)."""
        return self._bones

    @property
    def bone_offsets(self) -> np.ndarray:
        """``(N + 1,)`` int64: instance ``i``'s rows are ``bone_offsets[i]:bone_offsets[i+1]``."""
        return self._state.bone_start

    @property
    def parents(self) -> np.ndarray:
        """``(total_bones,)`` int32: the row of each bone's parent, ``-1`` for roots (parents come first)."""
        return self._parents

    @property
    def rotations(self) -> np.ndarray:
        """``(total_bones, 4)`` float32 local rotations (x, y, z, w)."""
        return self._out[0]

    @property
    def translations(self) -> np.ndarray:
        """``(total_bones, 3)`` float32 local translations (metres)."""
        return self._out[1]

    @property
    def scales(self) -> np.ndarray:
        """``(total_bones, 3)`` float32 local scales."""
        return self._out[2]

    @property
    def clip_indices(self) -> np.ndarray:
        """``(N,)`` int64: the clip each instance plays."""
        return self._state.clip

    @property
    def times(self) -> np.ndarray:
        """``(N,)`` seconds: where each instance is (a read-only view; move instances with :meth:`seek`)."""
        view = self._state.time.view()
        view.flags.writeable = False
        return view

    @property
    def speeds(self) -> np.ndarray:
        """``(N,)`` playback speeds; writeable (a negative speed plays backwards, by seeks)."""
        return self._state.speed

    @property
    def loops(self) -> np.ndarray:
        """``(N,)`` bool loop modes (``False``: clamp at the ends); writeable."""
        return self._state.loop

    @property
    def state_bytes(self) -> int:
        """Bytes of the state of every instance (cursors, decoder places, windows), outputs not counted."""
        return state_bytes(self._state)

    @property
    def stream_bits_read(self) -> int:
        """Bits of clip stream every cursor has read so far (segment records and keys): the clip data touched."""
        return int(self._state.bits_used.sum())

    def advance(self, dt: float, start: int = 0, stop: int | None = None) -> None:
        """Move instances ``start .. stop-1`` by ``dt`` seconds times their speeds and write their poses.
        Disjoint ranges may run on different threads at once (the kernel releases the GIL)."""
        self._job.advance(dt, start, stop)

    def seek(self, i: int, t: float) -> None:
        """Put instance ``i`` at ``t`` seconds (wrapped or clamped by its loop mode) and write its pose."""
        self.seek_many(np.array([float(t)]), i, i + 1)

    def seek_many(self, times: np.ndarray, start: int = 0, stop: int | None = None) -> None:
        """Put instances ``start .. stop-1`` at ``times (stop - start,)`` seconds and write their poses."""
        self._job.seek(np.ascontiguousarray(times, dtype=np.float64), start, stop)


def _outputs(bones: int) -> Pose:
    return np.zeros((bones, 4), np.float32), np.zeros((bones, 3), np.float32), np.zeros((bones, 3), np.float32)


def _grown(state: CursorState, out: Pose, parents: np.ndarray, used: dict, need: dict):
    """Buffers with room for twice ``need`` (instances ``"n"``, instance tracks ``"t"``, bones ``"b"``), holding
    the ``used`` rows of ``state``, ``out`` and ``parents``."""
    room = {x: max(2 * need[x], 16) for x in need}
    rows = {**dict.fromkeys(_PER_INSTANCE, ("n", 0)), **dict.fromkeys(_OFFSETS, ("n", 1)),
            **dict.fromkeys(_PER_WINDOW_ROW, ("t", WINDOW))}  # fmt: skip
    arrays = []
    for name, a in zip(CursorState._fields, state, strict=True):
        axis, extra = rows.get(name, ("t", 0))
        size = room[axis] * extra if extra == WINDOW else room[axis] + extra
        keep = used[axis] * extra if extra == WINDOW else used[axis] + extra
        grown = np.zeros((size,) + a.shape[1:], a.dtype)
        grown[:keep] = a[:keep]
        arrays.append(grown)
    grown_out = tuple(np.zeros((room["b"],) + a.shape[1:], a.dtype) for a in out)
    for g, a in zip(grown_out, out, strict=True):
        g[: used["b"]] = a[: used["b"]]
    grown_parents = np.zeros(room["b"], np.int32)
    grown_parents[: used["b"]] = parents[: used["b"]]
    return CursorState(*arrays), grown_out, grown_parents


def sample_many(clip: CompressedClip, times: np.ndarray, dtype: type = np.float32) -> Pose:
    """Local poses of ``clip`` at many times, equal to :meth:`CompressedClip.sample` at each time.

    Parameters
    ----------
    clip : CompressedClip
        The clip (``B`` bones).
    times : (M,) float
        Seconds, clamped to the clip; any order (one cursor walks through them sorted).
    dtype : float32 or float64
        The type of the poses.

    Returns
    -------
    rotations : (M, B, 4) dtype
        Unit quaternions x, y, z, w.
    translations, scales : (M, B, 3) dtype
        Metres, and scale factors.

    Examples
    --------
    >>> import numpy as np
    >>> from loligo import Clip, Skeleton, compress
    >>> t = np.linspace(0.0, 1.0, 31)[:, None]
    >>> rot = np.concatenate((np.zeros((31, 1, 2)), np.sin(t / 2)[..., None], np.cos(t / 2)[..., None]), axis=-1)
    >>> clip = compress(Clip(Skeleton(["root"], [-1]), 30.0, rot, np.zeros((31, 1, 3))))
    >>> rotations, translations, scales = sample_many(clip, np.array([1.0, 0.0]), dtype=np.float64)
    >>> rotations.shape, translations.shape
    ((2, 1, 4), (2, 1, 3))
    >>> bool(np.allclose(rotations[1, 0], [0.0, 0.0, 0.0, 1.0], atol=1e-3))  # within the error bound
    True
    """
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
        rows = tuple(a.reshape(m * b, -1) for a in out)
        PlaybackJob(tables, state, rows, [clip]).validate().sample(times)
    return out
