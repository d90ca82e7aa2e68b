"""The ``maglev`` command: a thin typer root; each command lives in its own module."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

import typer
from typer.core import TyperCommand

from maglev_design import __version__


class _Command(TyperCommand):
    """A command whose usage line reads ``maglev design [OPTIONS] SPEC`` (typer writes a required
    argument as ``{SPEC}``, which no other tool does)."""

    def collect_usage_pieces(self, ctx) -> list[str]:
        return [
            p[1:-1] if p.startswith("{") and p.endswith("}") else p
            for p in super().collect_usage_pieces(ctx)
        ]


app = typer.Typer(
    name="maglev",
    help="Magnetic-levitation rig design: from a YAML spec to the linear plant and the controllers.",
    no_args_is_help=False,  # the root callback prints the help on stdout, exit 0
    add_completion=True,
    rich_markup_mode=None,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)

SpecArg = Annotated[
    Path,
    typer.Argument(
        metavar="SPEC", help="The rig's YAML spec (e.g. specs/inteco_mls.yaml).", show_default=False
    ),
]
SetOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--set",
        "-s",
        metavar="NAME=VALUE",
        help="Override a parameter (x10=6mm, M=15) or any field by dotted path "
        "(designs.pd.overshoot=70%). Repeatable.",
    ),
]


def _version(value: bool) -> None:
    if value:
        typer.echo(f"maglev-design {__version__}")
        raise typer.Exit()


@app.callback(invoke_without_command=True)
def root(
    ctx: typer.Context,
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_version, is_eager=True, help="Show the version and exit."
        ),
    ] = False,
) -> None:
    """Magnetic-levitation rig design: spec -> model -> designs -> discretisations."""
    if ctx.invoked_subcommand is None:  # `maglev` alone: the help, on stdout, exit 0
        typer.echo(ctx.get_help())
        raise typer.Exit()


#: the choices of the enumerated options (tests/test_cli_conventions.py checks them against the
#: core's tuples: emit/plots.py KINDS, discretize.py METHODS, emit/c_header precisions)
PlotKind = Literal["bode", "nyquist", "rlocus", "step", "pzmap", "all"]
Precision = Literal["float", "double", "q15", "q31"]
IMPLEMENTATIONS = ("continuous", "backward_euler", "forward_euler", "tustin", "zoh", "matched")
#: ``simulate --implementation c[:METHOD]``: the emitted C controller in the loop (docs/c_header.md)
C_IMPLEMENTATIONS = ("c", "c:METHOD")


def deprecated(old: str, new: str) -> None:
    """A warning on stderr for an old option spelling (kept, hidden, until version 0.2)."""
    from maglev_design.cli.console import warn

    warn(f"{old} is deprecated, use {new} (the old spelling goes in maglev-design 0.2)")


def pick(new, old, old_name: str, new_name: str):
    """The value of an option given by its new or its (hidden, deprecated) old spelling."""
    if old is not None:
        deprecated(old_name, new_name)
        if new is None:
            return old
    return new


_DesignJson = Annotated[
    bool,
    typer.Option("--json", help="Print the JSON document (schema_version 1) instead of tables."),
]

_Json = Annotated[
    bool, typer.Option("--json", help="Print the results as one JSON document instead of text.")
]

_Symbolic = Annotated[
    bool, typer.Option("--symbolic", help="Also show the symbolic Jacobian entries.")
]

_OnlyDesigns = Annotated[
    list[str] | None,
    typer.Option("--design", "-d", metavar="NAME", help="Compute only this design (repeatable)."),
]

_NoCache = Annotated[
    bool,
    typer.Option("--no-cache", help="Recompute even if this exact spec was designed before."),
]

_EmitC = Annotated[
    Path | None,
    typer.Option(
        "--emit-c",
        metavar="FILE.h",
        help="Write a C99 header FILE.h (and FILE.c) with every discrete design.",
    ),
]

_OutDir = Annotated[
    Path | None,
    typer.Option(
        "--out",
        metavar="DIR",
        help="Directory for the generated files (created if missing). Alone: the C files "
        "DIR/<prefix>.h and .c and the stages' netlists; with --bom: the BOM's netlists only.",
    ),
]

_Precision = Annotated[
    Precision, typer.Option("--precision", help="Number format of the C controllers.")
]

_Prefix = Annotated[
    str | None,
    typer.Option("--prefix", metavar="NAME", help="C identifier prefix (default: the spec name)."),
]

_AllowUnsafe = Annotated[
    bool,
    typer.Option(
        "--allow-unsafe",
        help="Write the C files even when a controller's sampled loop is unstable or "
        "quantisation breaks it (the header then carries a #warning and an UNSAFE block).",
    ),
]

_Bom = Annotated[
    Path | None,
    typer.Option(
        "--bom",
        metavar="FILE.csv",
        help="Write the component list of the analog stages as CSV "
        "(with --out DIR also the stages' ngspice netlists DIR/<stage>.cir; no C files).",
    ),
]


_BomFormat = Annotated[
    str,
    typer.Option(
        "--bom-format",
        metavar="stages|kicad|jlcpcb",
        help="Format of --bom: 'stages' (default: one row per part of each stage, as before), "
        "'kicad' (grouped, board designators R1..Rn, C1..Cn, U1..Un, KiCad footprints) or "
        "'jlcpcb' (Comment, Designator, Footprint, LCSC Part #).",
    ),
]


@app.command(cls=_Command)
def design(
    spec: SpecArg,
    set_: SetOpt = None,
    json: _DesignJson = False,
    symbolic: _Symbolic = False,
    only: _OnlyDesigns = None,
    no_cache: _NoCache = False,
    emit_c: _EmitC = None,
    out_dir: _OutDir = None,
    precision: _Precision = "float",
    prefix: _Prefix = None,
    bom: _Bom = None,
    allow_unsafe: _AllowUnsafe = False,
    bom_format: _BomFormat = "stages",
) -> None:
    """Linearise the rig at its operating point and compute every design of the spec."""
    from maglev_design.cli import design as command

    raise typer.Exit(
        command.main(
            spec,
            tuple(set_ or ()),
            json=json,
            symbolic=symbolic,
            only=tuple(only or ()),
            use_cache=not no_cache,
            emit_c=emit_c,
            out_dir=out_dir,
            precision=precision,
            prefix=prefix,
            bom=bom,
            allow_unsafe=allow_unsafe,
            bom_format=bom_format,
        )
    )


@app.command(cls=_Command)
def validate(spec: SpecArg, set_: SetOpt = None, json: _Json = False) -> None:
    """Check a spec (and its --set overrides) without designing; every problem is listed."""
    from maglev_design.cli import validate as command

    raise typer.Exit(command.main(spec, tuple(set_ or ()), json=json))


_FiguresDir = Annotated[
    Path | None,
    typer.Option(
        "--out",
        metavar="DIR",
        help="Draw data and fitted curves into DIR/<fit>.png (needs matplotlib).",
    ),
]
_OldPlotDir = Annotated[
    Path | None, typer.Option("--plot", metavar="DIR", hidden=True, help="Old name of --out.")
]


@app.command(cls=_Command)
def identify(
    spec: SpecArg,
    set_: SetOpt = None,
    json: Annotated[
        bool,
        typer.Option(
            "--json", help="Print the JSON document (schema_version, spec, identification)."
        ),
    ] = False,
    out_dir: _FiguresDir = None,
    plot: _OldPlotDir = None,
) -> None:
    """Fit the spec's lab measurement tables: the thesis' methods beside least squares."""
    from maglev_design.cli import identify as command

    figures = pick(out_dir, plot, "--plot DIR", "--out DIR")
    raise typer.Exit(command.main(spec, tuple(set_ or ()), json=json, plot=figures))


@app.command(cls=_Command)
def schema(
    kind: Annotated[
        str,  # checked by cli/schema.py, whose message names both choices
        typer.Argument(
            metavar="KIND",
            help="One of: spec (the YAML spec format), design (the --json output).",
        ),
    ] = "spec",
    generate: Annotated[
        bool,
        typer.Option(
            "--generate",
            help="Print the spec schema generated from the design-kind and topology records "
            "instead of the shipped file.",
        ),
    ] = False,
) -> None:
    """Print a JSON Schema: of the spec format (for editors) or of the design JSON document."""
    from maglev_design.cli import schema as command

    raise typer.Exit(command.main(kind, generate=generate))


_SimDesigns = Annotated[
    list[str] | None,
    typer.Option(
        "--design",
        "-d",
        metavar="NAME",
        help="Simulate only this design (repeatable; default: all).",
    ),
]

_TEnd = Annotated[
    str | None,
    typer.Option(
        "--t-end",
        metavar="TIME",
        help="Simulated time, e.g. 2s (default: long enough for the design to settle).",
    ),
]

_Ref = Annotated[
    str | None,
    typer.Option(
        "--ref",
        metavar="PROFILE",
        help='Reference, e.g. "8mm + 2mm*square(0.5Hz)", "y0 + 0.1mm*step(0.05s)" (default: a small step).',
    ),
]

_SimCsv = Annotated[
    Path | None,
    typer.Option(
        "--csv", metavar="FILE", help="Write the trajectories (nonlinear and linear) as CSV."
    ),
]

_Implementation = Annotated[
    str | None,
    typer.Option(
        "--implementation",
        metavar="|".join(IMPLEMENTATIONS + C_IMPLEMENTATIONS),
        help="s-plane designs: the continuous law (default) or one of its discretisations; "
        "c (c:METHOD): the emitted C controller, compiled, in the loop.",
    ),
]

_Delay = Annotated[
    str | None,
    typer.Option(
        "--delay", metavar="TIME", help="Computation delay of a sampled law (0..T), e.g. 0.5ms."
    ),
]

_Cases = Annotated[
    bool, typer.Option("--cases", help="Also simulate every parameter case of the spec.")
]

_SimJson = _Json

_SimFormat = Annotated[
    Precision,
    typer.Option("--format", help="Number format of the C controller (--implementation c)."),
]
_SimUnsafe = Annotated[
    bool,
    typer.Option(
        "--allow-unsafe",
        help="--implementation c: run a controller the C export refuses (it will misbehave).",
    ),
]


@app.command(cls=_Command)
def simulate(
    spec: SpecArg,
    set_: SetOpt = None,
    design: _SimDesigns = None,
    t_end: _TEnd = None,
    ref: _Ref = None,
    csv: _SimCsv = None,
    implementation: _Implementation = None,
    delay: _Delay = None,
    cases: _Cases = False,
    json: _SimJson = False,
    fmt: _SimFormat = "float",
    allow_unsafe: _SimUnsafe = False,
) -> None:
    """Simulate designs on the nonlinear model (limits, valid range) and compare with the linear prediction."""
    from maglev_design.cli import simulate as command

    raise typer.Exit(
        command.main(
            spec,
            tuple(set_ or ()),
            design=tuple(design or ()),
            t_end=t_end,
            ref=ref,
            csv=csv,
            implementation=implementation,
            delay=delay,
            cases=cases,
            json=json,
            fmt=fmt,
            allow_unsafe=allow_unsafe,
        )
    )


@app.command(cls=_Command)
def plot(
    spec: SpecArg,
    design: Annotated[
        str, typer.Option("--design", "-d", metavar="NAME", help="The design to plot.")
    ],
    kind: Annotated[
        PlotKind,
        typer.Option("--kind", "-k", help="The figure (all: every kind, FILE_<kind>.ext)."),
    ],
    output: Annotated[
        Path | None,
        typer.Option("--output", "-o", metavar="FILE", help="Output image (.png, .svg or .pdf)."),
    ] = None,
    old_out: Annotated[
        Path | None,
        typer.Option("--out", metavar="FILE", hidden=True, help="Old name of --output."),
    ] = None,
    set_: SetOpt = None,
) -> None:
    """Plot a design: root locus, Bode, Nyquist, step responses (linear and nonlinear) or pole-zero map."""
    from maglev_design.cli import plot as command

    out_file = pick(output, old_out, "plot --out FILE", "-o/--output FILE")
    if out_file is None:
        raise typer.BadParameter("an output file is required", param_hint="'-o' / '--output'")
    raise typer.Exit(
        command.main(spec, tuple(set_ or ()), design=design, kind=kind, out_file=out_file)
    )


@app.command(cls=_Command)
def report(
    spec: SpecArg,
    out_dir: Annotated[
        Path | None,
        typer.Option("--out", metavar="DIR", help="Directory for report.html and report.md."),
    ] = None,
    old_o: Annotated[
        Path | None, typer.Option("-o", metavar="DIR", hidden=True, help="Old name of --out.")
    ] = None,
    set_: SetOpt = None,
    no_sim: Annotated[
        bool, typer.Option("--no-sim", help="Skip the nonlinear simulations.")
    ] = False,
) -> None:
    """Write one self-contained HTML (and Markdown) report of every design of the spec."""
    from maglev_design.cli import report as command

    folder = pick(out_dir, old_o, "report -o DIR", "--out DIR")
    if folder is None:
        raise typer.BadParameter("an output directory is required", param_hint="'--out'")
    raise typer.Exit(command.main(spec, tuple(set_ or ()), out_dir=folder, simulate=not no_sim))


@app.command(cls=_Command)
def sweep(
    spec: SpecArg,
    design: Annotated[
        str, typer.Option("--design", "-d", metavar="NAME", help="The design to evaluate.")
    ],
    over: Annotated[
        list[str],
        typer.Option(
            "--over",
            metavar="P=LO..HI:N",
            help="A parameter grid axis, e.g. M=1kg..30kg:50 (repeatable).",
        ),
    ],
    set_: SetOpt = None,
    csv: Annotated[
        Path | None, typer.Option("--csv", metavar="FILE", help="Write every grid point as CSV.")
    ] = None,
    plot_file: Annotated[
        Path | None, typer.Option("--plot", metavar="FILE", help="Heat map (.png or .svg).")
    ] = None,
    jobs: Annotated[
        int,
        typer.Option(
            "--jobs",
            "-j",
            min=1,
            help="Processes sharing the grid's chunks (this one and N-1 forked). On a small "
            "grid or a busy machine more jobs may well be slower (measure with -j 1 first).",
        ),
    ] = 1,
    worst: Annotated[
        int, typer.Option("--worst", metavar="N", help="Rows of the worst-points table.")
    ] = 5,
    json: _Json = False,
    frozen_blocks: Annotated[
        bool,
        typer.Option(
            "--frozen-blocks",
            help="Keep the loop blocks at the nominal operating point (as the thesis' design "
            "assumes) instead of following each grid point's (blocks.*.schedule).",
        ),
    ] = False,
) -> None:
    """Evaluate a design over a parameter grid: stability, margins, damping, dominant poles, step figures."""
    from maglev_design.cli import sweep as command

    raise typer.Exit(
        command.main(
            spec,
            tuple(set_ or ()),
            design=design,
            over=tuple(over),
            csv=csv,
            plot_file=plot_file,
            jobs=jobs,
            worst=worst,
            json=json,
            frozen_blocks=frozen_blocks,
        )
    )


#: BLAS/OpenMP thread pools: the matrices of a design are at most a few dozen rows, so a second
#: OpenBLAS thread only adds spin-up and contention (it tripled the CPU of the step responses,
#: issue 17).  Set before numpy is first imported; a user's own setting wins.
SINGLE_THREAD = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
_Uncertainty = Annotated[
    Path | None,
    typer.Option(
        "--uncertainty", metavar="FILE", help="The uncertainty section in a file of its own."
    ),
]
_Scheduler = Annotated[
    str | None,
    typer.Option(
        "--scheduler", metavar="ADDRESS", help="A Dask scheduler (default: this process)."
    ),
]
_Nonlinear = Annotated[
    int,
    typer.Option(
        "--nonlinear", metavar="K", min=0, help="Simulate the K worst samples (nonlinear)."
    ),
]


@app.command(cls=_Command)
def tolerance(
    spec: SpecArg,
    design: Annotated[str, typer.Option("--design", "-d", metavar="NAME", help="The design.")],
    samples: Annotated[int, typer.Option("--samples", "-n", min=1, help="Samples.")] = 1000,
    seed: Annotated[int, typer.Option("--seed", min=0, help="Seed of the sampling.")] = 0,
    uncertainty: _Uncertainty = None,
    scheduler: _Scheduler = None,
    chunk: Annotated[int, typer.Option("--chunk", min=1, help="Samples per task.")] = 5000,
    ideal: Annotated[
        bool, typer.Option("--ideal", help="The designed controller, not the stages.")
    ] = False,
    nonlinear: _Nonlinear = 0,
    worst: Annotated[
        int, typer.Option("--worst", metavar="K", min=0, help="Worst samples shown.")
    ] = 5,
    set_: SetOpt = None,
    csv: Annotated[
        Path | None, typer.Option("--csv", metavar="FILE", help="Every sample as CSV.")
    ] = None,
    plot_file: Annotated[
        Path | None,
        typer.Option("--plot", metavar="FILE", help="Histograms and worst steps (.png, .svg)."),
    ] = None,
    json: _Json = False,
) -> None:
    """Tolerance study: yield, figure distributions and sensitivities of a built design."""
    from maglev_design.cli import tolerance as command

    raise typer.Exit(
        command.main(
            spec, tuple(set_ or ()), design=design, samples=samples, seed=seed,
            uncertainty=uncertainty, scheduler=scheduler, chunk=chunk, ideal=ideal,
            nonlinear=nonlinear, worst=worst, csv=csv, plot_file=plot_file, json=json,
        )
    )  # fmt: skip


def main() -> None:
    """Console-script entry point."""
    import os

    for name in SINGLE_THREAD:
        os.environ.setdefault(name, "1")
    app()
