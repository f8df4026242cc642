"""The typer apps that command modules attach their commands to (kept apart from `main` to avoid cycles)."""

from __future__ import annotations

import typer

app = typer.Typer(
    name="loligo",
    help="The BitSquid low-level animation system: import, compress, inspect and play animation clips.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
bench_app = typer.Typer(help="Benchmarks that print a table (or --json).", no_args_is_help=True)
app.add_typer(bench_app, name="bench")
