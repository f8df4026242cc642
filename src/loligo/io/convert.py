"""Converting clip files: every animation of a file (or the one picked) written in another format and unit.
A ``.lanim`` is decoded, and written in its source file's unit unless another is asked."""

from __future__ import annotations

from dataclasses import dataclass

from loligo.errors import FormatError, LoligoError
from loligo.io import FORMATS, LANIM, WRITABLE, format_of, load_clips, pick_clips, save_clip, unit_of
from loligo.io.outputs import Destination, Input, failure, stem_of
from loligo.io.plausible import height_warning


@dataclass(frozen=True)
class ConvertOptions:
    """``to``: the output suffix for a folder destination (``.bvh``, ``.acl.sjson``, ``.npz``; None: the
    ``.lanim``'s source format where it can be written, else required); ``unit`` / ``out_unit``: of the input
    and of the output (None: the format's own; for a ``.lanim`` its source's); ``clip``: one animation (a name
    or an index; None: all); ``rate``: Hz for glTF and ``.lanim`` (None: 30 Hz / the clip's own)."""

    to: str | None = None
    unit: str | float | None = None
    out_unit: str | float | None = None
    clip: str | None = None
    rate: float | None = None


def _suffix(item: Input, dest: Destination, opts: ConvertOptions, source_format: str) -> str:
    if not dest.is_folder:
        fmt = format_of(dest.path)
        for ext, name in WRITABLE.items():
            if name == fmt:
                return ext
        raise FormatError(f"cannot write {fmt} files: write {', '.join(WRITABLE)}", source=str(dest.path))
    if opts.to is not None:
        return opts.to
    for ext, name in WRITABLE.items():
        if name == source_format:
            return ext
    raise LoligoError(f"{item.path}: which format to write? give --to ({', '.join(WRITABLE)}) or -o FILE")


def convert_file(item: Input, dest: Destination, opts: ConvertOptions) -> list[dict]:
    """Write the animations of ``item.path`` at ``dest``: one dict per file written (input, clip, output, unit,
    bones, samples, rate), or one ``{"input", "error"}``; a dict may carry ``warning`` (implausible height)."""
    src = str(item.path)
    try:
        source_format, source_unit, warning, several = format_of(src), 1.0, None, False
        if source_format == "lanim":
            from loligo.anim.runtime import CompressedClip

            packed = CompressedClip.load(src)
            clips = [packed.decompress(opts.rate)]
            source_format, source_unit = packed.source_format, packed.source_unit or None
        else:
            unit = unit_of(src, opts.unit)
            every = load_clips(src, unit=unit, rate=opts.rate)
            clips, several = pick_clips(every, opts.clip, src), len(every) > 1
            warning, source_unit = height_warning(clips[0], unit, src), unit
        suffix = _suffix(item, dest, opts, source_format)
        outs = dest.paths(item, stem_of(item.path, (*FORMATS, LANIM)), [c.name for c in clips], suffix, several)
        # The source's unit when the output is in the source's format (a .lanim remembers it); else the default.
        same = WRITABLE.get(suffix) == source_format
        results = []
        for clip, out in zip(clips, outs, strict=True):
            out_unit = unit_of(out, opts.out_unit if opts.out_unit is not None or not same else source_unit)
            save_clip(clip, out, unit=out_unit)
            results.append({
                "input": src, "clip": clip.name, "output": str(out), "unit_m": out_unit, "bones": clip.num_bones,
                "samples": clip.num_samples, "sample_rate_hz": clip.sample_rate,
            })  # fmt: skip
    except (LoligoError, OSError) as exc:
        return [failure(src, exc)]
    if warning:
        results[0]["warning"] = warning
    return results
