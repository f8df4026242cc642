"""``loligo render FILE``: one clip drawn with OpenGL into a video or picture, raw and decoded side by side
on request; ``loligo bench render``: the renderer's passes on the crowd against a plain baseline."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console
from rich.progress import Progress

from loligo.cli.apps import app
from loligo.errors import LoligoError

UNIT_HELP = "Metres per file unit: m, cm, mm, in, ft or a number (default: the format's usual unit)."


@app.command("render")
def render_cmd(
    path: Path = typer.Argument(..., help="A clip file: .bvh, .gltf/.glb, .acl.sjson, .npz or .lanim."),
    output: Path = typer.Option(..., "--output", "-o", help="Where to write: .mp4, .gif, or .png (one frame)."),
    clip_index: int = typer.Option(0, "--clip", min=0, help="Which clip of a file that holds several (glTF)."),
    unit: str | None = typer.Option(None, "--unit", help=UNIT_HELP),
    compare: bool = typer.Option(False, "--compare", help="Raw (left) and compressed then decoded (right)."),
    error: str = typer.Option("0.01cm", "--error", help="Error bound of the compression --compare shows."),
    size: str = typer.Option("640x360", "--size", help="Pixels of each view, WIDTHxHEIGHT."),
    fps: float = typer.Option(30.0, "--fps", min=1.0, max=240.0, help="Frames per second of a video."),
    time: float = typer.Option(0.0, "--time", min=0.0, help="Clip time in seconds of a .png (clamped to the clip)."),
) -> None:
    """Draw one clip (bone boxes, or the glTF file's skinned mesh) over its whole duration into a video, or
    at --time into a picture. --compare puts the clip as read (left) beside it compressed at --error and
    decoded by the runtime (right)."""
    from loligo.render.clip_film import ClipFilm, decoded_source, model_for, raw_source
    from loligo.render.video import FrameWriter, check_output, parse_size

    pixels = parse_size(size)
    check_output(output, (pixels[0] * (2 if compare else 1), pixels[1]))
    raw, packed, metres = _load(path, clip_index, unit, compare, error)
    shown = raw if raw is not None else packed
    model, meshes = model_for(path, shown, metres)
    sources = [raw_source(raw)] if raw is not None else []
    if packed is not None:
        sources.append(decoded_source(packed))
    total = (2 if compare else 1) * pixels[0], pixels[1]
    with ClipFilm(sources, model, meshes, pixels) as film, FrameWriter(output, total, fps) as writer:
        if writer.kind == ".png":
            writer.write(film.frame(time))
        else:
            count = max(1, int(round(sources[0].duration * fps)) + 1)
            with Progress(console=Console(stderr=True), transient=True) as progress:
                task = progress.add_task(f"rendering {shown.name}", total=count)
                for image in film.frames(fps):
                    writer.write(image)
                    progress.advance(task)
    typer.echo(f"wrote {output} ({writer.frames} frame{'s' if writer.frames != 1 else ''}, {total[0]}x{total[1]})")


def _load(path: Path, index: int, unit: str | None, compare: bool, error: str) -> tuple:
    """(raw clip or None, compressed clip or None, metres per file unit) of what ``render`` draws."""
    from loligo.anim.runtime import CompressedClip
    from loligo.io import DEFAULT_UNITS, format_of, load_clips
    from loligo.io.units import parse_length, parse_unit

    if path.name.lower().endswith(".lanim"):
        if compare:
            raise LoligoError(f"{path}: a .lanim holds the decoded clip only: --compare needs the source file")
        return None, CompressedClip.load(path), 1.0
    metres = parse_unit(unit) if unit is not None else DEFAULT_UNITS[format_of(path)]
    clips = load_clips(path, unit=metres)
    if index >= len(clips):
        raise LoligoError(f"{path}: --clip {index}: the file holds {len(clips)} clip(s), numbered from 0")
    raw = clips[index]
    if not compare:
        return raw, None, metres
    from loligo.anim.offline import compress

    return raw, compress(raw, error=parse_length(error)), metres
