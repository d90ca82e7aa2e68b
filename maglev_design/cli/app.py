"""The ``maglev`` command: a thin typer root; each command lives in its own module."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from maglev_design import __version__

app = typer.Typer(
    name="maglev",
    help="Magnetic-levitation rig design: from a YAML spec to the linear plant and the controllers.",
    no_args_is_help=True,
    add_completion=False,
    rich_markup_mode=None,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)

SpecArg = Annotated[Path, typer.Argument(help="The rig's YAML spec (e.g. specs/inteco_mls.yaml).", show_default=False)]
SetOpt = Annotated[
    list[str] | None,
    typer.Option("--set", "-s", metavar="NAME=VALUE",
                 help="Override a parameter (x10=6mm, M=15) or any field by dotted path "
                      "(designs.pd.overshoot=70%). Repeatable."),
]


def _version(value: bool) -> None:
    if value:
        typer.echo(f"maglev-design {__version__}")
        raise typer.Exit()


@app.callback()
def root(
    version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True,
                                          help="Show the version and exit.")] = False,
) -> None:
    """Magnetic-levitation rig design: spec -> model -> designs -> discretisations."""


@app.command()
def design(
    spec: SpecArg,
    set_: SetOpt = None,
    json: Annotated[bool, typer.Option("--json", help="Print the JSON document (schema_version 1) instead of tables.")] = False,
    symbolic: Annotated[bool, typer.Option("--symbolic", help="Also show the symbolic Jacobian entries.")] = False,
    only: Annotated[list[str] | None, typer.Option("--design", "-d", metavar="NAME", help="Compute only this design (repeatable).")] = None,
    no_cache: Annotated[bool, typer.Option("--no-cache", help="Recompute even if this exact spec was designed before.")] = False,
) -> None:
    """Linearise the rig at its operating point and compute every design of the spec."""
    from maglev_design.cli import design as command

    raise typer.Exit(command.main(spec, tuple(set_ or ()), json=json, symbolic=symbolic,
                                  only=tuple(only or ()), use_cache=not no_cache))


@app.command()
def validate(spec: SpecArg, set_: SetOpt = None) -> None:
    """Check a spec (and its --set overrides) without designing; every problem is listed."""
    from maglev_design.cli import validate as command

    raise typer.Exit(command.main(spec, tuple(set_ or ())))


@app.command()
def schema(
    kind: Annotated[str, typer.Argument(help="'spec' (the YAML spec format) or 'design' (the --json output).")] = "spec",
) -> None:
    """Print a JSON Schema: of the spec format (for editors) or of the design JSON document."""
    from maglev_design.cli import schema as command

    raise typer.Exit(command.main(kind))


def main() -> None:
    """Console-script entry point."""
    app()
