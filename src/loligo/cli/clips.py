"""``loligo inspect``, ``loligo convert`` and ``loligo diff``: look at clips, change their format, compare them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text
from rich.tree import Tree

from loligo.anim.clip import SUB_TRACKS, Clip, TrackKind
from loligo.anim.error import COMPOSITIONS, measure_error
from loligo.anim.scalar_tracks import ScalarTrackSet
from loligo.cli.apps import app
from loligo.cli.output import json_text, plain_console
from loligo.errors import LoligoError
from loligo.io import DEFAULT_UNITS, format_of, load_clip, load_clips, save_clip
from loligo.io.units import parse_length, parse_unit

TREE_LEVELS = 16  # 4 columns a level: deeper would not fit an 80-column terminal beside the names
UNIT_HELP = "File unit: a name (m, cm, mm, in, ft) or metres per file unit (0.056444). Default: the format's own."


def _unit_for(path: Path, unit: str | None) -> float:
    return DEFAULT_UNITS[format_of(path)] if unit is None else parse_unit(unit)


def clip_height(clip: Clip) -> float:
    """Highest minus lowest joint over the whole clip along y, metres.

    y is up in glTF (by its specification), in BVH by convention and in the shared ACL clips; guessing the up
    axis from the motion fails on clips that travel or lie down.
    """
    y = clip.positions()[..., 1]
    return float(y.max() - y.min())


def _clip_summary(clip: Clip, unit: float) -> dict:
    height = clip_height(clip)
    sk = clip.skeleton
    return {
        "name": clip.name,
        "sample_rate_hz": clip.sample_rate,
        "duration_s": clip.duration,
        "samples": clip.num_samples,
        "bones": clip.num_bones,
        "roots": int(np.count_nonzero(sk.parents < 0)),
        "raw_size_bytes": clip.raw_size,
        "height_m": height,
        "height_file_units": height / unit,
        "unit_m": unit,
        "sub_tracks": clip.classify_tracks().counts(),
        "skeleton": [
            {"name": n, "parent": sk.names[p] if p >= 0 else None} for n, p in zip(sk.names, sk.parents, strict=True)
        ],
    }


def _track_set_summary(tracks: ScalarTrackSet) -> dict:
    return {
        "name": tracks.name,
        "sample_rate_hz": tracks.sample_rate,
        "duration_s": tracks.duration,
        "samples": tracks.num_samples,
        "raw_size_bytes": tracks.raw_size,
        "constant_tracks": tracks.count_constant(),
        "tracks": [
            {
                "name": t.name,
                "type": t.type,
                "precision": t.precision,
                "constant": bool(np.all(t.samples == t.samples[:1])),
                **t.settings,
            }
            for t in tracks.tracks
        ],
    }


def _skeleton_tree(clip: Clip) -> Tree:
    """The hierarchy down to TREE_LEVELS levels; deeper bones are counted on the last level shown (a deep chain
    drawn whole would print indentation quadratic in its depth)."""
    sk = clip.skeleton
    depths = sk.depths()
    tree = Tree(Text.assemble(("skeleton", "bold"), f" ({sk.num_bones} bones)"))
    nodes: dict[int, Tree] = {}
    anchor_of: dict[int, int] = {}  # a bone not drawn -> the drawn bone on the last level above it
    hidden: dict[int, int] = {}  # a drawn bone -> how many bones below it are not drawn
    for i, (name, parent) in enumerate(zip(sk.names, sk.parents, strict=True)):
        if depths[i] < TREE_LEVELS:
            nodes[i] = (nodes[parent] if parent >= 0 else tree).add(Text.assemble(name, (f" #{i}", "dim")))
        else:
            anchor = parent if parent in nodes else anchor_of[parent]
            anchor_of[i] = anchor
            hidden[anchor] = hidden.get(anchor, 0) + 1
    for anchor, count in hidden.items():
        nodes[anchor].add(Text(f"... {count} more bones below", style="dim"))
    return tree


def _print_clip(console: Console, path: Path, fmt: str, summary: dict, clip: Clip, tree: bool) -> None:
    head = Table.grid(padding=(0, 2))
    head.add_row(Text("clip", style="bold"), f"{summary['name']!r} ({path.name}, {fmt})")
    head.add_row("sample rate", f"{summary['sample_rate_hz']:g} Hz")
    head.add_row("duration", f"{summary['duration_s']:.4g} s")
    head.add_row("samples", str(summary["samples"]))
    head.add_row("bones", f"{summary['bones']} ({summary['roots']} root{'s' if summary['roots'] > 1 else ''})")
    head.add_row("raw size", f"{summary['raw_size_bytes']:,} bytes")
    head.add_row(
        "height",
        f"{summary['height_file_units']:.4g} file units = {summary['height_m']:.4g} m (unit {summary['unit_m']:g} m)",
    )
    console.print(head)
    kinds = Table("sub-tracks", *(k.name.lower() for k in TrackKind), box=None, padding=(0, 2))
    for sub in SUB_TRACKS:
        kinds.add_row(sub, *(str(summary["sub_tracks"][sub][k.name.lower()]) for k in TrackKind))
    console.print(kinds)
    if tree:
        console.print(_skeleton_tree(clip))


def _print_track_set(console: Console, path: Path, summary: dict) -> None:
    head = Table.grid(padding=(0, 2))
    head.add_row(Text("track list", style="bold"), f"{summary['name']!r} ({path.name}, acl)")
    head.add_row("sample rate", f"{summary['sample_rate_hz']:g} Hz")
    head.add_row("duration", f"{summary['duration_s']:.4g} s")
    head.add_row("samples", str(summary["samples"]))
    head.add_row("tracks", f"{len(summary['tracks'])} ({summary['constant_tracks']} constant)")
    head.add_row("raw size", f"{summary['raw_size_bytes']:,} bytes")
    console.print(head)
    table = Table("#", "name", "type", "precision", "constant", box=None, padding=(0, 2))
    for i, t in enumerate(summary["tracks"]):
        precision = "" if t["precision"] is None else f"{t['precision']:g}"
        table.add_row(str(i), t["name"], t["type"], precision, "yes" if t["constant"] else "")
    console.print(table)


@app.command("inspect")
def inspect(
    file: Path = typer.Argument(..., help="A clip file: .bvh, .gltf, .glb, .acl.sjson (clip or track list) or .npz."),
    unit: str | None = typer.Option(None, "--unit", help=UNIT_HELP),
    rate: float | None = typer.Option(
        None, "--rate", min=0.001, help="Hz to resample keyframed glTF clips at (default 30)."
    ),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object instead of tables."),
    tree: bool = typer.Option(True, "--tree/--no-tree", help="Show the skeleton hierarchy."),
) -> None:
    """Skeleton tree, sample rate, duration, samples, raw size, height, and default/constant/animated sub-tracks."""
    fmt = format_of(file)
    scale = _unit_for(file, unit)
    if fmt == "acl":
        from loligo.io.acl import read_acl

        items = [read_acl(file, unit=scale)]
    else:
        items = load_clips(file, unit=scale, rate=rate)
    summaries = [_track_set_summary(x) if isinstance(x, ScalarTrackSet) else _clip_summary(x, scale) for x in items]
    if as_json:
        key = "track_lists" if isinstance(items[0], ScalarTrackSet) else "clips"
        typer.echo(json_text({"file": str(file), "format": fmt, key: summaries}, indent=2))
        return
    console = plain_console()
    for i, (item, summary) in enumerate(zip(items, summaries, strict=True)):
        if isinstance(item, ScalarTrackSet):
            _print_track_set(console, file, summary)
        else:
            # The clips of one glTF file share their skeleton: draw it once.
            _print_clip(console, file, fmt, summary, item, tree and i == 0)


@app.command("convert")
def convert(
    source: Path = typer.Argument(..., help="The clip to read (.bvh, .gltf, .glb, .acl.sjson, .npz)."),
    target: Path = typer.Argument(..., help="The file to write (.bvh, .acl.sjson, .npz); written whole or not at all."),
    unit: str | None = typer.Option(None, "--unit", help="Unit of the input file. " + UNIT_HELP),
    out_unit: str | None = typer.Option(None, "--out-unit", help="Unit of the output file. " + UNIT_HELP),
    rate: float | None = typer.Option(
        None, "--rate", min=0.001, help="Hz to resample keyframed glTF clips at (default 30)."
    ),
    clip_index: int = typer.Option(0, "--clip", min=0, help="Which animation of a glTF file (0: the first)."),
) -> None:
    """Convert a clip between the formats; prints what was written."""
    clips = load_clips(source, unit=_unit_for(source, unit), rate=rate)
    if clip_index >= len(clips):
        raise LoligoError(f"{source}: has {len(clips)} animation(s), no --clip {clip_index}")
    clip = clips[clip_index]
    try:
        save_clip(clip, target, unit=_unit_for(target, out_unit))
    except OSError as exc:
        raise LoligoError(f"{target}: cannot write: {exc.strerror or exc}") from None
    typer.echo(f"wrote {target}: {clip.num_bones} bones, {clip.num_samples} samples at {clip.sample_rate:g} Hz")


@app.command("diff")
def diff(
    reference: Path = typer.Argument(..., help="The reference (raw) clip."),
    candidate: Path = typer.Argument(..., help="The clip to measure against it (same bones; any rate)."),
    shell: str = typer.Option(
        "3cm", "--shell", help="Virtual vertex distance from each bone, e.g. 3cm or 0.03m (bare number: cm)."
    ),
    unit: str | None = typer.Option(None, "--unit", help="Unit of both files. " + UNIT_HELP),
    candidate_unit: str | None = typer.Option(None, "--candidate-unit", help="Unit of the candidate if it differs."),
    composition: str = typer.Option(
        "matrix",
        "--composition",
        help=f"How the hierarchy composes: {' or '.join(COMPOSITIONS)}; matrix is affine, qvv is ACL's own way.",
    ),
    local: bool = typer.Option(
        False, "--local", help="Also show local-space errors per bone (rotation, translation, scale)."
    ),
    top: int = typer.Option(0, "--top", min=0, help="Show only the N worst bones (0: all)."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object (metres, seconds, radians)."),
) -> None:
    """Object-space error of CANDIDATE against REFERENCE (ACL's metric): max, 99th percentile, mean, worst bones."""
    ref = load_clip(reference, unit=_unit_for(reference, unit))
    cand = load_clip(candidate, unit=_unit_for(candidate, candidate_unit or unit))
    report = measure_error(
        ref, cand, shell=parse_length(shell, default_unit="cm"), local=local, composition=composition
    )
    if as_json:
        summary = report.to_dict()
        summary.update(
            reference=str(reference), candidate=str(candidate), shell_m=float(report.shell[0]), composition=composition
        )
        if top:
            summary["bones"] = summary["bones"][:top]
        typer.echo(json_text(summary, indent=2))
        return
    console = plain_console()
    head = Table.grid(padding=(0, 2))
    head.add_row(
        Text("error", style="bold"),
        f"{candidate.name} against {reference.name}: {ref.num_bones} bones, {ref.num_samples} samples",
    )
    head.add_row("shell", f"{report.shell[0] * 100:g} cm, {composition} composition")
    head.add_row(
        "max",
        f"{report.max * 100:.6g} cm ({report.worst_bone_name} at {report.worst_time:.4f} s, sample {report.worst_sample})",
    )
    head.add_row("p99", f"{report.p99 * 100:.6g} cm")
    head.add_row("mean", f"{report.mean * 100:.6g} cm")
    console.print(head)
    columns = ["#", "bone", "max error (cm)"] + (["rotation (deg)", "translation (cm)", "scale"] if local else [])
    table = Table(*columns, box=None, padding=(0, 2))
    bones = report.bones_worst_first()
    for index, name, error in bones[:top] if top else bones:
        row = [str(index), name, f"{error * 100:.6g}"]
        if report.local is not None:
            row += [
                f"{np.degrees(report.local.rotation[index]):.6g}",
                f"{report.local.translation[index] * 100:.6g}",
                f"{report.local.scale[index]:.3g}",
            ]
        table.add_row(*row)
    console.print(table)
