"""``loligo bench serialize``: the archive's speed on big arrays and small values, against plain baselines."""

from __future__ import annotations

import json

import typer
from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from loligo.bench import serialize_bench
from loligo.cli.apps import bench_app


@bench_app.command("serialize")
def bench_serialize(
    array_mb: float = typer.Option(64.0, min=0.004, help="Size in MB of the float32 array written and read."),
    values: int = typer.Option(100_000, min=1, help="Number of u32 values written and read one call each."),
    repeats: int = typer.Option(5, min=1, help="Runs of each measurement; the fastest one is kept."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object instead of the tables."),
) -> None:
    """Time dumps/loads of a big array (vs one memory copy and np.save/np.load) and of many u32 (vs bare struct)."""
    with Progress(console=Console(stderr=True), transient=True) as progress:
        task = progress.add_task("bench serialize", total=9)
        result = serialize_bench.run(array_mb, values, repeats, on_step=lambda: progress.advance(task))
    if as_json:
        typer.echo(json.dumps(result))
        return
    a, s = result["arrays"], result["small"]
    console = Console()
    arrays = Table(title=f"float32 array, {result['array_bytes'] / 2**20:.1f} MiB, best of {result['repeats']}")
    for col in ("operation", "seconds", "GB/s", "vs one copy", "vs NumPy"):
        arrays.add_column(col, justify="right")
    arrays.add_row("dumps", f"{a['dumps_seconds']:.4f}", f"{a['dumps_gb_per_s']:.2f}", f"{a['dumps_vs_copy']:.2f}x",
                   f"{a['dumps_vs_np_save']:.2f}x np.save")  # fmt: skip
    arrays.add_row("loads", f"{a['loads_seconds']:.4f}", f"{a['loads_gb_per_s']:.2f}", f"{a['loads_vs_copy']:.2f}x",
                   f"{a['loads_vs_np_load']:.2f}x np.load")  # fmt: skip
    console.print(arrays)
    small = Table(title=f"{result['values']} u32 values, one call each, best of {result['repeats']}")
    for col in ("direction", "ns per value", "bare struct ns", "ratio"):
        small.add_column(col, justify="right")
    small.add_row("write", f"{s['write_ns']:.0f}", f"{s['struct_write_ns']:.0f}", f"{s['write_vs_struct']:.2f}x")
    small.add_row("read", f"{s['read_ns']:.0f}", f"{s['struct_read_ns']:.0f}", f"{s['read_vs_struct']:.2f}x")
    console.print(small)
    console.print(f"round trips exact: {result['round_trips_exact']}")
