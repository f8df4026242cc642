"""The clip viewer's local web server: the page's static files from the package and the clips it was given.

Only named resources are served: a URL path is looked up in fixed tables (the static files, ``/api/clips``,
``/api/clips/N/meta`` and ``/api/clips/N/NAME.bin``) and never joined to a file system path. Requests whose
Host header is not the address served (a DNS-rebinding page) are refused.
"""

from __future__ import annotations

import contextlib
import json
import re
import threading
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

from loligo.clipview.data import ClipView, build_view
from loligo.errors import LoligoError

# URL path -> (file in the package's static folder, content type).
STATIC_FILES = {
    "/": ("index.html", "text/html; charset=utf-8"),
    "/clipview.js": ("clipview.js", "text/javascript; charset=utf-8"),
    "/clipview.css": ("clipview.css", "text/css; charset=utf-8"),
    "/scene.js": ("scene.js", "text/javascript; charset=utf-8"),
    "/errors.js": ("errors.js", "text/javascript; charset=utf-8"),
    "/sizes.js": ("sizes.js", "text/javascript; charset=utf-8"),
    "/vendor/three.module.js": ("vendor/three.module.js", "text/javascript; charset=utf-8"),
    "/vendor/three.core.js": ("vendor/three.core.js", "text/javascript; charset=utf-8"),
    "/vendor/OrbitControls.js": ("vendor/OrbitControls.js", "text/javascript; charset=utf-8"),
}
_CLIP_RESOURCE = re.compile(r"/api/clips/(\d{1,6})/(meta|[a-z_]{1,32}\.bin)")
# The page and its scripts come from this server only; it may not talk to anything else.
_SECURITY_HEADERS = {
    "Content-Security-Policy": "default-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data:; frame-ancestors 'none'",
    "X-Content-Type-Options": "nosniff",
    "Cache-Control": "no-store",
}


class ClipLibrary:
    """The clips the command was given, each turned into a :class:`ClipView` on first request (then kept)."""

    def __init__(
        self, paths: list[Path], compare: Path | None = None, error: float | None = None, unit: str | None = None
    ) -> None:
        self.paths = paths
        self.compare, self.error, self.unit = compare, error, unit
        self._views: dict[int, ClipView | LoligoError] = {}
        self._lock = threading.Lock()

    def listing(self) -> list[dict[str, Any]]:
        return [{"index": i, "file": p.name} for i, p in enumerate(self.paths)]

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


def allowed_hosts(host: str, port: int) -> set[str]:
    """Host header values that name this server: the served address and the loopback names, with the port."""
    names = {host, "127.0.0.1", "localhost", "[::1]"}
    return {f"{name}:{port}".lower() for name in names}


def _handler(library: ClipLibrary, hosts: set[str]) -> type[BaseHTTPRequestHandler]:
    static = resources.files("loligo.clipview") / "static"

    class Handler(BaseHTTPRequestHandler):
        def log_message(self, format: str, *args: Any) -> None:  # noqa: A002 (the base class's name)
            pass  # the terminal shows the URL and errors, not every request

        def _send(self, body: bytes, content_type: str, status: HTTPStatus = HTTPStatus.OK) -> None:
            self.send_response(status)
            self.send_header("Content-Type", content_type)
            self.send_header("Content-Length", str(len(body)))
            for name, value in _SECURITY_HEADERS.items():
                self.send_header(name, value)
            self.end_headers()
            with contextlib.suppress(BrokenPipeError, ConnectionResetError):
                self.wfile.write(body)

        def _refuse(self, status: HTTPStatus, why: str) -> None:
            self._send(why.encode(), "text/plain; charset=utf-8", status)

        def do_GET(self) -> None:
            if (self.headers.get("Host") or "").lower() not in hosts:
                self._refuse(HTTPStatus.FORBIDDEN, "wrong Host header: this server answers only its own address")
                return
            if not self.path.startswith("/"):
                self._refuse(HTTPStatus.BAD_REQUEST, "expected a path, not an absolute URL")
                return
            path = urlsplit(self.path).path
            if path in STATIC_FILES:
                name, content_type = STATIC_FILES[path]
                self._send((static / name).read_bytes(), content_type)
            elif path == "/api/clips":
                self._send(json.dumps(library.listing()).encode(), "application/json")
            elif found := _CLIP_RESOURCE.fullmatch(path):
                self._clip_resource(int(found.group(1)), found.group(2))
            else:
                self._refuse(HTTPStatus.NOT_FOUND, "not found")

        def _clip_resource(self, index: int, resource: str) -> None:
            try:
                view = library.view(index)
            except IndexError:
                self._refuse(HTTPStatus.NOT_FOUND, f"no clip {index}")
                return
            except LoligoError as exc:
                self._refuse(HTTPStatus.UNPROCESSABLE_ENTITY, str(exc))
                return
            if resource == "meta":
                self._send(json.dumps(view.meta).encode(), "application/json")
            elif (body := view.buffer_bytes(resource.removesuffix(".bin"))) is not None:
                self._send(body, "application/octet-stream")
            else:
                self._refuse(HTTPStatus.NOT_FOUND, f"clip {index} has no {resource}")

    return Handler


class ClipViewServer:
    """Serve the page and ``library`` on ``host:port`` (port 0 picks a free one) from a background thread."""

    def __init__(self, library: ClipLibrary, host: str = "127.0.0.1", port: int = 0) -> None:
        try:
            self._httpd = ThreadingHTTPServer((host, port), BaseHTTPRequestHandler)
        except OSError as exc:
            raise LoligoError(f"cannot serve the clip viewer on {host}:{port}: {exc.strerror or exc}") from None
        bound_host, bound_port = self._httpd.server_address[:2]
        self._httpd.RequestHandlerClass = _handler(library, allowed_hosts(str(bound_host), bound_port))
        self._httpd.daemon_threads = True
        self.library = library
        self._thread = threading.Thread(target=self._httpd.serve_forever, name="clip-viewer", daemon=True)
        self._thread.start()

    @property
    def url(self) -> str:
        host, port = self._httpd.server_address[:2]
        return f"http://{host}:{port}/"

    def close(self) -> None:
        self._httpd.shutdown()
        self._httpd.server_close()

    def __enter__(self) -> ClipViewServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
