"""``CompressedClip``: the compiled clip (``.lanim``), its two-way serialization and its decoding."""

from __future__ import annotations

import functools
import math
import os
from dataclasses import dataclass

import numpy as np

from loligo.anim.clip import Clip
from loligo.anim.limits import check_clip_size, check_sample_rate
from loligo.anim.runtime.bits import padded
from loligo.anim.runtime.decode import evaluate, evaluate_window
from loligo.anim.runtime.jumps import JumpFrame, jump_for, parse_jumps
from loligo.anim.runtime.layout import BITSQUID, GRID, SEGMENT, TrackLayout, parse_header
from loligo.anim.runtime.stream import StreamState
from loligo.anim.skeleton import Skeleton
from loligo.errors import FormatError
from loligo.serialize import Archive, dumps, load, loads, save

MAGIC = b"LANIM"
VERSION = 2  # 2 added the source's unit and format; version 1 files still load (both unknown)
PROFILES = ("default", "bitsquid")


@dataclass(eq=False)
class CompressedClip:
    """A compressed clip: the bit-packed track table (``header``), the key stream (``stream``, ``stream_bits``
    bits), the jump frames (``jumps``), and the skeleton's names and bind pose.

    Metadata: ``profile``, ``threshold`` and ``shell`` (metres) it was compressed with, ``sample_rate`` (Hz),
    ``num_samples``, ``jump_interval`` (seconds), ``name``, ``source`` (the file name it came from),
    ``source_format`` (``bvh gltf acl npz``) and ``source_unit`` (metres per file unit of that file), so that a
    decompressed file can be written back in the source's unit. Files of version 1 have neither: ``""`` and 0.0.
    """

    profile: str
    sample_rate: float
    num_samples: int
    threshold: float
    shell: float
    jump_interval: float
    header: bytes
    stream: bytes
    stream_bits: int
    jumps: bytes
    bone_names: list[str]
    bind_rotations: np.ndarray
    bind_translations: np.ndarray
    bind_scales: np.ndarray
    name: str = ""
    source: str = ""
    source_format: str = ""
    source_unit: float = 0.0

    def __repr__(self) -> str:
        source = f" from {self.source!r}" if self.source else ""
        if self.source_unit:
            source += f" ({self.source_format}, {self.source_unit:g} m per unit)"
        return (
            f"CompressedClip({self.name!r}{source}: {len(self.bone_names)} bones, {self.num_samples} samples at "
            f"{self.sample_rate:g} Hz, {self.profile} profile, bound {self.threshold * 100:g} cm, "
            f"{self.sizes()['compressed']:,} bytes)"
        )

    def serialize(self, ar: Archive) -> None:
        """Write or read every field (the layout of ``.lanim``), then check what was read."""
        self._serialize_clip(ar)
        # Names and the bind pose last: the runtime never reads them, and sizes are counted without them.
        self._serialize_names(ar)
        if ar.reading:
            self._check(ar.source or "<bytes>")

    def _serialize_clip(self, ar: Archive) -> None:
        self.profile = ar.str(self.profile)
        self.sample_rate = ar.f64(self.sample_rate)
        self.num_samples = ar.u32(self.num_samples)
        self.threshold = ar.f64(self.threshold)
        self.shell = ar.f64(self.shell)
        self.jump_interval = ar.f64(self.jump_interval)
        self.header = ar.bytes(self.header)
        self.stream_bits = ar.u64(self.stream_bits)
        self.stream = ar.bytes(self.stream)
        self.jumps = ar.bytes(self.jumps)

    def _serialize_names(self, ar: Archive) -> None:
        self.bone_names = ar.list(self.bone_names, Archive.str)
        self.bind_rotations = ar.array(self.bind_rotations, dtype=np.float32, ndim=2)
        self.bind_translations = ar.array(self.bind_translations, dtype=np.float32, ndim=2)
        self.bind_scales = ar.array(self.bind_scales, dtype=np.float32, ndim=2)
        self.name = ar.str(self.name)
        self.source = ar.str(self.source)
        if ar.version >= 2:
            self.source_format = ar.str(self.source_format)
            self.source_unit = ar.f64(self.source_unit)
        elif ar.reading:
            self.source_format, self.source_unit = "", 0.0

    def _check(self, source: str) -> None:
        def bad(msg: str) -> FormatError:
            return FormatError(msg, source=source)

        if self.profile not in PROFILES:
            raise bad(f"unknown profile {self.profile!r}: expected one of {', '.join(PROFILES)}")
        if not (math.isfinite(self.sample_rate) and self.sample_rate > 0) or self.num_samples < 1:
            raise bad(f"sample rate {self.sample_rate} Hz and {self.num_samples} samples: expected positive values")
        if not (math.isfinite(self.source_unit) and self.source_unit >= 0):
            raise bad(f"source unit {self.source_unit} m: expected a positive number (or 0, unknown)")
        if self.stream_bits > 8 * len(self.stream):
            raise bad(f"stream of {len(self.stream)} bytes cannot hold {self.stream_bits} bits")
        b = len(self.bone_names)
        for arr, width, what in ((self.bind_rotations, 4, "bind rotations"), (self.bind_translations, 3,
                                 "bind translations"), (self.bind_scales, 3, "bind scales")):  # fmt: skip
            if arr.shape != (b, width):
                raise bad(f"{what} have shape {arr.shape}, expected ({b}, {width})")
            if not np.all(np.isfinite(arr)):
                bone = int(np.argwhere(~np.isfinite(arr))[0][0])
                raise bad(f"{what} of bone {bone} hold NaN or infinity: expected finite numbers")
        self._source = source
        if self.layout.parents.shape[0] != b:
            raise bad(f"the track table has {self.layout.parents.shape[0]} bones, the names {b}")
        # Every GRID or SPARSE segment record takes bits: a sample count beyond that is damage, not a clip.
        if np.any(self.layout.encoding != BITSQUID) and self.num_samples > 8 * self.stream_bits + SEGMENT:
            raise bad(f"{self.num_samples} samples cannot fit a stream of {self.stream_bits} bits")
        self.decode_keys()  # a damaged stream is found at load, not during playback
        _ = self.jump_frames

    # -- files ---------------------------------------------------------------------------------------------

    def to_bytes(self) -> bytes:
        """The ``.lanim`` bytes (deterministic: same clip, same bytes)."""
        return dumps(self, MAGIC, VERSION)

    @classmethod
    def from_bytes(cls, data: bytes, source: str = "<bytes>") -> CompressedClip:
        """A clip from ``.lanim`` bytes; :class:`FormatError` if they are not one."""
        return loads(data, cls, MAGIC, VERSION, source=source, copy_arrays=True)

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the ``.lanim`` file atomically."""
        save(self, path, MAGIC, VERSION)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> CompressedClip:
        """Read a ``.lanim`` file; :class:`FormatError` naming the file and offset if it is damaged."""
        return load(path, cls, MAGIC, VERSION, copy_arrays=True)

    def sizes(self) -> dict[str, int]:
        """Bytes of the file by part: ``total``, ``names`` (the last section: bone names, bind pose, name and
        source, what the runtime never reads), ``compressed`` (everything before it, what ACL counts),
        ``header`` (track table and metadata), ``stream``, ``jump_frames``."""
        ar = Archive.writer(MAGIC, VERSION)
        self._serialize_clip(ar)
        compressed = ar.offset
        self._serialize_names(ar)
        total = ar.offset
        return {
            "total": total,
            "names": total - compressed,
            "compressed": compressed,
            "stream": len(self.stream),
            "jump_frames": len(self.jumps),
            "header": compressed - len(self.stream) - len(self.jumps),
        }

    # -- decoding ------------------------------------------------------------------------------------------

    @property
    def _where(self) -> str:
        return getattr(self, "_source", None) or self.source or "<compressed clip>"

    @functools.cached_property
    def layout(self) -> TrackLayout:
        """The parsed track table."""
        return parse_header(self.header, self.num_samples, self._where)

    @functools.cached_property
    def _stream_buf(self) -> np.ndarray:
        return padded(self.stream)

    @functools.cached_property
    def jump_frames(self) -> list[JumpFrame]:
        """Jump frames, jump 0 (the start) first."""
        return parse_jumps(self.jumps, self.layout, self.stream_bits, self._where)

    def decode_keys(self) -> StreamState:
        """Every key of every track, read from the whole stream (with the bits each track used)."""
        state = StreamState(self.layout)
        state.run(self._stream_buf, self.stream_bits, 0, 0, self.num_samples, self._where)
        state.check_complete(self._where)
        return state

    @property
    def skeleton(self) -> Skeleton:
        return Skeleton(
            list(self.bone_names), self.layout.parents, self.bind_rotations, self.bind_translations, self.bind_scales
        )

    @property
    def duration(self) -> float:
        return (self.num_samples - 1) / self.sample_rate

    def decompress(self, rate: float | None = None) -> Clip:
        """The clip evaluated at ``rate`` Hz (default: the clip's own rate, exactly its sample times)."""
        rate = self.sample_rate if rate is None else float(rate)
        check_sample_rate(rate, self._where)
        samples = math.floor(self.duration * rate + 1e-9) + 1
        # A sample count only the header states (BitSquid tracks carry no per-sample bits) or a high --rate
        # must not decide alone how much memory the decoded clip takes.
        check_clip_size(samples, len(self.bone_names), self._where)
        m = int(samples)
        xs = np.arange(m) * (self.sample_rate / rate)
        state = self.decode_keys()
        rot, tr, sc = evaluate(self.layout, state.key_time, state.key_fields, xs)
        return Clip(self.skeleton, rate, rot, tr, sc, name=self.name)

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The local pose at time ``t`` seconds (clamped): ``(B, 4)``, ``(B, 3)``, ``(B, 3)``.

        Reads like playback does: from the nearest earlier jump frame, only the blocks up to ``t``.
        """
        x = min(max(float(t) * self.sample_rate, 0.0), float(self.num_samples - 1))
        f = int(math.floor(x))
        jump = jump_for(self.jump_frames, f)
        lay = self.layout
        state = StreamState(lay)
        off = state.key_offset
        grid = lay.encoding == GRID
        state.next_key[grid] = 0 if jump.block == 0 else jump.block + 2
        state.first_key[grid] = state.next_key[grid]
        for j, first in jump.first.items():
            n = jump.times[j].shape[0]
            state.key_time[off[j] + first : off[j] + first + n] = jump.times[j]
            state.key_fields[off[j] + first : off[j] + first + n] = jump.fields[j]
            state.first_key[j], state.next_key[j] = first, first + n
            if j in jump.segment:
                state.mask_left[j], state.seg_bits[j], state.seg_base[j] = jump.segment[j]
                state.cur_seg[j] = int(jump.times[j][-1]) // SEGMENT
        state.run(self._stream_buf, self.stream_bits, jump.bit_offset, jump.block, f + 1, self._where)
        rot, tr, sc = evaluate_window(lay, state.key_time, state.key_fields, state.first_key, state.next_key, x)
        return rot[0], tr[0], sc[0]
