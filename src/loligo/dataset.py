"""Poses for training code: batches of windows of consecutive frames, decoded from a compressed library.

``PoseDataset(library)`` reads the catalogue of a library made by ``loligo library compress`` (optionally
filtered by an SQL ``WHERE`` over its columns), loads the selected ``.lanim`` files (compressed, so the whole
set stays in memory), and decodes each batch with the runtime's Numba kernels on several threads, each with its
own cursor per clip walking forward through the sorted times of its share of the batch. Batches are plain NumPy arrays (no framework needed; ``torch.from_numpy`` takes them as they
are) and the same seed gives the same batches.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from loligo.anim.runtime import CompressedClip
from loligo.anim.runtime.cursor import build_tables, new_state, raise_for
from loligo.anim.runtime.playback_job import sample_times
from loligo.engine.scene_graph import scene_graph_kernel
from loligo.errors import LoligoError
from loligo.library.catalogue import Catalogue, ClipRecord

SPACES = ("local", "object")


@dataclass
class PoseBatch:
    """``N`` windows of ``W`` frames of ``B`` bones, sorted by clip. ``clip (N,)`` indexes
    :attr:`PoseDataset.clips`, ``time (N, W)`` seconds. Local space: ``rotations (N, W, B, 4)`` (x, y, z, w),
    ``translations`` and ``scales (N, W, B, 3)``, float32, metres. Object space: ``matrices (N, W, B, 3, 4)``
    float32 affine rows ``[R S | t]`` of each bone in the skeleton's space (``positions`` is their last column)."""

    clip: np.ndarray
    time: np.ndarray
    rotations: np.ndarray | None = None
    translations: np.ndarray | None = None
    scales: np.ndarray | None = None
    matrices: np.ndarray | None = None

    @property
    def positions(self) -> np.ndarray:
        """``(N, W, B, 3)`` object-space bone positions (a view of :attr:`matrices`)."""
        if self.matrices is None:
            raise LoligoError("positions need space='object'")
        return self.matrices[..., 3]


class PoseDataset:
    """Windows of ``window`` consecutive frames from the clips of the library at ``root``.

    ``where``/``params``: an SQL filter on the catalogue's columns (``"duration_s > 2 AND format = 'bvh'"``);
    the selected clips must share one hierarchy (the same parent of every bone; names may differ, as CMU's
    root bones carry the clip's name). ``rate``: frames per second of the windows (default: each clip's
    own rate). ``space``: ``"local"`` (each bone relative to its parent) or ``"object"``. ``threads``: decoding
    threads (default: one per core). ``seed``: the random batches' seed.
    """

    def __init__(
        self, root: str | os.PathLike[str], where: str | None = None, params: dict | tuple = (), window: int = 1,
        batch_size: int = 256, space: str = "local", rate: float | None = None, seed: int = 0,
        threads: int | None = None,
    ) -> None:  # fmt: skip
        if space not in SPACES:
            raise LoligoError(f"space must be one of {', '.join(SPACES)}, not {space!r}")
        if window < 1 or batch_size < 1:
            raise LoligoError(f"window and batch_size must be at least 1, got {window} and {batch_size}")
        if rate is not None and not (math.isfinite(rate) and rate > 0):
            raise LoligoError(f"rate must be a positive number of Hz, not {rate!r}")
        self.root, self.window, self.batch_size, self.space, self.seed = Path(root), window, batch_size, space, seed
        self.threads = threads or os.cpu_count() or 1
        with Catalogue(root) as cat:
            rows = cat.rows("status = 'done'" + (f" AND ({where})" if where else ""), params)
        self.clips: list[ClipRecord] = rows
        self.compressed = [CompressedClip.load(self.root / r.output) for r in rows]
        if not rows:
            raise LoligoError(f"{self.root}: no clip matches {where!r}" if where else f"{self.root}: no clip")
        self.bone_names = list(self.compressed[0].bone_names)
        self.parents = self.compressed[0].layout.parents.astype(np.int32)
        for rec, cc in zip(rows, self.compressed, strict=True):
            if not np.array_equal(cc.layout.parents, self.parents):
                raise LoligoError(f"{rec.source}: another hierarchy than {rows[0].source}'s: select clips of one "
                                  f"skeleton with where (e.g. \"bones = {len(self.bone_names)}\")")  # fmt: skip
        self._rates = np.array([rate or cc.sample_rate for cc in self.compressed])
        frames = np.array(
            [math.floor(cc.duration * r + 1e-9) + 1 for cc, r in zip(self.compressed, self._rates, strict=True)]
        )
        self.windows_per_clip = np.maximum(frames - window + 1, 0)
        self.num_windows = int(self.windows_per_clip.sum())
        if self.num_windows == 0:
            raise LoligoError(f"{self.root}: no clip has {window} frames")
        self._tables = build_tables(self.compressed)
        # Per thread one cursor per clip (instance i plays clip i): threads never share a cursor.
        n = len(self.compressed)
        self._states = [new_state(self._tables, np.arange(n), np.zeros(n), np.ones(n), np.zeros(n, np.bool_))
                        for _ in range(self.threads)]  # fmt: skip
        self._pool = ThreadPoolExecutor(self.threads) if self.threads > 1 else None
        # Forward kinematics as the scene graph does it, one unit per pose at the identity placement.
        units = batch_size * window
        offsets = np.arange(units + 1, dtype=np.int64) * self.num_bones
        parents = np.where(self.parents >= 0, self.parents[None, :] + offsets[:-1, None], -1).astype(np.int32)
        identity = np.zeros((units, 3, 4), np.float32)
        identity[:, 0, 0] = identity[:, 1, 1] = identity[:, 2, 2] = 1.0
        self._fk = (parents.ravel(), offsets, identity)

    @property
    def num_bones(self) -> int:
        return len(self.bone_names)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown()

    def __enter__(self) -> PoseDataset:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def random_batches(self, count: int, epoch: int = 0) -> Iterator[PoseBatch]:
        """``count`` batches of windows drawn uniformly from all windows (with replacement); the same
        ``(seed, epoch)`` gives the same batches."""
        rng = np.random.default_rng([self.seed, epoch])
        for _ in range(count):
            yield self.poses(*self.draw(rng))

    def draw(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """``(clips, starts)`` of one random batch: windows drawn uniformly from all windows."""
        clips = rng.choice(len(self.clips), size=self.batch_size, p=self.windows_per_clip / self.num_windows)
        starts = np.floor(rng.random(self.batch_size) * self.windows_per_clip[clips]).astype(np.int64)
        return clips, starts

    def sequential_batches(self, stride: int = 1) -> Iterator[PoseBatch]:
        """Every window (starts ``stride`` frames apart) of every clip in catalogue order, ``batch_size`` at a
        time (the last batch may be shorter)."""
        counts = -(-self.windows_per_clip // stride)
        clips = np.repeat(np.arange(len(self.clips)), counts)
        starts = (np.arange(len(clips)) - np.repeat(np.cumsum(counts) - counts, counts)) * stride
        for i in range(0, len(clips), self.batch_size):
            yield self.poses(clips[i : i + self.batch_size], starts[i : i + self.batch_size])

    def poses(self, clips: np.ndarray, starts: np.ndarray) -> PoseBatch:
        """The windows starting at frame ``starts[i]`` of clip ``clips[i]`` (at most ``batch_size``), returned
        sorted by clip (one cursor per clip walks through its windows)."""
        clips, starts = np.asarray(clips, np.int64), np.asarray(starts, np.int64)
        if len(clips) > self.batch_size:
            raise LoligoError(f"at most batch_size={self.batch_size} windows at a time, got {len(clips)}")
        order = np.argsort(clips, kind="stable")
        clips, starts = clips[order], starts[order]
        n, w, b = len(clips), self.window, self.num_bones
        times = (starts[:, None] + np.arange(w)[None, :]) / self._rates[clips][:, None]
        out = (np.empty((n * w * b, 4), np.float32), np.empty((n * w * b, 3), np.float32),
               np.empty((n * w * b, 3), np.float32))  # fmt: skip
        world = np.empty((n * w * b, 3, 4), np.float32) if self.space == "object" else None

        def decode(thread: int, windows: np.ndarray) -> None:
            # Each run of one clip is one cursor walking forward through its windows' sorted times.
            for rows in np.split(windows, np.flatnonzero(np.diff(clips[windows])) + 1):
                lo, hi = rows[0] * w * b, (rows[-1] + 1) * w * b
                c = int(clips[rows[0]])
                err, _ = sample_times(self._tables, self._states[thread], times[rows].ravel(),
                                      tuple(a[lo:hi] for a in out), instance=c)  # fmt: skip
                raise_for(err, self.compressed[c], c)
            if world is not None:
                self._object_space(out, world, windows[0] * w, (windows[-1] + 1) * w)

        # Equal shares of windows per thread; a clip cut between two threads is decoded by both cursors.
        shares = [part for part in np.array_split(np.arange(n), self.threads) if len(part)]
        if self._pool is None or len(shares) == 1:
            for thread, part in enumerate(shares):
                decode(thread, part)
        else:
            list(self._pool.map(decode, range(len(shares)), shares))
        shape = (n, w, b)
        if world is not None:
            return PoseBatch(clips, times, matrices=world.reshape(*shape, 3, 4))
        return PoseBatch(clips, times, *(a.reshape(*shape, -1) for a in out))

    def _object_space(self, out: tuple, world: np.ndarray, first: int, last: int) -> None:
        b, poses = self.num_bones, last - first
        parents, offsets, identity = self._fk
        lo, hi = first * b, last * b
        scene_graph_kernel(parents[:hi - lo], offsets[:poses + 1], identity[:poses], out[0][lo:hi], out[1][lo:hi],
                           out[2][lo:hi], world[lo:hi], 0, poses)  # fmt: skip
