"""``loligo view``: the clip viewer in the browser (raw and compressed playback, the error heat map, the sizes)."""

from __future__ import annotations

import contextlib
import threading
import webbrowser
from pathlib import Path
from typing import TYPE_CHECKING

import typer
from rich.console import Console
from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

from loligo.cli.apps import app
from loligo.errors import FormatError

if TYPE_CHECKING:
    from loligo.clipview.server import ClipLibrary


@app.command("view")
def view(
    path: Path = typer.Argument(
        ..., help="A clip (.bvh, .gltf, .glb, .acl.sjson, .npz, .lanim), or a folder of them to pick from."
    ),
    compare: Path | None = typer.Option(
        None, "--compare", help="A .lanim compressed from FILE: shown against it, with its error and sizes."
    ),
    error: str | None = typer.Option(
        None, "--error", help="Compress now at this object-space bound (a length such as 1cm or 0.1mm) and compare."
    ),
    unit: str | None = typer.Option(
        None, "--unit", help="File unit of the input: m, cm, mm, in, ft or metres per unit. Default: the format's own."
    ),
    host: str = typer.Option("127.0.0.1", help="Address the web server listens on."),
    port: int = typer.Option(0, min=0, max=65535, help="Port of the web server (0: pick a free one)."),
    no_browser: bool = typer.Option(False, "--no-browser", help="Only print the URL; do not open a browser."),
) -> None:
    """Serve a page that plays the clip with three.js (raw and compressed skeletons overlaid or side by side),
    the error of every bone at every sample as a heat map, and where the compressed bytes go. Ctrl-C stops it."""
    from loligo.clipview.data import folder_clips, is_clip_file
    from loligo.clipview.server import ClipLibrary, serve
    from loligo.io.units import parse_length

    if compare is not None and error is not None:
        raise typer.BadParameter("give either --compare FILE.lanim or --error LENGTH, not both")
    if path.is_dir():
        if compare is not None:
            raise typer.BadParameter("--compare needs one clip FILE, not a folder")
        paths = folder_clips(path)
        if not paths:
            raise FormatError("no clip files in the folder", source=str(path))
    elif is_clip_file(path):
        paths = [path]
    else:
        raise FormatError(
            "no such clip file (expected .bvh, .gltf, .glb, .acl.sjson, .npz or .lanim)", source=str(path)
        )
    library = ClipLibrary(paths, compare, parse_length(error) if error is not None else None, unit)
    if len(paths) == 1:
        _prepare(library)
    with serve(library, host, port) as server:
        # Flushed at once: scripts and tests read the URL from a pipe.
        print(f"clip viewer on {server.url} (Ctrl-C to stop)", flush=True)
        if not no_browser:
            webbrowser.open(server.url)
        with contextlib.suppress(KeyboardInterrupt):
            threading.Event().wait()


def _prepare(library: ClipLibrary) -> None:
    """Load (and compress) the one clip before serving, so that the page opens on data that is ready."""
    what = "compressing" if library.error is not None else "loading"
    columns = (SpinnerColumn(), TextColumn(f"{what} {library.paths[0].name}"), TimeElapsedColumn())
    with Progress(*columns, console=Console(stderr=True), transient=True) as progress:
        progress.add_task(what, total=None)
        library.view(0)
