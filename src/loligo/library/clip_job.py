"""What a worker does for one clip: compress it into the library, or check a file already there.

These functions run in Dask worker processes: they take and return plain values (paths as strings, dicts),
never raise for a bad clip (the error becomes the result's one-line ``error``), and write only their own output
file, atomically. The client alone writes the catalogue.
"""

from __future__ import annotations

import time
from pathlib import Path

from loligo.library.tree import Settings


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text if isinstance(exc, OSError | ValueError) else f"{type(exc).__name__}: {text}"


def compress_clip(src: str, dst: str, settings: Settings) -> dict:
    """Compress ``src`` to ``dst`` (atomically), read the file back and measure its error against the source.

    Returns the figures of the catalogue row, or ``{"error": one line}``.
    """
    import loligo
    from loligo.anim.error import measure_error
    from loligo.io import format_of, load_clip, unit_of

    start = time.perf_counter()
    try:
        clip = load_clip(src, unit=settings.unit)
        packed = loligo.compress(clip, error=settings.error_m, shell=settings.shell_m, profile=settings.profile,
                                 source=Path(src).name, source_format=format_of(src),
                                 source_unit=unit_of(src, settings.unit))  # fmt: skip
        Path(dst).parent.mkdir(parents=True, exist_ok=True)
        packed.save(dst)
        written = loligo.CompressedClip.load(dst)
        report = measure_error(clip, written.decompress(), shell=settings.shell_m)
    except Exception as exc:  # noqa: BLE001 - any failure of one clip is that clip's result, never the run's
        return {"error": _one_line(exc), "seconds": time.perf_counter() - start}
    sizes = written.sizes()
    return {
        "raw_bytes": clip.raw_size, "compressed_bytes": sizes["compressed"], "file_bytes": sizes["total"],
        "max_error_m": report.max, "p99_error_m": report.p99, "seconds": time.perf_counter() - start,
        "bones": clip.num_bones, "samples": clip.num_samples, "rate": clip.sample_rate,
        "duration_s": clip.duration, "format": format_of(src),
    }  # fmt: skip


def verify_clip(src: str, lanim: str, settings: Settings, bound_m: float) -> dict:
    """Decode ``lanim`` again and measure it against ``src``: ``{"max_error_m", "p99_error_m", "ok"}`` or
    ``{"error"}`` (a damaged or missing file, a changed or missing source)."""
    import loligo
    from loligo.anim.error import measure_error
    from loligo.io import load_clip

    try:
        decoded = loligo.CompressedClip.load(lanim).decompress()
        report = measure_error(load_clip(src, unit=settings.unit), decoded, shell=settings.shell_m)
    except Exception as exc:  # noqa: BLE001 - reported per file
        return {"error": _one_line(exc)}
    return {"max_error_m": report.max, "p99_error_m": report.p99, "ok": bool(report.max <= bound_m)}


def export_clip(lanim: str, out: str) -> dict:
    """Decode ``lanim`` at its own rate and write it as ``out`` (.npz, .acl.sjson or .bvh, in the source file's
    unit when the file records it), atomically: ``{"bytes"}`` or ``{"error"}``."""
    import loligo
    from loligo.io import save_clip

    try:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        packed = loligo.CompressedClip.load(lanim)
        save_clip(packed.decompress(), out, unit=packed.source_unit or None)
        return {"bytes": Path(out).stat().st_size}
    except Exception as exc:  # noqa: BLE001 - reported per file
        return {"error": _one_line(exc)}
