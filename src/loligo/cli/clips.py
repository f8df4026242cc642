"""``loligo inspect`` and ``loligo diff``: look at clips (``.lanim`` too, decoded on the fly), compare them."""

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
from loligo.cli.batch import report_problems
from loligo.cli.output import json_text, plain_console
from loligo.io import format_of, load_clip, load_clips, unit_of
from loligo.io.plausible import clip_height, height_warning
from loligo.io.units import LENGTH_HELP, UNIT_HELP, describe_unit, parse_length

TREE_LEVELS = 16  # 4 columns a level: deeper would not fit an 80-column terminal beside the names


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
        f"{summary['height_file_units']:.4g} file units = {summary['height_m']:.4g} m "
        f"(unit {describe_unit(summary['unit_m'])})",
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
    file: Path = typer.Argument(
        ..., help="A clip file: .bvh, .gltf, .glb, .acl.sjson (clip or track list), .npz or .lanim (decoded)."
    ),
    unit: str | None = typer.Option(None, "--unit", help=UNIT_HELP),
    rate: float | None = typer.Option(
        None, "--rate", min=0.001, help="Hz to resample keyframed glTF clips at (default 30)."
    ),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object instead of tables."),
    tree: bool = typer.Option(True, "--tree/--no-tree", help="Show the skeleton hierarchy."),
) -> None:
    """Skeleton tree, sample rate, duration, samples, raw size, height, and default/constant/animated sub-tracks."""
    fmt = format_of(file)
    scale = unit_of(file, unit)
    if fmt == "acl":
        from loligo.io.acl import read_acl

        items = [read_acl(file, unit=scale)]
    else:
        items = load_clips(file, unit=scale, rate=rate)
    if isinstance(items[0], Clip) and fmt != "lanim":  # a .lanim was checked when it was compressed
        report_problems([{"warning": w} for w in [height_warning(items[0], scale, str(file))] if w])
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


@app.command("diff")
def diff(
    reference: Path = typer.Argument(..., help="The reference (raw) clip."),
    candidate: Path = typer.Argument(..., help="The clip to measure against it (same bones; any rate)."),
    shell: str = typer.Option("3cm", "--shell", help=f"Virtual vertex distance from each bone, {LENGTH_HELP}."),
    unit: str | None = typer.Option(
        None,
        "--unit",
        help="Unit of both files (a .lanim is metres; the other file then defaults to the unit of "
        "the .lanim's source). " + UNIT_HELP,
    ),  # fmt: skip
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
    ref_unit, cand_unit = _diff_units(reference, candidate, unit, candidate_unit or unit)
    ref = load_clip(reference, unit=ref_unit)
    cand = load_clip(candidate, unit=cand_unit)
    report_problems([{"warning": w} for w in [height_warning(ref, ref_unit, str(reference))] if w])
    report = measure_error(ref, cand, shell=parse_length(shell), local=local, composition=composition)
    if as_json:
        summary = report.to_dict()
        summary.update(
            reference=str(reference), candidate=str(candidate), shell_m=float(report.shell[0]),
            composition=composition, reference_unit_m=ref_unit, candidate_unit_m=cand_unit,
        )  # fmt: skip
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
        "units", f"{reference.name} in {describe_unit(ref_unit)}, {candidate.name} in {describe_unit(cand_unit)}"
    )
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


def _diff_units(reference: Path, candidate: Path, unit: str | None, candidate_unit: str | None) -> tuple[float, float]:
    """Metres per unit of both files; a raw file compared with a ``.lanim`` is read, unless told, in the unit the
    ``.lanim`` remembers of its source (so a file against its own compressed clip needs no flag)."""
    from loligo.anim.runtime import CompressedClip

    units = [unit_of(reference, unit), unit_of(candidate, candidate_unit)]
    given = [unit, candidate_unit]
    paths = [reference, candidate]
    for i in (0, 1):
        other = paths[1 - i]
        if given[i] is None and format_of(paths[i]) != "lanim" and format_of(other) == "lanim" and other.is_file():
            packed = CompressedClip.load(other)
            if packed.source_unit and packed.source_format == format_of(paths[i]):
                units[i] = packed.source_unit
    return units[0], units[1]
