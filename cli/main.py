"""The typer application behind the ``ndt-xr`` console command."""

from __future__ import annotations

import typer

from . import crater_cmd
from . import simulate_cmd

app = typer.Typer(
    name="ndt-xr",
    help="Relaxation of vibrated granular piles (the NDT model): simulate, analyze, estimate.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", help="Print the version and exit."),
) -> None:
    """ndt-xr: profiles of relaxing piles as xarray, the NDT law, and its applications."""
    if version:
        from importlib.metadata import version as v

        typer.echo(v("ndt-xr"))
        raise typer.Exit(0)


app.command("simulate")(simulate_cmd.simulate)
app.command("crater")(crater_cmd.crater)


def main() -> None:  # pragma: no cover - console entry point
    app()
