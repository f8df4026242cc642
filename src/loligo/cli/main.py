"""Entry point of the ``loligo`` command: builds the typer app from the command modules."""

from __future__ import annotations

import sys

import typer
from rich.console import Console
from rich.text import Text

from loligo import __version__
from loligo.cli.apps import app
from loligo.errors import LoligoError


def _version(value: bool) -> None:
    if value:
        typer.echo(f"loligo {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True, help="Print the version."),
) -> None:
    """loligo command line."""


def _register() -> None:
    # Each command module adds its commands to `app` or `bench_app` (loligo.cli.apps) when imported.
    from loligo.cli import (  # noqa: F401
        bench_gameplay,
        bench_jobs,
        bench_runtime,
        bench_script,
        bench_serialize,
        bench_sjson,
        clips,
        compress,
        demo,
        library,
        profile,
        run,
    )


_register()


def main() -> None:
    """Run the app; a library error becomes one line on stderr and exit code 2, never a traceback."""
    try:
        app()
    except LoligoError as exc:
        # A Text, not markup: messages quote file content such as "[" that rich would parse.
        Console(stderr=True).print(Text.assemble(("error: ", "bold red"), str(exc)), highlight=False, soft_wrap=True)
        sys.exit(2)
