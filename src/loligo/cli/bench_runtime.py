"""``loligo bench runtime``: crowd playback (about 90 000 bones) on 1 and 2 threads, seeks, and two baselines."""

from __future__ import annotations

import json

import typer
from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from loligo.bench import runtime_bench
from loligo.cli.apps import bench_app


@bench_app.command("runtime")
def bench_runtime(
    bones: int = typer.Option(90_000, min=1, help="Animated bones in the crowd (instances of the shared ACL clips)."),
    frames: int = typer.Option(10, min=1, help="Frames of 1/60 s per timed repeat (the time per frame is kept)."),
    repeats: int = typer.Option(7, min=1, help="Timed repeats per variant; the fastest one is kept."),
    seed: int = typer.Option(0, help="Seed of the crowd's clips, times and speeds."),
    compile_time: bool = typer.Option(
        True, "--compile-time/--no-compile-time", help="Measure Numba's first compile in a child process."
    ),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object instead of the table."),
) -> None:
    """Play a crowd of random instances with the batch player, on 1 and 2 threads, seek them at random, and
    run the same frames through a plain NumPy player and scipy's Slerp on the raw samples."""
    with Progress(console=Console(stderr=True), transient=True) as progress:
        task = progress.add_task("bench runtime", total=runtime_bench.steps(repeats))
        result = runtime_bench.run(bones, frames, repeats, seed, compile_time, on_step=lambda: progress.advance(task))
    if as_json:
        typer.echo(json.dumps(result))
        return
    met = result["targets_met"]
    table = Table(
        title=f"{result['bones']} bones in {result['instances']} instances of {result['clips']} clips, best of "
        f"{result['repeats']} x {result['frames_per_repeat']} frames ({result['cpu_count']} cores, load "
        f"{result['load_average_before']:.1f} -> {result['load_average_after']:.1f})"
    )
    table.add_column("measure")
    table.add_column("value", justify="right")
    table.add_column("target", justify="right")
    rows = [
        ("ns per bone, 1 thread", f"{result['ns_per_bone_1_thread']:.1f}", "< 25", met["ns_per_bone_1_thread"]),
        ("ms per frame, 1 thread", f"{result['ms_per_frame_1_thread']:.2f}", "", None),
        ("ms per frame, 2 threads", f"{result['ms_per_frame_2_threads']:.2f}", "< 1.5", met["ms_per_frame_2_threads"]),
        ("speed-up of 2 threads", f"{result['speedup_2_threads']:.2f}x", "", None),
        ("ns per bone, random seeks", f"{result['ns_per_bone_seek']:.1f}", "", None),
        ("NumPy baseline, ns per bone", f"{result['numpy_baseline_ns_per_bone']:.1f}", "", None),
        ("speed-up over NumPy", f"{result['speedup_vs_numpy']:.1f}x", ">= 10x", met["speedup_vs_numpy"]),
        ("scipy Slerp baseline, ns per bone", f"{result['slerp_baseline_ns_per_bone']:.1f}", "", None),
        ("stream bytes read per frame per instance", f"{result['stream_bytes_per_frame_per_instance']:.1f}", "", None),
        ("window bytes read per frame per instance", f"{result['window_bytes_per_frame_per_instance']:.0f}", "", None),
        ("state bytes per instance", f"{result['state_bytes_per_instance']:.0f}", "", None),
        ("pose bytes per instance (output)", f"{result['pose_bytes_per_instance']:.0f}", "", None),
    ]
    if result["compile_seconds"] is not None:
        rows.append(("Numba first compile, s (not timed above)", f"{result['compile_seconds']:.1f}", "", None))
    for name, value, target, ok in rows:
        table.add_row(name, value, f"{target} {'met' if ok else 'missed'}" if ok is not None else target)
    Console().print(table)
