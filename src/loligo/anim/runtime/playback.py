"""One playing instance of a compressed clip: a time, a speed, a loop mode, a cursor into the key stream and the
active window of curve points; every move writes the local pose into arrays the caller owns."""

from __future__ import annotations

import numpy as np

from loligo.anim.runtime.compressed_clip import CompressedClip
from loligo.anim.runtime.cursor import WINDOW, Pose, new_state, state_bytes
from loligo.anim.runtime.playback_job import PlaybackJob
from loligo.anim.runtime.tables import build_tables


def pose_buffers(num_bones: int, dtype: type = np.float32) -> Pose:
    """Empty local-pose arrays for ``num_bones`` bones: rotations ``(B, 4)``, translations and scales ``(B, 3)``."""
    return np.empty((num_bones, 4), dtype), np.empty((num_bones, 3), dtype), np.empty((num_bones, 3), dtype)


def check_buffers(out: Pose, num_bones: int) -> Pose:
    """``out`` if it is three C-contiguous float32 or float64 arrays ``(B, 4)``, ``(B, 3)``, ``(B, 3)``."""
    shapes = ((num_bones, 4), (num_bones, 3), (num_bones, 3))
    for a, shape, what in zip(out, shapes, ("rotations", "translations", "scales"), strict=True):
        if not isinstance(a, np.ndarray) or a.shape != shape or a.dtype not in (np.float32, np.float64):
            raise ValueError(f"{what}: expected a float32 or float64 array of shape {shape}")
        if not a.flags.c_contiguous or not a.flags.writeable:
            raise ValueError(f"{what}: expected a writeable C-contiguous array")
    return out


class Playback:
    """A clip playing at ``time`` seconds, ``speed`` times real time, looping (``loop=True``: the time wraps
    over the clip's duration, through jump frame 0) or clamped at the ends (``loop=False``).

    Each move writes the local pose into ``rotations (B, 4)``, ``translations (B, 3)``, ``scales (B, 3)``: the
    arrays ``out`` given here (float32 or float64, owned by the caller), or new float32 ones. No move
    allocates: :meth:`advance` reads the stream forward from the cursor into the window; a move backwards or
    past a jump frame restarts at the nearest earlier jump frame and fast-forwards (at most one interval).
    """

    def __init__(
        self, clip: CompressedClip, time: float = 0.0, speed: float = 1.0, loop: bool = True, out: Pose | None = None
    ) -> None:
        self.clip = clip
        num_bones = clip.layout.parents.shape[0]
        out = pose_buffers(num_bones) if out is None else check_buffers(out, num_bones)
        self.rotations, self.translations, self.scales = out
        tables = build_tables([clip])
        self._state = new_state(tables, np.zeros(1, np.int64), [float(time)], [float(speed)], [bool(loop)])
        self._job = PlaybackJob(tables, self._state, out, [clip]).validate()
        self._target = np.array([float(time)])  # the time a seek goes to, reused: no move allocates
        self._job.place()

    @property
    def time(self) -> float:
        """Where the instance is, in seconds (inside ``[0, duration]``)."""
        return float(self._state.time[0])

    @property
    def speed(self) -> float:
        return float(self._state.speed[0])

    @speed.setter
    def speed(self, value: float) -> None:
        self._state.speed[0] = value

    @property
    def loop(self) -> bool:
        return bool(self._state.loop[0])

    @loop.setter
    def loop(self, value: bool) -> None:
        self._state.loop[0] = value

    @property
    def cursor(self) -> tuple[int, int]:
        """The next stream block (sample) the cursor reads and its bit offset in the stream."""
        return int(self._state.block[0]), int(self._state.pos[0])

    @property
    def state_bytes(self) -> int:
        """Bytes of this instance's state: cursor, per-track decoder place and the window of ``WINDOW`` keys."""
        return state_bytes(self._state)

    def pose(self) -> Pose:
        """The output arrays (the pose at :attr:`time`)."""
        return self.rotations, self.translations, self.scales

    def advance(self, dt: float) -> Pose:
        """Move ``dt`` seconds (times :attr:`speed`; a negative move is a seek) and write the pose."""
        self._job.advance(dt)
        return self.pose()

    def seek(self, t: float) -> Pose:
        """Jump to ``t`` seconds (wrapped or clamped as the loop mode says) and write the pose."""
        self._target[0] = t
        self._job.seek(self._target)
        return self.pose()


__all__ = ["WINDOW", "Playback", "Pose", "check_buffers", "pose_buffers"]
