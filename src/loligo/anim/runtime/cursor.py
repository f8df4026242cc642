"""The context of playback: where each playing instance is in its clip's key stream (struct-of-arrays).

A cursor is the place of one playing instance in its clip's key stream plus its *active window*: for every
animated track the last ``WINDOW`` keys read (a 4-point Hermite segment reads ``D_{i-1} .. D_{i+2}``), kept in
rows ``4 j .. 4 j + 3`` of the instance's key arrays at ``k % 4``. The jobs of
:mod:`loligo.anim.runtime.playback_job` move cursors: forward they read the stream from the cursor
(:func:`loligo.anim.runtime.stream.decode_blocks`); back, or further than a jump frame, they restart at the
nearest earlier jump frame and read forward from there. Each instance's state and output rows belong to it
alone, so threads may move disjoint ranges of instances at once.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from loligo.anim.runtime.compressed_clip import CompressedClip
from loligo.anim.runtime.layout import MAX_FIELDS
from loligo.anim.runtime.stream import _MESSAGES
from loligo.anim.runtime.tables import WINDOW, ClipTables, build_tables, offsets
from loligo.errors import FormatError

Pose = tuple[np.ndarray, np.ndarray, np.ndarray]


class CursorState(NamedTuple):
    """Struct-of-arrays state of ``N`` instances. Per instance: ``clip``, ``time`` (s), ``speed``, ``loop``,
    ``block`` (the next stream block to read), ``pos`` (its bit), ``track_start (N+1,)`` and ``bone_start
    (N+1,)`` (the instance's rows below and in the output). Per instance track: the stream decoder's place
    (``next_key``, ``first_key``, ``seg_bits``, ``seg_base``, ``cur_seg``, ``mask_left``, ``bits_used``) and
    ``valued`` (keys dequantized so far); per window row (``WINDOW`` per track): ``key_time``, ``key_fields``
    and the dequantized ``key_values``. ``scratch (N, 4)`` holds one instance's curve value while it is
    finished."""

    clip: np.ndarray
    time: np.ndarray
    speed: np.ndarray
    loop: np.ndarray
    block: np.ndarray
    pos: np.ndarray
    track_start: np.ndarray
    bone_start: np.ndarray
    next_key: np.ndarray
    first_key: np.ndarray
    seg_bits: np.ndarray
    seg_base: np.ndarray
    cur_seg: np.ndarray
    mask_left: np.ndarray
    bits_used: np.ndarray
    valued: np.ndarray
    key_time: np.ndarray
    key_fields: np.ndarray
    key_values: np.ndarray
    scratch: np.ndarray


def new_state(tables: ClipTables, clip: np.ndarray, time: np.ndarray, speed: np.ndarray, loop: np.ndarray
              ) -> CursorState:  # fmt: skip
    """State for instances of clips ``clip (N,)``, not yet placed (call :func:`place` on each)."""
    clip = np.asarray(clip, np.int64)
    n = clip.shape[0]
    tracks = tables.track_start[clip + 1] - tables.track_start[clip]
    bones = tables.bone_start[clip + 1] - tables.bone_start[clip]
    total = int(tracks.sum())
    return CursorState(
        clip=clip,
        time=np.asarray(time, np.float64).copy(),
        speed=np.asarray(speed, np.float64).copy(),
        loop=np.asarray(loop, np.bool_).copy(),
        block=np.zeros(n, np.int64),
        pos=np.zeros(n, np.int64),
        track_start=offsets(tracks),
        bone_start=offsets(bones),
        next_key=np.zeros(total, np.int64),
        first_key=np.zeros(total, np.int64),
        seg_bits=np.zeros((total, MAX_FIELDS), np.int64),
        seg_base=np.zeros((total, MAX_FIELDS), np.int64),
        cur_seg=np.full(total, -1, np.int64),
        mask_left=np.zeros(total, np.int64),
        bits_used=np.zeros((total, 2), np.int64),
        valued=np.zeros(total, np.int64),
        key_time=np.zeros(WINDOW * total),
        key_fields=np.zeros((WINDOW * total, MAX_FIELDS), np.int64),
        key_values=np.zeros((WINDOW * total, 4)),
        scratch=np.zeros((n, 4)),
    )


def state_bytes(state: CursorState) -> int:
    """Bytes of ``state`` (every array)."""
    return int(sum(a.nbytes for a in state))


def raise_for(err: int, clip: CompressedClip, instance: int) -> None:
    """Raise the stream decoder's error ``err`` for ``instance`` of ``clip`` (nothing when ``err`` is 0)."""
    if err:
        where = f"key stream, playing instance {instance}"
        raise FormatError(_MESSAGES[err], source=clip.source or clip.name or "<compressed clip>", where=where)


__all__ = ["WINDOW", "ClipTables", "CursorState", "Pose", "build_tables", "new_state", "raise_for", "state_bytes"]
