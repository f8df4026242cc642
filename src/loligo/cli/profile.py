"""``loligo profile view`` and ``loligo bench profiler``: the thread profiler's commands (``loligo demo`` runs
the crowd that it shows)."""

from __future__ import annotations

import json
import threading
import time
import webbrowser
from pathlib import Path

import typer
from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from loligo.bench import profiler_bench
from loligo.cli.apps import app, bench_app
from loligo.profiler.viewer import EventStore, StreamRelay, ViewerServer, file_store

profile_app = typer.Typer(
    help="The thread profiler: view a trace or a live engine (e.g. `loligo demo --profile-port 0`)."
)
app.add_typer(profile_app, name="profile")


def _host_port(value: str) -> tuple[str, int]:
    host, sep, port = value.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise typer.BadParameter(f"expected HOST:PORT (e.g. 127.0.0.1:7700), got {value!r}")
    return host, int(port)


@profile_app.command("view")
def view(
    trace: Path | None = typer.Argument(None, help="A Chrome trace JSON file to show (omit with --connect)."),
    connect: str | None = typer.Option(
        None, "--connect", help="HOST:PORT of a running engine's profiler stream, to show it live."
    ),
    host: str = typer.Option("127.0.0.1", help="Address the viewer's web server listens on."),
    port: int = typer.Option(0, min=0, max=65535, help="Port of the viewer's web server (0: pick a free one)."),
    open_browser: bool = typer.Option(False, "--open", help="Also open the page in the default web browser."),
) -> None:
    """Serve the profiler page (threads as lines, scopes as bars coloured by core) and print its URL."""
    if (trace is None) == (connect is None):
        raise typer.BadParameter("give either a trace file or --connect HOST:PORT")
    relay = None
    if connect:
        engine_host, engine_port = _host_port(connect)
        store = EventStore(connect, live=True)
        relay = StreamRelay(engine_host, engine_port, store)
    else:
        store = file_store(str(trace))
    with ViewerServer(store, host, port) as server:
        # Flushed at once: scripts and tests read the URL from a pipe.
        print(f"profiler viewer on {server.url} (Ctrl-C to stop)", flush=True)
        if open_browser:
            webbrowser.open(server.url)
        try:
            _show_status(store, relay)
        except KeyboardInterrupt:
            pass
        finally:
            if relay:
                relay.close()


def _show_status(store: EventStore, relay: StreamRelay | None) -> None:
    """Until interrupted; a live view prints on stderr each change of the stream's status (connected, engine
    unreachable and retrying), and the attempts of a long wait at 1, 2, 4, 8 ... so that the terminal stays
    readable."""
    if relay is None:
        threading.Event().wait()
    err, last, shown = Console(stderr=True), "", 0
    while True:
        time.sleep(0.1)
        status, attempts = store.status, relay.attempts
        kind = status.split(";", 1)[0]
        if kind != last or attempts >= 2 * shown:
            err.print(status, highlight=False, markup=False, soft_wrap=True)
            last, shown = kind, max(attempts, 1)


@bench_app.command("profiler")
def bench_profiler(
    iterations: int = typer.Option(200_000, min=1, help="Operations timed per case and repeat."),
    repeats: int = typer.Option(5, min=1, help="Repeats per case; the fastest is kept."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object instead of the table."),
) -> None:
    """Cost of one profiler scope, decorated call and counter, with the profiler on and off (ns per operation)."""
    with Progress(console=Console(stderr=True), transient=True) as progress:
        task = progress.add_task("bench profiler", total=repeats * 7)
        result = profiler_bench.run(iterations, repeats, on_step=lambda: progress.advance(task))
    if as_json:
        typer.echo(json.dumps(result))
        return
    table = Table(title=f"profiler overhead: {result['iterations']} operations, best of {result['repeats']}")
    table.add_column("case")
    table.add_column("ns per op", justify="right")
    table.add_column("ns over empty loop", justify="right")
    for row in result["cases"]:
        table.add_row(row["case"], f"{row['ns_per_op']:.1f}", f"{row['ns_over_loop']:.1f}")
    console = Console()
    console.print(table)
    verdict = "under" if result["meets_target"] else "OVER"
    console.print(
        f"one scope with the profiler on: {result['scope_on_us']:.3f} us ({verdict} {result['target_us']} us)"
    )
