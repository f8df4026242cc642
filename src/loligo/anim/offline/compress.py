"""``compress``: a clip to a :class:`CompressedClip` under an object-space error bound (or the BitSquid post's
fixed formats), verified by decoding it with the runtime decoder."""

from __future__ import annotations

import numpy as np

from loligo.anim.clip import Clip, TrackKind
from loligo.anim.offline.fitting import fit_bitsquid
from loligo.anim.offline.grid import decode_with_steps, prepare, search
from loligo.anim.offline.objspace import shell_vertices, vertex_errors
from loligo.anim.offline.packing import write_header, write_jumps, write_stream
from loligo.anim.offline.tracks import Constants, EncodedTrack, classify, continuous_rotations, encode_constants, levers
from loligo.anim.runtime.compressed_clip import PROFILES, CompressedClip
from loligo.errors import CompressionError

# The search aims this far under the bound, so that float differences between metric implementations never
# turn a verified clip into one that is over.
TARGET_MARGIN = 0.999
TIGHTEN = 0.98
MAX_TIGHTEN = 40
STALL_RATIO = 0.999
MAX_STALLED = 3
MAX_MAGNITUDE = 1e6


def _per_bone(value: float | np.ndarray, n: int, what: str, positive: bool) -> np.ndarray:
    try:
        arr = np.broadcast_to(np.asarray(value, dtype=np.float64), (n,)).copy()
    except (ValueError, TypeError):
        raise CompressionError(f"the {what} must be one number or one per bone ({n}), not {value}") from None
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0 if positive else arr < 0):
        raise CompressionError(f"the {what} must be {'positive' if positive else 'non-negative'} metres, not {value}")
    return arr


def _check_range(clip: Clip) -> None:
    """Refuse translations and scales the quantizer cannot represent (a wrong unit, most likely)."""
    for values, what, unit in ((clip.translations, "translation", " m"), (clip.scales, "scale", "")):
        far = np.abs(values) > MAX_MAGNITUDE
        if np.any(far):
            s, b, _ = np.argwhere(far)[0]
            raise CompressionError(
                f"bone {clip.skeleton.names[b]!r} has a {what} of {np.abs(values[s, b]).max():g}{unit} at sample {s}: "
                f"the compressor handles magnitudes up to {MAX_MAGNITUDE:g}{unit} (is the unit right?)"
            )


def assemble(
    clip: Clip, kinds: np.ndarray, constants: Constants, tracks: list[EncodedTrack], *, profile: str, threshold: float,
    shell: float, jump_interval: float, source: str, source_format: str = "", source_unit: float = 0.0,
) -> CompressedClip:  # fmt: skip
    """Pack encoded tracks into a :class:`CompressedClip`."""
    header = write_header(clip.skeleton.parents, kinds, constants, tracks)
    stream, nbits, blocks, offsets = write_stream(tracks)
    jumps = write_jumps(tracks, clip.num_samples, clip.sample_rate, jump_interval, blocks, offsets, nbits)
    sk = clip.skeleton
    return CompressedClip(
        profile=profile, sample_rate=clip.sample_rate, num_samples=clip.num_samples, threshold=float(threshold),
        shell=float(shell), jump_interval=float(jump_interval), header=header, stream=stream, stream_bits=nbits,
        jumps=jumps, bone_names=list(sk.names), bind_rotations=sk.bind_rotations.astype(np.float32),
        bind_translations=sk.bind_translations.astype(np.float32), bind_scales=sk.bind_scales.astype(np.float32),
        name=clip.name, source=source, source_format=source_format, source_unit=float(source_unit),
    )  # fmt: skip


def compress(
    clip: Clip, error: float | np.ndarray = 1e-4, shell: float | np.ndarray = 0.03, profile: str = "default",
    jump_interval: float = 1.0, source: str = "", source_format: str = "", source_unit: float = 0.0,
) -> CompressedClip:  # fmt: skip
    """Compress ``clip``.

    ``profile="default"``: no raw sample of any bone has an object-space error (3 vertices at ``shell`` metres
    on the bone's local axes, whole hierarchy) above ``error`` metres; ``error`` and ``shell`` are one distance
    or one per bone ``(B,)``. ``profile="bitsquid"``: the BitSquid post's curve fitting and fixed formats, with
    ``error`` the local-space threshold per track (the object-space error it reaches is whatever the formats
    allow).
    ``jump_interval``: seconds between jump frames. ``source``, ``source_format`` and ``source_unit`` (metres per
    file unit) describe the file the clip came from; they are stored so that decompressing can write that unit back.
    Raises :class:`CompressionError` if it cannot be done.
    """
    if profile not in PROFILES:
        raise CompressionError(f"unknown profile {profile!r}: expected one of {', '.join(PROFILES)}")
    if not (np.isfinite(jump_interval) and jump_interval > 0):
        raise CompressionError(f"the jump interval must be a positive number of seconds, not {jump_interval}")
    _check_range(clip)
    shells = _per_bone(shell, clip.num_bones, "shell distance", positive=False)
    bounds = _per_bone(error, clip.num_bones, "error threshold", positive=True)
    error = float(bounds.min())
    parents = clip.skeleton.parents
    raw_vertices = shell_vertices(clip.rotations, clip.translations, clip.scales, parents, shells)
    pos = raw_vertices[:, :, 0]
    extent = max(float(np.max(pos.max(axis=(0, 1)) - pos.min(axis=(0, 1)))) + float(shells.max()), 1e-3)
    kinds = classify(clip, error, extent)
    # Closed loop needs plain quaternion composition down the hierarchy: only without scale.
    closed_loop = profile == "default" and bool(np.all(kinds[:, 2] == TrackKind.DEFAULT))
    compensated = closed_loop & (kinds[:, 0] == TrackKind.ANIMATED)
    rot_lever, scale_lever = levers(parents, pos, shells, compensated)
    constants = encode_constants(clip, kinds, error, rot_lever, scale_lever)
    rotations = continuous_rotations(clip)
    options = {"profile": profile, "threshold": error, "shell": float(shells.max()), "jump_interval": jump_interval,
               "source": source, "source_format": source_format, "source_unit": source_unit}  # fmt: skip
    if profile == "bitsquid":
        tracks = fit_bitsquid(clip, kinds, rotations, error, shells)
        return assemble(clip, kinds, constants, tracks, **options)

    problem = prepare(
        clip, kinds, constants.values, shells, rotations, raw_vertices, bounds, closed_loop, rot_lever, scale_lever,
        jump_interval,
    )  # fmt: skip
    steps, sparse = search(problem, TARGET_MARGIN)
    best, stalled = np.inf, 0
    for _ in range(MAX_TIGHTEN):
        tracks, _pose = decode_with_steps(problem, steps, sparse)
        compressed = assemble(clip, kinds, constants, tracks, **options)
        decoded = compressed.decompress()
        verts = shell_vertices(decoded.rotations, decoded.translations, decoded.scales, parents, shells)
        worst = (vertex_errors(raw_vertices, verts) / bounds).max()
        if worst <= TARGET_MARGIN:
            return compressed
        # Finer animated tracks that no longer lower the error cannot reach the bound (the rest of the error
        # is in the constant tracks, as down a very deep chain): say so now, not after every round.
        stalled = stalled + 1 if worst >= best * STALL_RATIO else 0
        if stalled >= MAX_STALLED:
            break
        best = min(best, worst)
        steps = steps * TIGHTEN
    raise CompressionError(f"clip {clip.name!r}: could not reach an object-space error of {error:g} m on every bone")
