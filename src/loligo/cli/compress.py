"""``loligo compress``, ``loligo decompress``, ``loligo stats`` and ``loligo bench compression``."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import typer
from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from loligo.cli import batch
from loligo.cli.apps import app, bench_app
from loligo.cli.output import json_text, plain_console, wide_console
from loligo.io.convert import ConvertOptions
from loligo.io.units import LENGTH_HELP, UNIT_HELP, describe_unit, parse_length


def _unit_name(metres: float) -> str:
    return describe_unit(metres).split(" (")[0]


@app.command("compress")
def compress_cmd(
    inputs: list[Path] = typer.Argument(
        ..., help="Clip files (.bvh, .acl.sjson, .gltf/.glb, .npz) or folders of them."
    ),
    output: str | None = batch.OUTPUT,
    output_dir: str | None = batch.OUTPUT_DIR,
    error: str = typer.Option("0.01cm", "--error", help=f"Error bound, {LENGTH_HELP} (0.01cm, 0.1mm)."),
    shell: str = typer.Option(
        "3cm", "--shell", help=f"Shell distance of the virtual vertices used to measure the error, {LENGTH_HELP}."
    ),
    profile: str = typer.Option(
        "default", "--profile", help="default (guaranteed object-space error) or bitsquid (the post's fixed formats)."
    ),
    allow_miss: bool = typer.Option(
        False, "--allow-miss", help="Exit 0 even when a clip's error is over the bound (the bitsquid profile)."
    ),
    unit: str | None = batch.UNIT,
    unit_map: Path | None = batch.UNIT_MAP,
    clip: str | None = batch.CLIP,
    recursive: bool = batch.RECURSIVE,
    force: bool = batch.FORCE,
    jobs: int = typer.Option(0, "--jobs", min=0, help="Parallel processes for several files (0: one per core)."),
    quiet: bool = batch.QUIET,
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object per clip instead of tables."),
) -> None:
    """Compress clips to .lanim (every animation of a file, one .lanim each, unless --clip); print sizes, ratio,
    max / p99 error and time per clip. Exit 2 if a file failed, 1 if a clip missed the bound (see --allow-miss)."""
    from loligo.anim.offline.files import CompressOptions, compress_file
    from loligo.io import FORMATS

    opts = CompressOptions(error=parse_length(error), shell=parse_length(shell), profile=profile, clip=clip)
    work = batch.plan(inputs, tuple(FORMATS), output, output_dir, force, recursive, unit, unit_map)
    calls = [(item, work.destination, replace(opts, unit=u)) for item, u in zip(work.inputs, work.units, strict=True)]
    results = batch.run(compress_file, calls, "compress", quiet, jobs)
    if as_json:
        for r in results:
            typer.echo(json_text(r))
    failed = batch.report_problems(results)
    ok = [r for r in results if "error" not in r]
    if not as_json and not quiet and ok:
        _table(ok)
    missed = [r for r in ok if not r["bound_met"]]
    for r in missed:
        batch.err_console.print(
            f"bound missed: {r['output']}: max error {r['max_error_cm']:.4g} cm, over the {r['error_bound_cm']:g} cm "
            f"asked ({r['profile']} profile{': its fixed formats go no finer' if r['profile'] == 'bitsquid' else ''})",
            highlight=False, markup=False, soft_wrap=True,
        )  # fmt: skip
    if failed:
        raise typer.Exit(2)
    if missed and not allow_miss:
        raise typer.Exit(1)


def _table(ok: list[dict]) -> None:
    table = Table(title="loligo compress")
    columns = ("file", "clip", "unit", "profile", "raw bytes", "compressed", "with names", "ratio", "max error cm",
               "p99 cm", "seconds")  # fmt: skip
    for col in columns:
        table.add_column(col, justify="left" if col in ("file", "clip", "unit") else "right")
    for r in ok:
        table.add_row(
            Path(r["output"]).name, r["clip"], _unit_name(r["unit_m"]), r["profile"], f"{r['raw_bytes']:,}",
            f"{r['compressed_bytes']:,}", f"{r['file_bytes']:,}", f"{r['ratio']:.2f}", f"{r['max_error_cm']:.5f}",
            f"{r['p99_error_cm']:.5f}", f"{r['seconds']:.2f}",
        )  # fmt: skip
    if len(ok) > 1:
        raw, comp = sum(r["raw_bytes"] for r in ok), sum(r["compressed_bytes"] for r in ok)
        table.add_row("TOTAL", "", "", "", f"{raw:,}", f"{comp:,}", f"{sum(r['file_bytes'] for r in ok):,}",
                      f"{raw / comp:.2f}", f"{max(r['max_error_cm'] for r in ok):.5f}", "",
                      f"{sum(r['seconds'] for r in ok):.2f}")  # fmt: skip
    wide_console().print(table)


@app.command("decompress")
def decompress_cmd(
    inputs: list[Path] = typer.Argument(..., help=".lanim files or folders of them."),
    output: str | None = batch.OUTPUT,
    output_dir: str | None = batch.OUTPUT_DIR,
    to: str | None = typer.Option(
        None, "--to", help="Format of the outputs in a folder: .bvh, .acl.sjson or .npz (default: the source's)."
    ),
    rate: float | None = typer.Option(
        None, "--rate", min=0.001, help="Sample rate in Hz of the output (default: the clip's own)."
    ),
    unit: str | None = typer.Option(
        None,
        "--unit",
        help="File unit of the output (default: the source file's, stored in the .lanim). "
        + UNIT_HELP.split(". ", 1)[0]
        + ".",
    ),  # fmt: skip
    recursive: bool = batch.RECURSIVE,
    force: bool = batch.FORCE,
    quiet: bool = batch.QUIET,
) -> None:
    """Decode .lanim clips and write them as ordinary clip files, in the source file's unit."""
    from loligo.io import LANIM

    _convert(inputs, (LANIM,), output, output_dir, force, recursive, quiet, None, None,
             ConvertOptions(to=_suffix(to), out_unit=unit, rate=rate))  # fmt: skip


@app.command("convert")
def convert_cmd(
    inputs: list[Path] = typer.Argument(
        ..., help="Clip files (.bvh, .gltf, .glb, .acl.sjson, .npz, .lanim) or folders of them."
    ),
    output: str | None = batch.OUTPUT,
    output_dir: str | None = batch.OUTPUT_DIR,
    to: str | None = typer.Option(
        None, "--to", help="Format of the outputs in a folder: .bvh, .acl.sjson or .npz (needed unless -o FILE)."
    ),
    unit: str | None = typer.Option(None, "--unit", help="Unit of the inputs. " + UNIT_HELP),
    unit_map: Path | None = batch.UNIT_MAP,
    out_unit: str | None = typer.Option(
        None, "--out-unit", help="Unit of the outputs (default: the format's own, or the input's if the same format)."
    ),
    rate: float | None = typer.Option(
        None, "--rate", min=0.001, help="Hz to resample keyframed glTF clips at (default 30)."
    ),
    clip: str | None = batch.CLIP,
    recursive: bool = batch.RECURSIVE,
    force: bool = batch.FORCE,
    quiet: bool = batch.QUIET,
) -> None:
    """Convert clips between the formats (every animation of a glTF file unless --clip); prints what was written."""
    from loligo.io import FORMATS, LANIM

    _convert(inputs, (*FORMATS, LANIM), output, output_dir, force, recursive, quiet, unit, unit_map,
             ConvertOptions(to=_suffix(to), out_unit=out_unit, rate=rate, clip=clip))  # fmt: skip


def _suffix(to: str | None) -> str | None:
    from loligo.io import WRITABLE

    if to is None:
        return None
    ext = "." + to.lower().lstrip(".")
    ext = {".acl": ".acl.sjson", ".sjson": ".acl.sjson"}.get(ext, ext)
    if ext not in WRITABLE:
        raise typer.BadParameter(f"{to!r}: expected one of {', '.join(WRITABLE)}", param_hint="--to")
    return ext


def _convert(
    inputs: list[Path], suffixes: tuple[str, ...], output: str | None, output_dir: str | None, force: bool,
    recursive: bool, quiet: bool, unit: str | None, unit_map: Path | None, opts: ConvertOptions,
) -> None:  # fmt: skip
    from loligo.io.convert import convert_file

    work = batch.plan(inputs, suffixes, output, output_dir, force, recursive, unit, unit_map)
    calls = [(item, work.destination, replace(opts, unit=u)) for item, u in zip(work.inputs, work.units, strict=True)]
    results = batch.run(convert_file, calls, "write", quiet)
    failed = batch.report_problems(results)
    if not quiet:
        for r in (r for r in results if "error" not in r):
            typer.echo(f"wrote {r['output']}: {r['bones']} bones, {r['samples']} samples at "
                       f"{r['sample_rate_hz']:g} Hz, unit {describe_unit(r['unit_m'])}")  # fmt: skip
    if failed:
        raise typer.Exit(2)


@app.command("stats")
def stats_cmd(
    src: Path = typer.Argument(..., help="A .lanim file."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object instead of tables."),
) -> None:
    """Sizes of a .lanim file by part (header, names, keys by track type, jump frames), bits per key, keys per track."""
    from loligo.anim.runtime import CompressedClip
    from loligo.anim.runtime.stats import clip_stats

    st = {"file": str(src), **clip_stats(CompressedClip.load(src))}
    if as_json:
        typer.echo(json_text(st))
        return
    console = plain_console()
    b = st["bytes"]
    source = f"{st['source'] or 'unknown source'}"
    if st["source_unit_m"]:
        source += f", {st['source_format']} in {describe_unit(st['source_unit_m'])}"
    console.print(f"{src}: profile {st['profile']}, {st['bones']} bones, {st['samples']} samples at "
                  f"{st['sample_rate']:g} Hz, threshold {st['threshold_cm']:g} cm, shell {st['shell_cm']:g} cm; "
                  f"from {source}")  # fmt: skip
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
    error: str = typer.Option(
        "0.01cm", "--error", help=f"Error bound (default profile) / local threshold (bitsquid), {LENGTH_HELP}."
    ),
    shell: str = typer.Option("3cm", "--shell", help=f"Shell distance of the error metric, {LENGTH_HELP}."),
    as_json: bool = typer.Option(False, "--json", help="Print the table as one JSON object."),
) -> None:
    """Compress every shared clip ACL 2.1 was measured on and print ours next to ACL's figures."""
    from loligo.bench import compression_bench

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
