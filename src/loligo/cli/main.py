"""Entry point of the ``loligo`` command: builds the typer app from the command modules."""

from __future__ import annotations

import sys

import typer

from loligo import __version__
from loligo.anim import limits
from loligo.cli.apps import app
from loligo.cli.output import print_error
from loligo.errors import LoligoError


def _version(value: bool) -> None:
    if value:
        typer.echo(f"loligo {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True, help="Print the version."),
    max_bone_samples: int = typer.Option(
        limits.DEFAULT_MAX_BONE_SAMPLES,
        "--max-bone-samples",
        min=1,
        help="Largest clip a command decodes, in samples x bones (about 80 bytes each; a guard against files that "
        "claim more than they hold). Give it before the command.",
    ),
) -> None:
    """loligo command line."""
    limits.set_max_bone_samples(max_bone_samples)


def _register() -> None:
    # Each command module adds its commands to `app` or `bench_app` (loligo.cli.apps) when imported.
    from loligo.cli import (  # noqa: F401
        bench_gameplay,
        bench_jobs,
        bench_memory,
        bench_render,
        bench_runtime,
        bench_script,
        bench_serialize,
        bench_sjson,
        clips,
        compress,
        demo,
        library,
        profile,
        render,
        run,
        view,
    )


_register()


def main() -> None:
    """Run the app; a library error becomes one line on stderr and exit code 2, never a traceback."""
    try:
        app()
    except LoligoError as exc:
        print_error(str(exc))
        sys.exit(2)
