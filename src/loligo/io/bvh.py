"""BVH (Biovision hierarchy) motion capture files: read into a :class:`Clip`, write a clip back.

Reading: one bone per ``ROOT``/``JOINT`` in file order (depth first, so parents come first). ``End Site``
blocks are not bones by default, the convention of ACL's own BVH conversion (01_01 has 31 joints, 7 end
sites, 31 bones in ACL); ``end_sites=True`` keeps them as leaf bones named ``<parent>_end``. A joint's local
translation is its ``OFFSET`` except for the components it has position channels for, whose values replace
the offset. Rotation channels are intrinsic Euler angles in degrees, composed in the order written
(``Zrotation Xrotation Yrotation`` is ``Rz @ Rx @ Ry``). Any number of distinct channels from 0 to 6 is
accepted on any joint.

Writing: every bone becomes a joint with ``Zrotation Yrotation Xrotation`` channels; roots and bones whose
translation changes over the clip also get ``Xposition Yposition Zposition``, the others carry their
constant translation as ``OFFSET``. Numbers are written with ``repr`` precision, so reading the file back
gives the same poses to rounding.
"""

from __future__ import annotations

import bisect
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from loligo.anim.clip import SUB_TRACKS, Clip, TrackKind
from loligo.anim.limits import check_clip_size, check_sample_rate
from loligo.anim.skeleton import Skeleton
from loligo.errors import FormatError
from loligo.io.atomic import atomic_write
from loligo.io.text_numbers import parse_count, parse_float
from loligo.math.quat import quat_from_euler, quat_to_euler

CHANNEL_NAMES = ("Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation")
_CHANNEL_BY_UPPER = {c.upper(): c for c in CHANNEL_NAMES}
WRITE_ROTATION_ORDER = "ZYX"

# A rate within this relative distance of a whole number of Hz is that number: files store the frame time
# with 5-7 digits (0.0083333 s is 120 Hz, not 120.0005 Hz).
_RATE_SNAP = 1e-4
# Below this (metres) a translation counts as constant and is written as OFFSET; far under the round trip error.
_CONSTANT_TRANSLATION_TOL = 1e-9
_SCALE_TOL = 1e-6
# Frames beyond this are refused as text already; what a clip may hold is checked against the bone-sample limit.
_MAX_FRAMES = 10**15


@dataclass
class _Node:
    name: str
    parent: int
    offset: np.ndarray
    channels: list[str] = field(default_factory=list)


class _Tokens:
    """Whitespace-separated tokens of the hierarchy, each with the line and column it starts at."""

    def __init__(self, text: str, source: str, first_line: int = 1) -> None:
        self.source = source
        self.items = [(m.group(), m.start()) for m in re.finditer(r"\S+", text)]
        self.line_starts = [0] + [m.end() for m in re.finditer(r"\n", text)]
        self.first_line = first_line
        self.pos = 0
        self.end_where = self._where(len(text))

    def _where(self, offset: int) -> str:
        line = bisect.bisect_right(self.line_starts, offset) - 1
        return f"line {line + self.first_line}, column {offset - self.line_starts[line] + 1}"

    def where(self) -> str:
        """Place of the next token (or the end of the text)."""
        if self.pos < len(self.items):
            return self._where(self.items[self.pos][1])
        return self.end_where

    def error(self, msg: str) -> FormatError:
        return FormatError(msg, source=self.source, where=self.where())

    def peek(self) -> str | None:
        return self.items[self.pos][0] if self.pos < len(self.items) else None

    def next(self, expected: str) -> str:
        if self.pos >= len(self.items):
            raise self.error(f"file ends early: expected {expected}")
        tok = self.items[self.pos][0]
        self.pos += 1
        return tok

    def keyword(self, word: str) -> None:
        where = self.where()
        tok = self.next(f"{word!r}")
        if tok.upper() != word.upper():
            raise FormatError(f"expected {word!r}, found {tok!r}", source=self.source, where=where)

    def number(self, what: str) -> float:
        where = self.where()
        return parse_float(self.next(what), what, self.source, where)

    def integer(self, what: str, maximum: int) -> int:
        where = self.where()
        return parse_count(self.next(what), what, maximum, self.source, where)


def _parse_offset(tokens: _Tokens) -> np.ndarray:
    tokens.keyword("OFFSET")
    return np.array([tokens.number(f"the {axis} offset (a number)") for axis in "xyz"])


def _parse_channels(tokens: _Tokens) -> list[str]:
    tokens.keyword("CHANNELS")
    count_where = tokens.where()
    count = tokens.integer("the number of channels (0 to 6)", maximum=10**9)
    if count > 6:
        raise FormatError(f"a joint has at most 6 channels, not {count}", source=tokens.source, where=count_where)
    channels: list[str] = []
    for _ in range(count):
        where = tokens.where()
        tok = tokens.next(f"{count} channel names")
        name = _CHANNEL_BY_UPPER.get(tok.upper())
        if name is None:
            raise FormatError(
                f"unknown channel {tok!r} (CHANNELS says {count}): expected one of {', '.join(CHANNEL_NAMES)}",
                source=tokens.source,
                where=where,
            )
        if name in channels:
            raise FormatError(f"channel {name} appears twice on one joint", source=tokens.source, where=where)
        channels.append(name)
    return channels


def _parse_hierarchy(tokens: _Tokens, end_sites: bool) -> list[_Node]:
    """Joints depth first (parents before children) from ``HIERARCHY`` up to, not including, ``MOTION``."""
    tokens.keyword("HIERARCHY")
    nodes: list[_Node] = []
    names: set[str] = set()
    # Stack of open joint blocks: index of the joint, or -1 for an End Site block.
    stack: list[int] = []
    while True:
        where = tokens.where()
        tok = tokens.peek()
        upper = tok.upper() if tok is not None else None
        if upper in ("ROOT", "JOINT"):
            tokens.next(upper)
            if (upper == "ROOT") != (not stack):
                raise FormatError(
                    "ROOT must be at the top level" if stack else "JOINT must be inside a ROOT or JOINT block",
                    source=tokens.source,
                    where=where,
                )
            if stack and stack[-1] < 0:
                raise FormatError("an End Site cannot have children", source=tokens.source, where=where)
            name_where = tokens.where()
            name = tokens.next("a joint name")
            if name in names:
                raise FormatError(f"joint name {name!r} appears twice", source=tokens.source, where=name_where)
            if name in ("{", "}"):
                raise FormatError(f"expected a joint name, found {name!r}", source=tokens.source, where=name_where)
            tokens.keyword("{")
            offset = _parse_offset(tokens)
            channels = _parse_channels(tokens)
            names.add(name)
            nodes.append(_Node(name, stack[-1] if stack else -1, offset, channels))
            stack.append(len(nodes) - 1)
        elif upper == "END":
            tokens.next("End")
            if not stack or stack[-1] < 0:
                raise FormatError("End Site must be inside a JOINT block", source=tokens.source, where=where)
            tokens.keyword("Site")
            tokens.keyword("{")
            offset = _parse_offset(tokens)
            if end_sites:
                nodes.append(_Node("", stack[-1], offset))  # named once every joint name is known
            stack.append(-1)
        elif tok == "}":
            tokens.next("}")
            if not stack:
                raise FormatError("'}' without a matching '{'", source=tokens.source, where=where)
            stack.pop()
        elif upper == "MOTION" or tok is None:
            if stack:
                raise tokens.error(f"expected '}}' to close {len(stack)} open block(s) before {tok or 'the end'}")
            if not nodes:
                raise tokens.error("expected ROOT: the hierarchy has no joints")
            if tok is None:
                raise tokens.error("file ends early: expected MOTION")
            _name_end_sites(nodes, names)
            return nodes
        else:
            expected = "JOINT, End Site or '}'" if stack else "ROOT or MOTION"
            raise FormatError(f"expected {expected}, found {tok!r}", source=tokens.source, where=where)


def _name_end_sites(nodes: list[_Node], names: set[str]) -> None:
    """Name each end site ``<parent>_end`` (``_end2``, ... when a joint or another end site has the name)."""
    for node in nodes:
        if not node.name:
            base = f"{nodes[node.parent].name}_end"
            node.name, k = base, 1
            while node.name in names:
                k += 1
                node.name = f"{base}{k}"
            names.add(node.name)


def _snap_rate(frame_time: float) -> float:
    rate = 1.0 / frame_time
    whole = round(rate)
    return float(whole) if whole > 0 and abs(rate - whole) <= _RATE_SNAP * rate else rate


def _parse_motion_header(lines: list[str], first: int, source: str) -> tuple[int, float, int]:
    """``Frames:`` and ``Frame Time:`` from the lines after MOTION; returns (frames, frame time, next line)."""
    found: list[tuple[str, str]] = []
    i = first
    for label, pattern, what in (
        ("Frames", r"frames\s*:\s*(\S*)\s*$", "the number of frames"),
        ("Frame Time", r"frame\s+time\s*:\s*(\S*)\s*$", "the frame time in seconds"),
    ):
        while i < len(lines) and not lines[i].strip():
            i += 1
        where = f"line {i + 1}"
        if i >= len(lines):
            raise FormatError(f"file ends early: expected '{label}: <{what}>'", source=source, where=where)
        m = re.match(pattern, lines[i].strip(), flags=re.IGNORECASE)
        if m is None:
            raise FormatError(
                f"expected '{label}: <{what}>', found {lines[i].strip()[:40]!r}", source=source, where=where
            )
        found.append((m.group(1), where))
        i += 1
    (frames_text, frames_where), (time_text, time_where) = found
    frames = parse_count(frames_text, "a number of frames of 1 or more", _MAX_FRAMES, source, frames_where)
    if frames < 1:
        raise FormatError(f"expected a number of frames of 1 or more, found {frames_text!r}", source, frames_where)
    frame_time = parse_float(time_text, "a positive frame time in seconds", source, time_where)
    if not frame_time > 0.0:
        raise FormatError(f"expected a positive frame time in seconds, found {time_text!r}", source, time_where)
    with np.errstate(over="ignore"):
        check_sample_rate(1.0 / frame_time, source, time_where)
    return frames, frame_time, i


def _parse_frames(lines: list[str], first: int, frames: int, num_channels: int, source: str) -> np.ndarray:
    """Values ``(frames, num_channels)`` from the frame lines starting at index ``first``."""
    numbered = [(i, line) for i, line in enumerate(lines[first:], start=first) if line.strip()]
    if num_channels == 0:
        if numbered:
            raise FormatError(
                "the hierarchy has no channels, so frame lines must be empty",
                source=source,
                where=f"line {numbered[0][0] + 1}",
            )
        return np.zeros((frames, 0))
    if len(numbered) < frames:
        raise FormatError(
            f"file ends early: Frames says {frames} but only {len(numbered)} frame lines follow",
            source=source,
            where=f"line {numbered[-1][0] + 1 if numbered else first}",
        )
    if len(numbered) > frames:
        raise FormatError(
            f"more frame lines than Frames says ({frames})", source=source, where=f"line {numbered[frames][0] + 1}"
        )
    rows = [line.split() for _, line in numbered]
    for f, ((i, _), row) in enumerate(zip(numbered, rows, strict=True)):
        if len(row) != num_channels:
            raise FormatError(
                f"frame {f} has {len(row)} values, expected {num_channels} (one per channel)",
                source=source,
                where=f"line {i + 1}",
            )
    flat = [tok for row in rows for tok in row]
    try:
        values = np.array(flat, dtype=np.float64).reshape(frames, num_channels)
        bad = None if np.all(np.isfinite(values)) else int(np.flatnonzero(~np.isfinite(values.reshape(-1)))[0])
    except ValueError:
        # Slow path only for the error message: find the first token that is not a number.
        bad = next(k for k, tok in enumerate(flat) if not _is_number(tok))
    if bad is not None:
        f, c = divmod(bad, num_channels)
        i, line = numbered[f]
        column = [m.start() for m in re.finditer(r"\S+", line)][c] + 1
        raise FormatError(
            f"frame {f}, channel {c}: expected a finite number, found {flat[bad]!r}",
            source=source,
            where=f"line {i + 1}, column {column}",
        )
    return values


def _is_number(tok: str) -> bool:
    try:
        float(tok)
    except ValueError:
        return False
    return True


def _decode(data: bytes) -> str:
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        # BVH declares no encoding; joint names written by older tools are often Latin-1.
        return data.decode("latin-1")


def read_bvh(path: str | os.PathLike[str], unit: float, end_sites: bool = False) -> Clip:
    """The clip in a BVH file; ``unit`` is metres per file unit (CMU files: 0.056444, most others 0.01).

    ``end_sites=True`` adds every ``End Site`` as a leaf bone ``<parent>_end`` with its offset as constant
    translation. Raises :class:`FormatError` naming the file and line for malformed input.
    """
    source = str(path)
    try:
        text = _decode(Path(path).read_bytes())
    except OSError as exc:
        raise FormatError(f"cannot read the file: {exc.strerror}", source=source) from None
    lines = text.splitlines()
    motion_line = next((i for i, line in enumerate(lines) if line.strip().upper() == "MOTION"), len(lines))
    tokens = _Tokens("\n".join(lines[: motion_line + 1]), source)
    nodes = _parse_hierarchy(tokens, end_sites)
    if tokens.pos != len(tokens.items) - 1:
        raise tokens.error("expected the frames after MOTION on the next line")
    frames, frame_time, first_frame = _parse_motion_header(lines, motion_line + 1, source)
    # Frame lines must match Frames: when there are channels; without any, only this bounds the clip.
    check_clip_size(frames, len(nodes), source, f"line {first_frame}")
    num_channels = sum(len(n.channels) for n in nodes)
    values = _parse_frames(lines, first_frame, frames, num_channels, source)

    offsets = np.array([n.offset for n in nodes]) * unit
    translations = np.repeat(offsets[None], frames, axis=0)
    rotations = np.zeros((frames, len(nodes), 4))
    rotations[..., 3] = 1.0
    by_order: dict[str, tuple[list[int], list[list[int]]]] = {}
    column = 0
    for b, node in enumerate(nodes):
        rot_columns = []
        order = ""
        for k, channel in enumerate(node.channels):
            axis = "XYZ".index(channel[0])
            if channel.endswith("position"):
                translations[:, b, axis] = values[:, column + k] * unit
            else:
                order += channel[0]
                rot_columns.append(column + k)
        column += len(node.channels)
        if order:
            bones, cols = by_order.setdefault(order, ([], []))
            bones.append(b)
            cols.append(rot_columns)
    for order, (bones, cols) in by_order.items():
        rotations[:, bones] = quat_from_euler(np.deg2rad(values[:, np.array(cols)]), order)

    try:
        skeleton = Skeleton(
            names=[n.name for n in nodes], parents=np.array([n.parent for n in nodes]), bind_translations=offsets
        )
        return Clip(skeleton, _snap_rate(frame_time), rotations, translations, name=Path(path).stem)
    except FormatError as exc:  # values that overflow once scaled to metres
        raise FormatError(exc.msg, source=source) from None


def _depth_first(parents: np.ndarray) -> list[int]:
    children: list[list[int]] = [[] for _ in parents]
    for b, p in enumerate(parents):
        if p >= 0:
            children[p].append(b)
    order: list[int] = []
    stack = [b for b, p in reversed(list(enumerate(parents))) if p < 0]
    while stack:
        b = stack.pop()
        order.append(b)
        stack.extend(reversed(children[b]))
    return order


def _check_writable(clip: Clip, source: str) -> None:
    for name in clip.skeleton.names:
        if not name or re.search(r"\s|[{}]", name):
            raise FormatError(
                f"bone name {name!r} cannot be written to BVH: names must be non-empty, without spaces or braces",
                source=source,
            )
    off = np.abs(clip.scales - 1.0) > _SCALE_TOL
    if np.any(off):
        s, b, _ = np.argwhere(off)[0]
        raise FormatError(
            f"BVH has no scale channels: bone {clip.skeleton.names[b]!r} has scale {tuple(clip.scales[s, b])} "
            f"at sample {s}",
            source=source,
        )


def write_bvh(clip: Clip, path: str | os.PathLike[str], unit: float) -> None:
    """Write ``clip`` as BVH with lengths in file units of ``unit`` metres, atomically.

    Bones are written depth first (the order a reader gets back). Scale other than 1 cannot be stored in
    BVH and raises :class:`FormatError` rather than being dropped.
    """
    source = str(path)
    _check_writable(clip, source)
    skeleton = clip.skeleton
    order = _depth_first(skeleton.parents)
    kinds = clip.classify_tracks(translation_tol=_CONSTANT_TRANSLATION_TOL).kinds
    moving = (kinds[:, SUB_TRACKS.index("translation")] == TrackKind.ANIMATED) | (skeleton.parents < 0)

    euler = np.rad2deg(quat_to_euler(clip.rotations, WRITE_ROTATION_ORDER))
    # Unwrapped so that tools interpolating the channels never spin the long way round at +-180 degrees.
    euler = np.unwrap(euler, period=360.0, axis=0)
    translations = clip.translations / unit
    columns = []
    lines = ["HIERARCHY"]
    rotation_channels = " ".join(f"{axis}rotation" for axis in WRITE_ROTATION_ORDER)
    depth = skeleton.depths()
    closing: list[int] = []
    for b in order:
        while closing and depth[closing[-1]] >= depth[b]:
            lines.append("\t" * int(depth[closing.pop()]) + "}")
        pad = "\t" * int(depth[b])
        lines.append(f"{pad}{'ROOT' if skeleton.parents[b] < 0 else 'JOINT'} {skeleton.names[b]}")
        lines.append(pad + "{")
        offset = skeleton.bind_translations[b] / unit if moving[b] else translations[0, b]
        lines.append(f"{pad}\tOFFSET {' '.join(repr(float(v)) for v in offset)}")
        if moving[b]:
            lines.append(f"{pad}\tCHANNELS 6 Xposition Yposition Zposition {rotation_channels}")
            columns.append(translations[:, b])
        else:
            lines.append(f"{pad}\tCHANNELS 3 {rotation_channels}")
        columns.append(euler[:, b])
        closing.append(b)
    while closing:
        lines.append("\t" * int(depth[closing.pop()]) + "}")
    lines += ["MOTION", f"Frames: {clip.num_samples}", f"Frame Time: {1.0 / clip.sample_rate!r}"]
    values = np.concatenate(columns, axis=1) + 0.0  # + 0.0 turns -0.0 into 0.0
    with atomic_write(path) as f:
        f.write("\n".join(lines) + "\n")
        for row in values.tolist():
            f.write(" ".join(map(repr, row)) + "\n")
