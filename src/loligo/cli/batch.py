"""What the file commands (compress, decompress, convert) share: the options that say where outputs go and in
which unit inputs are, running the work over many files with a progress bar, and reporting what failed."""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from loligo.cli.output import plain_console, print_error
from loligo.io.outputs import Destination, Input, collect_inputs
from loligo.io.unit_map import UnitMap
from loligo.io.units import UNIT_HELP

OUTPUT = typer.Option(
    None, "-o", "--output", help="Output file (one input) or folder (a trailing / or an existing folder). "
    "Default: the current folder.",
)  # fmt: skip
OUTPUT_DIR = typer.Option(None, "--output-dir", help="Folder for the outputs (created if missing).")
FORCE = typer.Option(False, "--force", help="Replace output files that exist (default: refuse).")
RECURSIVE = typer.Option(
    False, "-r", "--recursive", help="Also the subfolders of the folders given (outputs keep their subfolders)."
)
QUIET = typer.Option(False, "-q", "--quiet", help="No progress bar and no table: only errors and warnings.")
UNIT = typer.Option(None, "--unit", help=UNIT_HELP)
UNIT_MAP = typer.Option(
    None, "--unit-map", help="A file of 'GLOB UNIT' lines giving the unit of each input (first match; "
    "others: --unit). See docs/cli.md.",
)  # fmt: skip
CLIP = typer.Option(None, "--clip", help="One animation of a multi-animation file, by name or index (default: all).")

err_console = plain_console(stderr=True)


@dataclasses.dataclass(frozen=True)
class Plan:
    """The inputs, where their outputs go, and the unit of each input."""

    inputs: list[Input]
    destination: Destination
    units: list[str | float | None]


def plan(
    paths: list[Path], suffixes: tuple[str, ...], output: str | None, output_dir: str | None, force: bool,
    recursive: bool, unit: str | None, unit_map: Path | None,
) -> Plan:  # fmt: skip
    """Resolve the options every file command shares (a :class:`LoligoError` for an impossible request)."""
    inputs = collect_inputs(paths, suffixes, recursive)
    if not inputs:
        raise typer.BadParameter(f"no files ending in {', '.join(suffixes)} found", param_hint="INPUTS")
    destination = Destination.from_options(output, output_dir, force, len(inputs))
    rules = UnitMap.load(unit_map) if unit_map is not None else None
    units = [(rules.unit_for(i.path) if rules else None) or unit for i in inputs]
    return Plan(inputs, destination, units)


def run(
    work: Callable[..., list[dict]], calls: list[tuple[Any, ...]], what: str, quiet: bool, jobs: int = 1
) -> list[dict]:
    """``work(*call)`` for every call, in ``jobs`` processes when more than one (0: one per core), with a
    progress bar on stderr for several files; the records in the order of the calls."""
    workers = min(jobs or os.cpu_count() or 1, len(calls))
    columns = (TextColumn(what), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
    done: dict[int, list[dict]] = {}
    with Progress(*columns, console=err_console, transient=True, disable=quiet or len(calls) < 2) as progress:
        task = progress.add_task(what, total=len(calls))
        if workers < 2:
            for i, call in enumerate(calls):
                done[i] = work(*call)
                progress.advance(task)
        else:
            with ProcessPoolExecutor(workers) as pool:
                futures = {pool.submit(work, *call): i for i, call in enumerate(calls)}
                for fut in as_completed(futures):
                    done[futures[fut]] = fut.result()
                    progress.advance(task)
    return [r for i in range(len(calls)) for r in done[i]]


def report_problems(results: list[dict]) -> bool:
    """Print every error and warning on stderr, one line each; True if any input failed."""
    for r in results:
        if "warning" in r:
            print_error(r["warning"], "warning:")
        if "error" in r:
            print_error(r["error"])
    return any("error" in r for r in results)
