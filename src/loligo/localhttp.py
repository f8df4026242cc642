"""A local HTTP server that serves a fixed table of named resources, and nothing else.

Every web page of loligo (the profiler viewer, the clip viewer) is served by :class:`LocalServer`:

- it binds ``127.0.0.1`` unless told otherwise;
- it answers only requests whose ``Host`` header names a loopback address (``localhost``, ``127.0.0.1``,
  ``[::1]``) or the address it was told to serve on, so that a web page elsewhere cannot reach it through
  DNS rebinding (its requests carry the attacker's host name);
- a URL path is only ever a key of the table it was given: no path reaches the filesystem;
- it caps the connections handled at once (more are refused and counted, the server keeps accepting) and
  gives up on a client that sends nothing for ``request_timeout`` seconds.

A route is a function of the query string (``parse_qs`` form) that returns a :class:`Reply`;
:func:`packaged` makes one for a file shipped inside a package, :func:`json_reply` a strict JSON answer.
"""

from __future__ import annotations

import contextlib
import errno
import json
import socket
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any
from urllib.parse import parse_qs

from loligo.errors import LoligoError

LOOPBACK_NAMES = frozenset({"localhost", "127.0.0.1", "::1"})
ACCEPT_BACKOFF_SECONDS = 0.05

_CONTENT_TYPES = {
    ".html": "text/html; charset=utf-8",
    ".js": "text/javascript; charset=utf-8",
    ".mjs": "text/javascript; charset=utf-8",
    ".css": "text/css; charset=utf-8",
    ".json": "application/json",
    ".png": "image/png",
    ".svg": "image/svg+xml",
    ".bin": "application/octet-stream",
}


@dataclass(frozen=True)
class Reply:
    """What a route answers: the body, its media type and the status."""

    body: bytes
    content_type: str
    status: HTTPStatus = HTTPStatus.OK


Query = dict[str, list[str]]
Route = Callable[[Query], Reply]


def text_reply(text: str, status: HTTPStatus = HTTPStatus.OK) -> Reply:
    return Reply(text.encode(), "text/plain; charset=utf-8", status)


def json_reply(value: Any) -> Reply:
    """``value`` as compact JSON; a NaN or infinity in it is a bug of the caller (ValueError), never sent."""
    return Reply(json.dumps(value, separators=(",", ":"), allow_nan=False).encode(), "application/json")


def packaged(package: str, name: str, content_type: str | None = None) -> Route:
    """A route answering the file ``name`` shipped in ``package`` (read once, now); the media type follows the
    file's suffix unless given."""
    body = (resources.files(package) / name).read_bytes()
    suffix = name[name.rfind(".") :] if "." in name else ""
    reply = Reply(body, content_type or _CONTENT_TYPES.get(suffix, "application/octet-stream"))
    return lambda _query: reply


def host_name(header: str) -> str | None:
    """The host part of a ``Host`` header (``"[::1]:8000"`` -> ``"::1"``), lower case; None when malformed."""
    header = header.strip().lower()
    if header.startswith("["):
        end = header.find("]")
        rest = header[end + 1 :]
        if end < 0 or (rest and not (rest.startswith(":") and rest[1:].isascii() and rest[1:].isdigit())):
            return None
        return header[1:end]
    name, _, port = header.partition(":")
    if port and not (port.isascii() and port.isdigit()):
        return None
    return name or None


class _Handler(BaseHTTPRequestHandler):
    server: _HTTPServer

    def log_message(self, format: str, *args: Any) -> None:  # noqa: A002 (the base class's name)
        pass  # one line per poll would flood the terminal

    def setup(self) -> None:
        self.timeout = self.server.request_timeout
        super().setup()

    def _send(self, reply: Reply) -> None:
        self.send_response(reply.status)
        self.send_header("Content-Type", reply.content_type)
        self.send_header("Content-Length", str(len(reply.body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        self.end_headers()
        if self.command != "HEAD":
            with contextlib.suppress(BrokenPipeError, ConnectionResetError):
                self.wfile.write(reply.body)

    def do_GET(self) -> None:
        name = host_name(self.headers.get("Host", ""))
        if name is None or name not in self.server.allowed_hosts:
            self.server.refused_hosts += 1
            self._send(text_reply("unknown Host: this server answers only its local address", HTTPStatus.FORBIDDEN))
            return
        # Split by hand: urlsplit would read "//x/y" as a host name.
        path, _, query = self.path.partition("?")
        route = self.server.routes.get(path)
        if route is None:
            self._send(text_reply("not found", HTTPStatus.NOT_FOUND))
            return
        self._send(route(parse_qs(query)))

    do_HEAD = do_GET


class _HTTPServer(ThreadingHTTPServer):
    daemon_threads = True
    routes: Mapping[str, Route]
    allowed_hosts: frozenset[str]
    request_timeout: float
    refused_hosts = 0
    refused_connections = 0

    def __init__(self, address: tuple[str, int], max_connections: int) -> None:
        self.address_family = socket.AF_INET6 if ":" in address[0] else socket.AF_INET
        self._slots = threading.BoundedSemaphore(max_connections)
        super().__init__(address, _Handler)

    def get_request(self) -> tuple[socket.socket, Any]:
        try:
            return super().get_request()
        except OSError as exc:
            if exc.errno in (errno.EMFILE, errno.ENFILE, errno.ENOBUFS, errno.ENOMEM):
                # Out of descriptors: the listening socket stays readable, so without a pause this would spin.
                self.refused_connections += 1
                time.sleep(ACCEPT_BACKOFF_SECONDS)
            raise

    def process_request(self, request: Any, client_address: Any) -> None:
        if not self._slots.acquire(blocking=False):
            self.refused_connections += 1
            self.shutdown_request(request)
            return
        try:
            super().process_request(request, client_address)
        except BaseException:
            self._slots.release()
            raise

    def process_request_thread(self, request: Any, client_address: Any) -> None:
        try:
            super().process_request_thread(request, client_address)
        finally:
            self._slots.release()

    def handle_error(self, request: Any, client_address: Any) -> None:
        pass  # a client that hangs up or times out is its own business; never print a traceback for it


class LocalServer:
    """Serve ``routes`` (URL path such as ``"/"`` or ``"/api/events"`` -> route) on ``host:port`` from a
    background thread; port 0 picks a free one (see ``url``). Use with ``with`` or call ``close()``.

    ``refused_hosts`` and ``refused_connections`` count requests with a foreign ``Host`` header and
    connections refused because ``max_connections`` were being handled already.
    """

    def __init__(
        self,
        routes: Mapping[str, Route],
        host: str = "127.0.0.1",
        port: int = 0,
        *,
        what: str = "the page",
        max_connections: int = 32,
        request_timeout: float = 30.0,
    ) -> None:
        try:
            self._httpd = _HTTPServer((host, port), max_connections)
        except (OSError, OverflowError) as exc:
            reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else exc
            raise LoligoError(f"cannot serve {what} on {host}:{port}: {reason}") from None
        self._httpd.routes = dict(routes)
        self._httpd.request_timeout = request_timeout
        served = host.strip("[]").lower()
        self._httpd.allowed_hosts = LOOPBACK_NAMES | {served, self._httpd.server_address[0].lower()}
        self._thread = threading.Thread(target=self._httpd.serve_forever, name=f"http {what}", daemon=True)
        self._thread.start()

    @property
    def port(self) -> int:
        return self._httpd.server_address[1]

    @property
    def url(self) -> str:
        host = self._httpd.server_address[0]
        shown = f"[{host}]" if ":" in host else host
        return f"http://{shown}:{self.port}/"

    @property
    def refused_hosts(self) -> int:
        return self._httpd.refused_hosts

    @property
    def refused_connections(self) -> int:
        return self._httpd.refused_connections

    def close(self) -> None:
        self._httpd.shutdown()
        self._httpd.server_close()

    def __enter__(self) -> LocalServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
