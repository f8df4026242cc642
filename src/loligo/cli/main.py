"""Entry point of the ``loligo`` command: builds the typer app from the command modules."""

from __future__ import annotations

import sys

import typer
from rich.console import Console

from loligo import __version__
from loligo.errors import LoligoError

app = typer.Typer(
    name="loligo",
    help="The BitSquid low-level animation system: import, compress, inspect and play animation clips.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
bench_app = typer.Typer(help="Benchmarks that print a table (or --json).", no_args_is_help=True)
app.add_typer(bench_app, name="bench")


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
    # Each command module adds its commands to `app` or `bench_app` when imported.
    pass


_register()


def main() -> None:
    """Run the app; a library error becomes one line on stderr and exit code 2, never a traceback."""
    try:
        code = app(standalone_mode=False)
        sys.exit(code if isinstance(code, int) else 0)
    except LoligoError as exc:
        Console(stderr=True).print(f"[bold red]error:[/] {exc}", highlight=False, soft_wrap=True)
        sys.exit(2)
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    except typer.Abort:
        Console(stderr=True).print("aborted")
        sys.exit(130)
    except Exception as exc:  # click usage errors
        import click

        if isinstance(exc, click.ClickException):
            exc.show()
            sys.exit(2)
        raise
