"""The ``bitsquid`` profile, as the first seed post describes it: per track, start with the end points, split the
interval with the largest local error at its middle sample until every interval is under the threshold; keys
in the post's fixed formats (smallest three 2 + 3 x 10 bits, Vector3 16 bits over -10..10 m, 16-bit time).

The local error is the BitSquid post's per-track measure, in metres: for rotations the largest distance a
vertex at the shell distance moves (``2 shell sin(angle / 2)``), for translations the distance, for scales
the shell distance times the largest component difference. Curves are fitted on the quantized values, so the
threshold holds for what is decoded. Raw data is sampled, so a discontinuity is two keys on adjacent samples.
"""

from __future__ import annotations

import heapq

import numpy as np
from numba import njit

from loligo.anim.clip import Clip, TrackKind
from loligo.anim.offline.quantize import bitsquid_vector_encode, smallest_three_encode
from loligo.anim.offline.tracks import EncodedTrack, sub_track_name
from loligo.anim.runtime.formats import (
    BITSQUID_QUAT_BITS,
    BITSQUID_TIME_BITS,
    bitsquid_vector_decode,
    smallest_three_decode,
)
from loligo.anim.runtime.hermite import hermite4
from loligo.anim.runtime.layout import BITSQUID
from loligo.errors import CompressionError

# What `midpoint_fit` measures at a sample: the post's local errors, or the largest component difference.
LOCAL_ROTATION, LOCAL_TRANSLATION, LOCAL_SCALE, COMPONENTS = 0, 1, 2, 3


@njit(nogil=True, cache=True)
def _interval_error(times, raw, decoded, prv, nxt, a, kind, rotation, shell):
    b = nxt[a]
    out = np.empty(decoded.shape[1])
    worst = 0.0
    for s in range(a + 1, b):
        hermite4(times, decoded, prv[a], a, b, nxt[b], times[s], rotation, out)
        if rotation:
            out /= np.sqrt(np.sum(out * out))
        if kind == LOCAL_ROTATION:
            d = abs(np.sum(out * raw[s]))
            e = 2.0 * shell * np.sqrt(max(0.0, 1.0 - min(d, 1.0) ** 2))
        elif kind == LOCAL_TRANSLATION:
            e = np.sqrt(np.sum((out - raw[s]) ** 2))
        elif kind == LOCAL_SCALE:
            e = shell * np.max(np.abs(out - raw[s]))
        else:
            e = np.max(np.abs(out - raw[s]))
        worst = max(worst, e)
    return worst


@njit(nogil=True, cache=True)
def midpoint_fit(
    raw: np.ndarray, decoded: np.ndarray, kind: int, rotation: bool, shell: float, threshold: float
) -> np.ndarray:
    """Sample indices of the keys: ``raw (S, C)`` values, ``decoded (S, C)`` what each sample decodes to as a key
    (rotations: unit quaternions, evaluated as the runtime does and normalised); ``kind`` says what the error is
    (``LOCAL_*`` in metres at ``shell``, or ``COMPONENTS``). Splits until every interval is under ``threshold``."""
    n = raw.shape[0]
    times = np.arange(n).astype(np.float64)
    prv = np.full(n, -1)
    nxt = np.full(n, -1)
    version = np.zeros(n, dtype=np.int64)
    nxt[0] = n - 1
    prv[n - 1] = 0
    # A max-heap of intervals by error (negated); an entry is stale once its interval's version moved on.
    heap = [(-_interval_error(times, raw, decoded, prv, nxt, 0, kind, rotation, shell), 0, 0)]
    count = 2
    while heap:
        neg, a, ver = heapq.heappop(heap)
        if ver != version[a]:
            continue
        if -neg <= threshold:
            break
        b = nxt[a]
        m = (a + b) // 2
        nxt[a], prv[m], nxt[m], prv[b] = m, a, b, m
        count += 1
        # The new point changes the tangents of its neighbours: every interval whose window holds it.
        for c in (prv[a], a, m, b):
            if c >= 0 and c != n - 1:
                version[c] += 1
                e = _interval_error(times, raw, decoded, prv, nxt, c, kind, rotation, shell)
                heapq.heappush(heap, (-e, c, version[c]))
    keys = np.empty(count, dtype=np.int64)
    k, i = 0, 0
    while True:
        keys[i] = k
        i += 1
        if k == n - 1:
            break
        k = nxt[k]
    return keys


def fit_bitsquid(clip: Clip, kinds: np.ndarray, rotations: np.ndarray, threshold: float, shell: np.ndarray) -> list[
        EncodedTrack]:  # fmt: skip
    """Fit and quantize every animated track of ``clip`` (``rotations``: its continuous rotations)."""
    if clip.num_samples > 1 << BITSQUID_TIME_BITS:
        raise CompressionError(
            f"clip {clip.name!r} has {clip.num_samples} samples: the bitsquid profile's 16-bit times hold at most "
            f"{1 << BITSQUID_TIME_BITS}"
        )
    tracks = []
    for b, s in np.argwhere(kinds == TrackKind.ANIMATED):
        raw = (rotations, clip.translations, clip.scales)[s][:, b]
        if s == 0:
            fields = smallest_three_encode(raw, BITSQUID_QUAT_BITS)
            decoded = smallest_three_decode(fields, BITSQUID_QUAT_BITS)
        else:
            fields = bitsquid_vector_encode(raw, sub_track_name(clip, int(b), int(s)))
            decoded = bitsquid_vector_decode(fields)
        keys = midpoint_fit(np.ascontiguousarray(raw), decoded, int(s), s == 0, float(shell[b]), float(threshold))
        tracks.append(EncodedTrack(int(b), int(s), BITSQUID, fields[keys], times=keys))
    return tracks
