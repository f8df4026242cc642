"""``loligo compress``, ``loligo decompress``, ``loligo stats`` and ``loligo bench compression``."""

from __future__ import annotations

import json
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from loligo.anim.clip import SUB_TRACKS
from loligo.cli.apps import app, bench_app
from loligo.cli.output import json_text, plain_console, print_error, wide_console
from loligo.errors import CompressionError, LoligoError

if TYPE_CHECKING:
    from loligo.anim.runtime import CompressedClip

UNIT_HELP = (
    "File unit of the input: a name (m, cm, mm, in, ft) or metres per file unit (0.056444). Default: the format's own."
)


def _output_for(path: Path, out_dir: Path | None) -> Path:
    from loligo.io import FORMATS

    name = path.name
    for ext in FORMATS:
        if name.lower().endswith(ext):
            name = name[: -len(ext)]
            break
    return (out_dir or path.parent) / f"{name}.lanim"


def compress_file(src: str, dst: str, error: float, shell: float, profile: str, unit: str | None) -> dict:
    """Compress one file to ``dst``; a dict of figures, or ``{"input", "error"}`` if it could not be done."""
    from loligo.anim.error import measure_error
    from loligo.anim.offline import compress
    from loligo.io import format_of, load_clip, unit_of

    try:
        clip = load_clip(src, unit=unit)
        start = time.perf_counter()
        compressed = compress(clip, error=error, shell=shell, profile=profile, source=Path(src).name,
                              source_format=format_of(src), source_unit=unit_of(src, unit))  # fmt: skip
        seconds = time.perf_counter() - start
        report = measure_error(clip, compressed.decompress(), shell=shell)
        compressed.save(dst)
    except CompressionError as exc:  # about the clip, so the file is named here
        return {"input": src, "error": f"{src}: {exc}"}
    except (LoligoError, OSError) as exc:
        return {"input": src, "error": str(exc)}
    sizes = compressed.sizes()
    return {
        "input": src, "output": dst, "profile": profile, "bones": clip.num_bones, "samples": clip.num_samples,
        "raw_bytes": clip.raw_size, "compressed_bytes": sizes["compressed"], "file_bytes": sizes["total"],
        "ratio": clip.raw_size / sizes["compressed"], "max_error_cm": report.max * 100,
        "p99_error_cm": report.p99 * 100, "seconds": seconds,
    }  # fmt: skip


def _inputs(paths: list[Path]) -> list[Path]:
    from loligo.io import FORMATS

    files: list[Path] = []
    for p in paths:
        if p.is_dir():
            files += sorted(f for f in p.iterdir() if f.is_file() and any(f.name.lower().endswith(e) for e in FORMATS))
        else:
            files.append(p)
    return files


@app.command("compress")
def compress_cmd(
    inputs: list[Path] = typer.Argument(
        ..., help="Clip files (.bvh, .acl.sjson, .gltf/.glb, .npz) or folders of them."
    ),
    output: Path | None = typer.Option(
        None, "-o", "--output", help="Output .lanim file (one input) or folder (several). Default: beside each input."
    ),
    error: str = typer.Option(
        "0.01cm", "--error", help="Error bound: a length such as 0.01cm or 0.1mm (bare numbers are metres)."
    ),
    shell: str = typer.Option(
        "3cm", "--shell", help="Shell distance of the virtual vertices used to measure the error."
    ),
    profile: str = typer.Option(
        "default", "--profile", help="default (guaranteed object-space error) or bitsquid (the post's fixed formats)."
    ),
    unit: str | None = typer.Option(None, "--unit", help=UNIT_HELP),
    jobs: int = typer.Option(0, "--jobs", min=0, help="Parallel processes for several files (0: one per core)."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object per file instead of tables."),
) -> None:
    """Compress clips to .lanim; print raw and compressed size, ratio, max / p99 error and time per file."""
    from loligo.io.units import parse_length

    err_m, shell_m = parse_length(error), parse_length(shell)
    files = _inputs(inputs)
    if not files:
        raise typer.BadParameter("no clip files found", param_hint="INPUTS")
    single = len(files) == 1 and not inputs[0].is_dir()
    if single:
        outs = [output or _output_for(files[0], None)]
    else:
        if output is not None:
            output.mkdir(parents=True, exist_ok=True)
        outs = [_output_for(f, output) for f in files]
    args = [(str(f), str(o), err_m, shell_m, profile, unit) for f, o in zip(files, outs, strict=True)]
    results = []
    if single:
        results.append(compress_file(*args[0]))
    else:
        workers = min(jobs or os.cpu_count() or 1, len(files))
        columns = (TextColumn("compress"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
        with (
            Progress(*columns, console=Console(stderr=True), transient=True) as progress,
            ProcessPoolExecutor(workers) as pool,
        ):
            task = progress.add_task("compress", total=len(files))
            futures = [pool.submit(compress_file, *a) for a in args]
            for fut in as_completed(futures):
                results.append(fut.result())
                progress.advance(task)
        order = {a[0]: i for i, a in enumerate(args)}
        results.sort(key=lambda r: order[r["input"]])
    _report(results, as_json)
    if any("error" in r for r in results):
        raise typer.Exit(2)


def _report(results: list[dict], as_json: bool) -> None:
    if as_json:
        for r in results:
            typer.echo(json_text(r))
        return
    for r in results:
        if "error" in r:
            print_error(r["error"])
    ok = [r for r in results if "error" not in r]
    if not ok:
        return
    table = Table(title="loligo compress")
    for col in (
        "file",
        "profile",
        "raw bytes",
        "compressed",
        "with names",
        "ratio",
        "max error cm",
        "p99 cm",
        "seconds",
    ):
        table.add_column(col, justify="left" if col == "file" else "right")
    for r in ok:
        table.add_row(
            Path(r["input"]).name, r["profile"], f"{r['raw_bytes']:,}", f"{r['compressed_bytes']:,}",
            f"{r['file_bytes']:,}", f"{r['ratio']:.2f}", f"{r['max_error_cm']:.5f}", f"{r['p99_error_cm']:.5f}",
            f"{r['seconds']:.2f}",
        )  # fmt: skip
    if len(ok) > 1:
        raw, comp = sum(r["raw_bytes"] for r in ok), sum(r["compressed_bytes"] for r in ok)
        table.add_row("TOTAL", "", f"{raw:,}", f"{comp:,}", f"{sum(r['file_bytes'] for r in ok):,}",
                      f"{raw / comp:.2f}", f"{max(r['max_error_cm'] for r in ok):.5f}", "",
                      f"{sum(r['seconds'] for r in ok):.2f}")  # fmt: skip
    wide_console().print(table)


@app.command("decompress")
def decompress_cmd(
    src: Path = typer.Argument(..., help="A .lanim file."),
    output: Path = typer.Option(..., "-o", "--output", help="Output clip: .bvh, .acl.sjson or .npz."),
    rate: float | None = typer.Option(
        None, "--rate", min=0.001, help="Sample rate in Hz of the output (default: the clip's own)."
    ),
    unit: str | None = typer.Option(
        None, "--unit", help="File unit of the output (default: the source file's unit, stored in the .lanim)."
    ),
) -> None:
    """Decode a .lanim clip and write it as an ordinary clip file."""
    from loligo.anim.runtime import CompressedClip
    from loligo.io import save_clip

    packed = CompressedClip.load(src)
    clip = packed.decompress(rate)
    save_clip(clip, output, unit=unit if unit is not None or not packed.source_unit else packed.source_unit)
    typer.echo(f"{output}: {clip.num_samples} samples at {clip.sample_rate:g} Hz, {clip.num_bones} bones")


def clip_stats(path: Path) -> dict:
    """Where the bytes of a .lanim file go: parts, key bits by track type, bits per key, keys per track."""
    from loligo.anim.runtime import CompressedClip

    return compressed_clip_stats(CompressedClip.load(path), str(path))


def compressed_clip_stats(cc: CompressedClip, file: str) -> dict:
    """:func:`clip_stats` of a compressed clip in memory (``file`` names it in the result)."""
    from loligo.anim.runtime.layout import ENCODINGS

    lay = cc.layout
    state = cc.decode_keys()
    sizes = cc.sizes()
    by_type = {}
    for s, name in enumerate(SUB_TRACKS):
        sel = lay.sub_track == s
        keys = int(lay.n_keys[sel].sum())
        key_bits = int(state.bits_used[sel, 1].sum())
        by_type[name] = {
            "tracks": int(sel.sum()), "keys": keys, "key_bytes": key_bits / 8,
            "segment_record_bytes": int(state.bits_used[sel, 0].sum()) / 8,
            "bits_per_key": key_bits / keys if keys else 0.0,
        }  # fmt: skip
    keys_per_track = lay.n_keys.astype(float)
    return {
        "file": file, "profile": cc.profile, "bones": len(cc.bone_names), "samples": cc.num_samples,
        "sample_rate": cc.sample_rate, "threshold_cm": cc.threshold * 100, "shell_cm": cc.shell * 100,
        "bytes": sizes, "header_bits": lay.part_bits, "track_kinds": {
            name: {k: int(np.count_nonzero(lay.kinds[:, s] == v)) for k, v in (("default", 0), ("constant", 1),
                   ("animated", 2))} for s, name in enumerate(SUB_TRACKS)},
        "by_track_type": by_type, "jump_frames": len(cc.jump_frames) - 1,
        "encodings": {name: int(np.count_nonzero(lay.encoding == i)) for i, name in enumerate(ENCODINGS)},
        "jump_frame_share": sizes["jump_frames"] / sizes["compressed"],
        "keys_per_track": {"mean": float(keys_per_track.mean()) if keys_per_track.size else 0.0,
                           "min": int(keys_per_track.min()) if keys_per_track.size else 0,
                           "max": int(keys_per_track.max()) if keys_per_track.size else 0},
        "keys_per_track_per_second": float(keys_per_track.mean() / max(cc.duration, 1e-9)) if keys_per_track.size else 0.0,
    }  # fmt: skip


@app.command("stats")
def stats_cmd(
    src: Path = typer.Argument(..., help="A .lanim file."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object instead of tables."),
) -> None:
    """Sizes of a .lanim file by part (header, names, keys by track type, jump frames), bits per key, keys per track."""
    st = clip_stats(src)
    if as_json:
        typer.echo(json_text(st))
        return
    console = plain_console()
    b = st["bytes"]
    console.print(f"{src}: profile {st['profile']}, {st['bones']} bones, {st['samples']} samples at "
                  f"{st['sample_rate']:g} Hz, threshold {st['threshold_cm']:g} cm, shell {st['shell_cm']:g} cm")  # fmt: skip
    parts = Table(title="bytes by part")
    parts.add_column("part")
    parts.add_column("bytes", justify="right")
    parts.add_column("share", justify="right")
    rows = [("header (metadata + track table)", b["header"])]
    rows += [(f"  track table: {k}", v / 8) for k, v in st["header_bits"].items()]
    for name, t in st["by_track_type"].items():
        if t["tracks"]:
            rows += [
                (f"stream: {name} keys", t["key_bytes"]),
                (f"stream: {name} segment records", t["segment_record_bytes"]),
            ]
    rows += [("jump frames", b["jump_frames"]), ("compressed (without names)", b["compressed"]),
             ("names and bind pose", b["names"]), ("file", b["total"])]  # fmt: skip
    for name, v in rows:
        parts.add_row(name, f"{v:,.0f}", f"{v / b['compressed']:.1%}" if b["compressed"] else "")
    console.print(parts)
    tracks = Table(title="tracks")
    for col in ("type", "default", "constant", "animated", "keys", "bits per key"):
        tracks.add_column(col, justify="right")
    for name, t in st["by_track_type"].items():
        k = st["track_kinds"][name]
        tracks.add_row(
            name, str(k["default"]), str(k["constant"]), str(k["animated"]), str(t["keys"]), f"{t['bits_per_key']:.1f}"
        )
    console.print(tracks)
    kp = st["keys_per_track"]
    console.print("animated tracks by encoding: " + ", ".join(f"{k} {v}" for k, v in st["encodings"].items()))
    console.print(f"keys per animated track: mean {kp['mean']:.1f} (min {kp['min']}, max {kp['max']}), "
                  f"{st['keys_per_track_per_second']:.1f} per second; {st['jump_frames']} jump frames "
                  f"({st['jump_frame_share']:.2%} of the compressed size)")  # fmt: skip


@bench_app.command("compression")
def bench_compression(
    profile: str = typer.Option("both", "--profile", help="default, bitsquid or both."),
    error: str = typer.Option("0.01cm", "--error", help="Error bound (default profile) / local threshold (bitsquid)."),
    shell: str = typer.Option("3cm", "--shell", help="Shell distance of the error metric."),
    as_json: bool = typer.Option(False, "--json", help="Print the table as one JSON object."),
) -> None:
    """Compress every shared clip ACL 2.1 was measured on and print ours next to ACL's figures."""
    from loligo.bench import compression_bench
    from loligo.io.units import parse_length

    profiles = ("default", "bitsquid") if profile == "both" else (profile,)
    total = compression_bench.count_clips() * len(profiles)
    with Progress(console=Console(stderr=True), transient=True) as progress:
        task = progress.add_task("bench compression", total=total)
        result = compression_bench.run(profiles=profiles, error=parse_length(error), shell=parse_length(shell),
                                       on_step=lambda _name: progress.advance(task))  # fmt: skip
    if as_json:
        typer.echo(json.dumps(result))
        return
    console = wide_console()
    for prof in profiles:
        table = Table(title=f"profile {prof}: error {result['error_cm']:g} cm, shell {result['shell_cm']:g} cm")
        for col in ("clip", "bones", "samples", "raw", "ours", "with names", "ratio", "max cm", "p99 cm", "s",
                    "ACL bytes", "ACL ratio", "ACL max cm", "ours/ACL"):  # fmt: skip
            table.add_column(col, justify="left" if col == "clip" else "right")
        for r in (r for r in result["rows"] if r["profile"] == prof):
            table.add_row(
                r["clip"], str(r["bones"]), str(r["samples"]), f"{r['raw_bytes']:,}", f"{r['compressed_bytes']:,}",
                f"{r['bytes_with_names']:,}", f"{r['ratio']:.2f}", f"{r['max_error_cm']:.4f}",
                f"{r['p99_error_cm']:.4f}", f"{r['seconds']:.2f}", f"{r['acl_bytes']:,}", f"{r['acl_ratio']:.2f}",
                f"{r['acl_max_error_cm']:.4f}", f"{r['size_vs_acl']:.3f}",
            )  # fmt: skip
        for t in (t for t in result["totals"] if t["profile"] == prof):
            table.add_row(
                f"TOTAL {t['set']}", "", str(t["clips"]), f"{t['raw_bytes']:,}", f"{t['compressed_bytes']:,}",
                f"{t['bytes_with_names']:,}", f"{t['ratio']:.2f}", f"{t['max_error_cm']:.4f}", "",
                f"{t['seconds']:.2f}", f"{t['acl_bytes']:,}", f"{t['acl_ratio']:.2f}", f"{t['acl_max_error_cm']:.4f}",
                f"max {t['worst_size_vs_acl']:.3f}",
            )  # fmt: skip
        console.print(table)
    for t in result["totals"]:
        console.print(f"{t['set']} {t['profile']}: {t['ratio']:.2f} : 1 (ACL {t['acl_ratio']:.2f} : 1), "
                      f"{t['clips_over_threshold']} clips over {result['error_cm']:g} cm, {t['mb_per_s']:.2f} MB raw/s")  # fmt: skip
