"""The clips a player plays, as flat tables: the read-only input of every playback job."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from loligo.anim.runtime.bits import padded
from loligo.anim.runtime.compressed_clip import CompressedClip
from loligo.anim.runtime.decode import rest_pose
from loligo.anim.runtime.jumps import SNAPSHOT_KEYS
from loligo.anim.runtime.layout import MAX_FIELDS

WINDOW = 4  # keys kept per track: a power of two (the stream decoder indexes rows with k & (WINDOW - 1))

# Per-track fields of a TrackLayout that the tables concatenate over the clips, with their dtypes.
_TRACK_FIELDS = {
    "encoding": np.int64,
    "n_keys": np.int64,
    "n_fields": np.int64,
    "time_bits": np.int64,
    "field_bits": np.int64,
    "len_bits": np.int64,
    "range_bits": np.int64,
    "qmin": np.int64,
    "step": np.float64,
    "drop_w": np.bool_,
    "bone": np.int64,
    "sub_track": np.int64,
}
_PER_FIELD = ("field_bits", "len_bits", "range_bits", "qmin")  # (T, MAX_FIELDS)


class ClipTables(NamedTuple):
    """Every clip a player plays, as flat arrays. Clip ``c`` owns bytes ``stream_start[c]:stream_start[c+1]``
    of ``stream``, tracks ``track_start[c]:track_start[c+1]``, bones ``bone_start[c]:..`` and jump frames
    ``jump_start[c]:..``; jump frame ``g`` owns snapshot rows ``jump_row[g]`` + local track index."""

    stream: np.ndarray  # uint8, each clip's stream padded for read_bits
    stream_start: np.ndarray
    stream_bits: np.ndarray
    num_samples: np.ndarray
    sample_rate: np.ndarray
    track_start: np.ndarray
    bone_start: np.ndarray
    jump_start: np.ndarray
    encoding: np.ndarray  # per track ...
    n_keys: np.ndarray
    n_fields: np.ndarray
    time_bits: np.ndarray
    field_bits: np.ndarray
    len_bits: np.ndarray
    range_bits: np.ndarray
    qmin: np.ndarray
    step: np.ndarray
    drop_w: np.ndarray
    reference: np.ndarray  # (T, 4), the identity where a track has none
    bone: np.ndarray
    sub_track: np.ndarray
    rest_rotations: np.ndarray  # per bone (float64): default and constant sub-tracks
    rest_translations: np.ndarray
    rest_scales: np.ndarray
    jump_block: np.ndarray  # per jump frame ...
    jump_bit: np.ndarray
    jump_first_sample: np.ndarray
    jump_row: np.ndarray
    snap_first: np.ndarray  # per (jump frame, track) row ...
    snap_count: np.ndarray
    snap_time: np.ndarray
    snap_fields: np.ndarray
    snap_mask: np.ndarray
    snap_seg_bits: np.ndarray
    snap_seg_base: np.ndarray
    window_offset: np.ndarray  # WINDOW * j: where track j's window starts in an instance's key rows


def offsets(sizes) -> np.ndarray:
    """``(len(sizes) + 1,)`` int64 running starts of consecutive runs of ``sizes``."""
    return np.concatenate(([0], np.cumsum(sizes, dtype=np.int64))).astype(np.int64)


def _snapshots(clip: CompressedClip) -> list[tuple[np.ndarray, ...]]:
    """Per jump frame of ``clip``, its per-track snapshot rows (first key, count, times, fields, SPARSE place)."""
    t = clip.layout.num_tracks
    rows = []
    for fr in clip.jump_frames:
        first, count = np.zeros(t, np.int64), np.zeros(t, np.int64)
        times, fields = np.zeros((t, SNAPSHOT_KEYS)), np.zeros((t, SNAPSHOT_KEYS, MAX_FIELDS), np.int64)
        mask, bits, base = np.zeros(t, np.int64), np.zeros((t, MAX_FIELDS), np.int64), np.zeros((t, 4), np.int64)
        for j, f0 in fr.first.items():
            n = fr.times[j].shape[0]
            first[j], count[j] = f0, n
            times[j, :n], fields[j, :n] = fr.times[j], fr.fields[j]
            if j in fr.segment:
                mask[j], bits[j], base[j] = fr.segment[j]
        rows.append((first, count, times, fields, mask, bits, base))
    return rows


def _track_tables(clips: list[CompressedClip]) -> dict[str, np.ndarray]:
    cat = {}
    for k, dtype in _TRACK_FIELDS.items():
        a = np.concatenate([getattr(c.layout, k) for c in clips]).astype(dtype)
        cat[k] = a.reshape(-1, MAX_FIELDS) if k in _PER_FIELD else a
    refs = [np.array([[0.0, 0.0, 0.0, 1.0] if r is None else r for r in c.layout.reference]).reshape(-1, 4)
            for c in clips]  # fmt: skip
    cat["reference"] = np.concatenate(refs).astype(np.float64)
    return cat


def _jump_tables(clips: list[CompressedClip]) -> dict[str, np.ndarray]:
    frames = [fr for c in clips for fr in c.jump_frames]
    rows = [len(c.jump_frames) * [c.layout.num_tracks] for c in clips]
    snap = [np.concatenate(parts) for parts in zip(*[s for c in clips for s in _snapshots(c)], strict=True)]
    names = ("snap_first", "snap_count", "snap_time", "snap_fields", "snap_mask", "snap_seg_bits", "snap_seg_base")
    return {
        "jump_block": np.array([fr.block for fr in frames], np.int64),
        "jump_bit": np.array([fr.bit_offset for fr in frames], np.int64),
        "jump_first_sample": np.array([fr.first_sample for fr in frames], np.int64),
        "jump_row": offsets([n for r in rows for n in r])[:-1],
        **dict(zip(names, snap, strict=True)),
    }


def build_tables(clips: list[CompressedClip]) -> ClipTables:
    """The flat tables of ``clips`` (their order gives the clip indices)."""
    if not clips:
        raise ValueError("a player needs at least one clip")
    streams = [padded(c.stream) for c in clips]
    rests = [tuple(a[0] for a in rest_pose(c.layout, 1)) for c in clips]
    max_tracks = max(c.layout.num_tracks for c in clips)
    return ClipTables(
        stream=np.concatenate(streams),
        stream_start=offsets([len(s) for s in streams]),
        stream_bits=np.array([c.stream_bits for c in clips], np.int64),
        num_samples=np.array([c.num_samples for c in clips], np.int64),
        sample_rate=np.array([c.sample_rate for c in clips], np.float64),
        track_start=offsets([c.layout.num_tracks for c in clips]),
        bone_start=offsets([c.layout.parents.shape[0] for c in clips]),
        jump_start=offsets([len(c.jump_frames) for c in clips]),
        rest_rotations=np.concatenate([r[0] for r in rests]),
        rest_translations=np.concatenate([r[1] for r in rests]),
        rest_scales=np.concatenate([r[2] for r in rests]),
        window_offset=np.arange(max_tracks + 1, dtype=np.int64) * WINDOW,
        **_track_tables(clips),
        **_jump_tables(clips),
    )
