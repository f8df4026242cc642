"""What the clip viewer's page shows of one clip: the poses of the raw clip and of its compressed version, the
error of every bone at every sample, and where the compressed bytes go.

Poses and errors go to the page as raw little-endian arrays (``float32``, ``uint16``, ``uint32``) that it
wraps in typed arrays; only the small description (names, parents, sizes, figures) is JSON.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from loligo.anim.clip import Clip
from loligo.anim.error import measure_error
from loligo.anim.runtime import CompressedClip
from loligo.errors import FormatError
from loligo.io import FORMATS, format_of, load_clip

LANIM = ".lanim"
DEFAULT_SHELL = 0.03


def is_clip_file(path: Path) -> bool:
    """Whether the viewer can open ``path`` (a clip format loligo reads, or a ``.lanim``)."""
    name = path.name.lower()
    return path.is_file() and (name.endswith(LANIM) or any(name.endswith(ext) for ext in FORMATS))


@dataclass
class ClipView:
    """One clip as the page receives it: ``meta`` (JSON) and named arrays ``buffers``."""

    meta: dict[str, Any]
    buffers: dict[str, np.ndarray] = field(default_factory=dict)

    def add_buffer(self, name: str, values: np.ndarray) -> None:
        self.buffers[name] = np.ascontiguousarray(values)
        self.meta["buffers"][name] = {"dtype": str(self.buffers[name].dtype), "shape": list(values.shape)}

    def buffer_bytes(self, name: str) -> bytes | None:
        """The bytes of buffer ``name``, or None when the clip has no such buffer."""
        values = self.buffers.get(name)
        return None if values is None else values.astype(values.dtype.newbyteorder("<"), copy=False).tobytes()


def positions(clip: Clip) -> np.ndarray:
    """Object-space joint positions ``(S, B, 3)`` as float32 metres."""
    return clip.positions().astype(np.float32)


def _open(path: Path, unit: str | float | None) -> tuple[Clip, CompressedClip | None]:
    """The clip in ``path``; for a ``.lanim`` its decoded clip and the compressed clip itself."""
    if path.name.lower().endswith(LANIM):
        compressed = CompressedClip.load(path)
        return compressed.decompress(), compressed
    return load_clip(path, unit=unit), None


def build_view(
    path: Path,
    compare: Path | None = None,
    error: float | None = None,
    unit: str | float | None = None,
    shell: float = DEFAULT_SHELL,
) -> ClipView:
    """The page's data for ``path``: with ``compare`` (a ``.lanim`` of it) or ``error`` (metres: compress now at
    that bound) a candidate clip, its error and its sizes; a ``.lanim`` alone shows its decoded clip and sizes."""
    from loligo.anim.offline import compress

    reference, compressed = _open(path, unit)
    candidate, label = None, ""
    if compare is not None:
        if not compare.name.lower().endswith(LANIM):
            raise FormatError(f"--compare expects a {LANIM} file", source=str(compare))
        compressed = CompressedClip.load(compare)
        candidate, label = compressed.decompress(), compare.name
    elif error is not None:
        compressed = compress(reference, error=error, shell=shell, source=path.name)
        candidate, label = compressed.decompress(), f"compressed at {error * 100:g} cm"
    view = ClipView(_describe(path, reference))
    view.add_buffer("reference", positions(reference))
    if candidate is not None:
        used_shell = compressed.shell if compare is not None else shell
        report = measure_error(reference, candidate, shell=used_shell)
        # measure_error matches bones by name; the page draws the candidate in the reference's bone order.
        order = [candidate.skeleton.index(n) for n in reference.skeleton.names]
        view.add_buffer("candidate", positions(candidate)[:, order])
        view.add_buffer("errors", report.errors.astype(np.float32))
        view.meta["candidate"] = {"label": label}
        view.meta["error"] = {
            "bound_m": float(compressed.threshold) if compressed.profile == "default" else None,
            "shell_m": float(used_shell),
            "max_m": report.max,
            "p99_m": report.p99,
            "worst_bone": report.worst_bone,
            "worst_sample": report.worst_sample,
        }
    if compressed is not None:
        view.meta["size"] = size_summary(reference, compressed)
    if view.meta["format"] == "gltf":
        _add_skin(view, path, unit, reference, candidate)
    return view


def _add_skin(view: ClipView, path: Path, unit: str | float | None, reference: Clip, candidate: Clip | None) -> None:
    """The glTF file's skinned mesh and its skinning matrices for both clips (the page deforms it)."""
    from loligo.io import DEFAULT_UNITS
    from loligo.io.gltf_skin import read_gltf_skin
    from loligo.io.units import parse_unit

    skin = read_gltf_skin(path, unit=DEFAULT_UNITS["gltf"] if unit is None else parse_unit(unit))
    if skin is None:
        return
    try:
        matrices = {"reference": skin.skinning_matrices(reference)}
        if candidate is not None:
            matrices["candidate"] = skin.skinning_matrices(candidate)
    except FormatError as exc:
        view.meta["skin"] = {"error": exc.msg}
        return
    view.meta["skin"] = {"joints": len(skin.joint_names), "vertices": int(skin.positions.shape[0])}
    view.add_buffer("skin_positions", skin.positions.astype(np.float32))
    view.add_buffer("skin_indices", skin.indices.astype(np.uint32))
    view.add_buffer("skin_joints", skin.vertex_joints.astype(np.uint16))
    view.add_buffer("skin_weights", skin.vertex_weights.astype(np.float32))
    for name, values in matrices.items():
        view.add_buffer(f"skin_{name}", values)


def _describe(path: Path, clip: Clip) -> dict[str, Any]:
    sk = clip.skeleton
    pos = clip.positions()
    return {
        "file": path.name,
        "format": "lanim" if path.name.lower().endswith(LANIM) else format_of(path),
        "name": clip.name,
        "sample_rate": clip.sample_rate,
        "samples": clip.num_samples,
        "duration": clip.duration,
        "bone_names": list(sk.names),
        "parents": [int(p) for p in sk.parents],
        "bounds": {"min": pos.min(axis=(0, 1)).tolist(), "max": pos.max(axis=(0, 1)).tolist()},
        "candidate": None,
        "error": None,
        "size": None,
        "skin": None,
        "buffers": {},
    }


def size_summary(reference: Clip, compressed: CompressedClip) -> dict[str, Any]:
    """Raw against compressed bytes and the compressed bytes by part, as ``loligo stats`` counts them."""
    from loligo.anim.runtime.stats import clip_stats

    stats = clip_stats(compressed)
    parts = [{"part": "header (metadata + track table)", "bytes": stats["bytes"]["header"]}]
    for name, t in stats["by_track_type"].items():
        if t["tracks"]:
            parts.append({"part": f"{name} keys", "bytes": t["key_bytes"]})
            parts.append({"part": f"{name} segment records", "bytes": t["segment_record_bytes"]})
    parts.append({"part": "jump frames", "bytes": stats["bytes"]["jump_frames"]})
    return {
        "raw_bytes": reference.raw_size,
        "compressed_bytes": stats["bytes"]["compressed"],
        "file_bytes": stats["bytes"]["total"],
        "names_bytes": stats["bytes"]["names"],
        "ratio": reference.raw_size / stats["bytes"]["compressed"],
        "profile": stats["profile"],
        "parts": parts,
    }


def folder_clips(folder: Path) -> list[Path]:
    """The clips of ``folder`` the viewer can open, by name."""
    try:
        entries = sorted(os.scandir(folder), key=lambda e: e.name)
    except OSError as exc:
        raise FormatError(f"cannot list the folder: {exc.strerror or exc}", source=str(folder)) from None
    return [Path(e.path) for e in entries if is_clip_file(Path(e.path))]
