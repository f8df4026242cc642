"""Compressing clip files: every animation of a file (or the one picked) to its own ``.lanim``, with the
figures a user checks (sizes, ratio, error, whether the bound was met, the unit the file was read in)."""

from __future__ import annotations

import time
from dataclasses import dataclass

from loligo.anim.clip import Clip
from loligo.anim.error import measure_error
from loligo.anim.offline.compress import compress
from loligo.anim.runtime.compressed_clip import CompressedClip
from loligo.errors import CompressionError, LoligoError
from loligo.io import FORMATS, format_of, load_clips, pick_clips, unit_of
from loligo.io.outputs import Destination, Input, failure, stem_of
from loligo.io.plausible import height_warning

# What a clip has to miss the asked bound by before it counts as missed: the error is measured in float64
# on decoded float32 data, so the last digits of a bound that was met can differ.
MISS_TOLERANCE = 1.000001


@dataclass(frozen=True)
class CompressOptions:
    """How to compress: ``error`` and ``shell`` in metres, the profile, the input's unit (None: its format's
    default), which animation (None: all; a name or an index) and the sample rate glTF is read at."""

    error: float = 1e-4
    shell: float = 0.03
    profile: str = "default"
    unit: str | float | None = None
    clip: str | None = None
    rate: float | None = None


def _figures(
    clip: Clip, packed: CompressedClip, src: str, out: str, unit: float, seconds: float, opts: CompressOptions
) -> dict:
    report = measure_error(clip, packed.decompress(), shell=opts.shell)
    sizes = packed.sizes()
    return {
        "input": src, "clip": clip.name, "output": out, "profile": opts.profile, "unit_m": unit,
        "bones": clip.num_bones, "samples": clip.num_samples, "raw_bytes": clip.raw_size,
        "compressed_bytes": sizes["compressed"], "file_bytes": sizes["total"],
        "ratio": clip.raw_size / sizes["compressed"], "error_bound_cm": opts.error * 100,
        "max_error_cm": report.max * 100, "p99_error_cm": report.p99 * 100,
        "bound_met": report.max <= opts.error * MISS_TOLERANCE, "seconds": seconds,
    }  # fmt: skip


def compress_file(item: Input, dest: Destination, opts: CompressOptions) -> list[dict]:
    """Compress the animations of ``item.path`` to ``.lanim`` files at ``dest``: one dict of figures per
    animation (see :func:`_figures`), or one ``{"input", "error"}`` if the file could not be done. A dict may
    carry ``warning``: the skeleton's height is implausible for its unit."""
    src = str(item.path)
    try:
        unit = unit_of(src, opts.unit)
        every = load_clips(src, unit=unit, rate=opts.rate)
        clips = pick_clips(every, opts.clip, src)
        outs = dest.paths(item, stem_of(item.path, FORMATS), [c.name for c in clips], ".lanim", len(every) > 1)
        warning = height_warning(clips[0], unit, src)
        results = []
        for clip, out in zip(clips, outs, strict=True):
            start = time.perf_counter()
            packed = compress(clip, error=opts.error, shell=opts.shell, profile=opts.profile,
                              source=item.path.name, source_format=format_of(src), source_unit=unit)  # fmt: skip
            seconds = time.perf_counter() - start
            packed.save(out)
            results.append(_figures(clip, packed, src, str(out), unit, seconds, opts))
    except CompressionError as exc:  # about the clip, so the file is named here
        return [{"input": src, "error": f"{src}: {exc}"}]
    except (LoligoError, OSError) as exc:
        return [failure(src, exc)]
    if warning:
        results[0]["warning"] = warning
    return results
