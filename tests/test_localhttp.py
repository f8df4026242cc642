"""The local HTTP server every loligo page uses: only its table of resources, only to local Host names."""

from __future__ import annotations

import http.client
import socket
import time

import pytest

from loligo.localhttp import LocalServer, host_name, json_reply, text_reply


def _request(server: LocalServer, path: str, host: str | None = None) -> tuple[int, bytes]:
    connection = http.client.HTTPConnection("127.0.0.1", server.port, timeout=10)
    try:
        connection.putrequest("GET", path, skip_host=True)
        if host is not None:
            connection.putheader("Host", host)
        connection.endheaders()
        reply = connection.getresponse()
        return reply.status, reply.read()
    finally:
        connection.close()


@pytest.fixture
def server():
    routes = {"/": lambda _q: text_reply("home"), "/api/n": lambda q: json_reply({"n": q.get("n", ["0"])[0]})}
    with LocalServer(routes) as served:
        yield served


@pytest.mark.parametrize("host", ["localhost", "127.0.0.1", "LOCALHOST:{port}", "127.0.0.1:{port}", "[::1]:{port}"])
def test_local_host_names_are_served(server: LocalServer, host: str) -> None:
    assert _request(server, "/", host.format(port=server.port)) == (200, b"home")


@pytest.mark.parametrize("host", [None, "", "evil.example", "evil.example:{port}", "127.0.0.1.evil.example", "[::1"])
def test_foreign_host_names_are_refused_and_counted(server: LocalServer, host: str | None) -> None:
    status, body = _request(server, "/", None if host is None else host.format(port=server.port))
    assert status == 403 and b"Host" in body
    assert server.refused_hosts == 1
    assert _request(server, "/", "localhost")[0] == 200


@pytest.mark.parametrize("path", ["/../pyproject.toml", "//etc/passwd", "/etc/passwd", "/%2e%2e/pyproject.toml"])
def test_a_path_outside_the_table_is_not_found(server: LocalServer, path: str) -> None:
    assert _request(server, path, "localhost") == (404, b"not found")


def test_query_reaches_the_route_and_json_is_strict(server: LocalServer) -> None:
    assert _request(server, "/api/n?n=7", "localhost") == (200, b'{"n":"7"}')
    with pytest.raises(ValueError):
        json_reply({"x": float("nan")})


def test_the_address_served_is_accepted_as_host() -> None:
    with LocalServer({"/": lambda _q: text_reply("x")}, host="127.0.0.1") as served:
        assert served.url == f"http://127.0.0.1:{served.port}/"
        assert _request(served, "/", f"127.0.0.1:{served.port}")[0] == 200


def test_connections_over_the_cap_are_refused_and_counted_and_the_server_goes_on() -> None:
    with LocalServer({"/": lambda _q: text_reply("x")}, max_connections=2, request_timeout=5) as served:
        idle = [socket.create_connection(("127.0.0.1", served.port)) for _ in range(2)]
        deadline = time.monotonic() + 10
        refused = socket.create_connection(("127.0.0.1", served.port))
        refused.settimeout(10)
        assert refused.recv(1) == b""  # closed without an answer
        while served.refused_connections < 1 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert served.refused_connections == 1
        for sock in idle + [refused]:
            sock.close()
        # The server frees a slot only once its handler has seen the close: until then it may still refuse.
        status = None
        while status != 200 and time.monotonic() < deadline:
            try:
                status = _request(served, "/", "localhost")[0]
            except ConnectionError:
                time.sleep(0.01)
        assert status == 200


@pytest.mark.parametrize(
    ("header", "name"),
    [("localhost:80", "localhost"), ("[::1]:8000", "::1"), ("[::1]", "::1"), ("a:b", None), ("a:²", None), ("", None)],
)
def test_host_name_of_a_header(header: str, name: str | None) -> None:
    assert host_name(header) == name
