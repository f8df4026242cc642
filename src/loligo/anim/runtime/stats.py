"""Where the bytes of a compressed clip go: parts, key bits by track type, bits per key, keys per track."""

from __future__ import annotations

import numpy as np

from loligo.anim.clip import SUB_TRACKS
from loligo.anim.runtime.compressed_clip import CompressedClip
from loligo.anim.runtime.layout import ENCODINGS


def _by_track_type(cc: CompressedClip) -> dict[str, dict]:
    lay = cc.layout
    state = cc.decode_keys()
    by_type = {}
    for s, name in enumerate(SUB_TRACKS):
        sel = lay.sub_track == s
        keys = int(lay.n_keys[sel].sum())
        key_bits = int(state.bits_used[sel, 1].sum())
        by_type[name] = {
            "tracks": int(sel.sum()), "keys": keys, "key_bytes": key_bits / 8,
            "segment_record_bytes": int(state.bits_used[sel, 0].sum()) / 8,
            "bits_per_key": key_bits / keys if keys else 0.0,
        }  # fmt: skip
    return by_type


def clip_stats(cc: CompressedClip) -> dict:
    """Every figure ``loligo stats`` shows, as plain JSON values (lengths in cm, as their keys say)."""
    lay = cc.layout
    sizes = cc.sizes()
    keys = lay.n_keys.astype(float)
    kinds = {
        name: {k: int(np.count_nonzero(lay.kinds[:, s] == v)) for k, v in (("default", 0), ("constant", 1),
               ("animated", 2))} for s, name in enumerate(SUB_TRACKS)
    }  # fmt: skip
    return {
        "profile": cc.profile, "bones": len(cc.bone_names), "samples": cc.num_samples,
        "sample_rate": cc.sample_rate, "threshold_cm": cc.threshold * 100, "shell_cm": cc.shell * 100,
        "source": cc.source, "source_format": cc.source_format, "source_unit_m": cc.source_unit or None,
        "bytes": sizes, "header_bits": lay.part_bits, "track_kinds": kinds, "by_track_type": _by_track_type(cc),
        "jump_frames": len(cc.jump_frames) - 1,
        "encodings": {name: int(np.count_nonzero(lay.encoding == i)) for i, name in enumerate(ENCODINGS)},
        "jump_frame_share": sizes["jump_frames"] / sizes["compressed"],
        "keys_per_track": {"mean": float(keys.mean()) if keys.size else 0.0,
                           "min": int(keys.min()) if keys.size else 0, "max": int(keys.max()) if keys.size else 0},
        "keys_per_track_per_second": float(keys.mean() / max(cc.duration, 1e-9)) if keys.size else 0.0,
    }  # fmt: skip
