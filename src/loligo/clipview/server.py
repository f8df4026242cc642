"""The clip viewer's routes, served by :class:`loligo.localhttp.LocalServer` (loopback Host names only, a fixed
table of URL paths, nothing from the URL reaches the file system).

The page reads ``/api/clips`` (the list), ``/api/meta?clip=N`` (one clip's description, JSON) and
``/api/buffer?clip=N&name=NAME`` (one of its arrays as raw little-endian bytes).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from http import HTTPStatus
from pathlib import Path

from loligo.clipview.data import ClipView, build_view
from loligo.errors import LoligoError
from loligo.localhttp import LocalServer, Query, Reply, Route, json_reply, packaged, text_reply

# The page's files in the package's static folder, each at its own URL path.
STATIC_FILES = (
    "index.html",
    "clipview.js",
    "clipview.css",
    "scene.js",
    "errors.js",
    "sizes.js",
    "vendor/three.module.js",
    "vendor/three.core.js",
    "vendor/OrbitControls.js",
)


class ClipLibrary:
    """The clips the command was given, each turned into a :class:`ClipView` on first request (then kept)."""

    def __init__(
        self, paths: list[Path], compare: Path | None = None, error: float | None = None, unit: str | None = None
    ) -> None:
        self.paths = paths
        self.compare, self.error, self.unit = compare, error, unit
        self._views: dict[int, ClipView | LoligoError] = {}
        self._lock = threading.Lock()

    def view(self, index: int) -> ClipView:
        """The data of clip ``index`` (raises the clip's LoligoError, or IndexError for no such clip)."""
        if not 0 <= index < len(self.paths):
            raise IndexError(index)
        with self._lock:  # one computation per clip, however many requests ask at once
            if index not in self._views:
                try:
                    self._views[index] = build_view(self.paths[index], self.compare, self.error, self.unit)
                except LoligoError as exc:
                    self._views[index] = exc
            found = self._views[index]
        if isinstance(found, LoligoError):
            raise found
        return found


def _clip_route(library: ClipLibrary, answer: Callable[[ClipView, Query], Reply]) -> Route:
    """A route for ``?clip=N``: ``answer(view, query)`` of that clip, or the reason there is none."""

    def route(query: Query) -> Reply:
        clip = query.get("clip", [""])[0]
        if not (clip.isascii() and clip.isdigit()):
            return text_reply("expected ?clip=N", HTTPStatus.BAD_REQUEST)
        try:
            view = library.view(int(clip))
        except IndexError:
            return text_reply(f"no clip {clip}", HTTPStatus.NOT_FOUND)
        except LoligoError as exc:
            return text_reply(str(exc), HTTPStatus.UNPROCESSABLE_ENTITY)
        return answer(view, query)

    return route


def _buffer(view: ClipView, query: Query) -> Reply:
    name = query.get("name", [""])[0]
    body = view.buffer_bytes(name)
    if body is None:
        return text_reply(f"the clip has no buffer {name!r}", HTTPStatus.NOT_FOUND)
    return Reply(body, "application/octet-stream")


def routes(library: ClipLibrary) -> dict[str, Route]:
    """Every URL path the viewer answers."""
    table: dict[str, Route] = {"/": packaged("loligo.clipview", "static/index.html")}
    table.update({f"/{name}": packaged("loligo.clipview", f"static/{name}") for name in STATIC_FILES})
    listing = [{"index": i, "file": p.name} for i, p in enumerate(library.paths)]
    table["/api/clips"] = lambda _query: json_reply(listing)
    table["/api/meta"] = _clip_route(library, lambda view, _query: json_reply(view.meta))
    table["/api/buffer"] = _clip_route(library, _buffer)
    return table


def serve(library: ClipLibrary, host: str = "127.0.0.1", port: int = 0) -> LocalServer:
    """Start serving ``library`` on ``host:port`` (port 0: a free one); close it (or use ``with``) to stop."""
    return LocalServer(routes(library), host, port, what="the clip viewer")
