"""``loligo profile view|demo-workload`` and ``loligo bench profiler``: the thread profiler's commands."""

from __future__ import annotations

import json
import threading
import webbrowser
from pathlib import Path

import typer
from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from loligo import profiler
from loligo.bench import profiler_bench
from loligo.cli.apps import app, bench_app
from loligo.errors import LoligoError
from loligo.profiler.viewer import EventStore, StreamRelay, ViewerServer, file_store
from loligo.profiler.workload import run_workload

profile_app = typer.Typer(help="The thread profiler: view a trace or a live engine, run a demo workload.")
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
            threading.Event().wait()
        except KeyboardInterrupt:
            pass
        finally:
            if relay:
                relay.close()


@profile_app.command("demo-workload")
def demo_workload(
    frames: int = typer.Option(300, min=0, help="Frames to run (0: until Ctrl-C)."),
    workers: int = typer.Option(2, min=1, help="Worker threads the kernel jobs run on."),
    characters: int = typer.Option(200, min=1, help="Fake characters of 90 bones each (sets the work per frame)."),
    fps: float = typer.Option(60.0, min=0, help="Frame-rate cap (0: as fast as possible)."),
    profile_port: int | None = typer.Option(
        None, "--profile-port", min=0, max=65535, help="Stream frames to viewers on 127.0.0.1:PORT (0: a free port)."
    ),
    profile: Path | None = typer.Option(None, "--profile", help="Write the run as a Chrome trace JSON file."),
) -> None:
    """Run a small multi-threaded frame loop shaped like the engine's (NumPy kernels in nested scopes)."""
    if profile and not profile.resolve().parent.is_dir():
        raise LoligoError(f"{profile}: cannot write: the folder does not exist")  # say so before the run, not after
    with profiler.session(port=profile_port, trace_path=profile) as run:
        if run.port is not None:
            print(f"profiler stream on 127.0.0.1:{run.port}", flush=True)
        with Progress(console=Console(stderr=True), transient=True) as progress:
            task = progress.add_task("demo workload", total=frames or None)

            def advance(_frame: profiler.Frame) -> None:
                progress.advance(task)

            profiler.add_sink(advance)
            try:
                done = run_workload(frames or None, workers, characters, fps or None)
            except KeyboardInterrupt:
                done = None
            finally:
                profiler.remove_sink(advance)
    if profile:
        typer.echo(f"wrote {profile}" + (f" ({done} frames)" if done is not None else ""))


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
