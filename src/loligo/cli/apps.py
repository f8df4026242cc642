"""The typer apps that command modules attach their commands to (kept apart from `main` to avoid cycles)."""

from __future__ import annotations

import typer
import typer.core

_type_label = typer.core.TyperOption.display_type_rich


def _option_type(self: typer.core.TyperOption, ctx: typer.core._click.Context) -> str | None:
    # typer prints "<bool>" beside every on/off flag, which reads as if the flag took a value.
    return None if self.is_flag else _type_label(self, ctx)


typer.core.TyperOption.display_type_rich = _option_type  # type: ignore[method-assign]

app = typer.Typer(
    name="loligo",
    help="The BitSquid low-level animation system: import, compress, inspect and play animation clips.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
bench_app = typer.Typer(help="Benchmarks that print a table (or --json).", no_args_is_help=True)
app.add_typer(bench_app, name="bench")
