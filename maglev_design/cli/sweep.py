"""``maglev sweep SPEC --design NAME --over M=1kg..30kg:50``: a design over a parameter grid."""

from __future__ import annotations

import math
import sys
from pathlib import Path

from maglev_design.cli.console import IMPOSSIBLE, OK, err, print_json, run_command
from maglev_design.cli.output import Outputs


def _f(x: float, fmt: str = ".4g", unit: str = "") -> str:
    if x is None or not math.isfinite(x):
        return "inf" if x == math.inf else "-"
    return f"{x:{fmt}}{unit}"


def _axis_value(value: float, axis) -> str:
    """A grid value in engineering units of the parameter (``0.002`` m -> ``2 mm``)."""
    from maglev_design.spec.units import format_quantity

    try:
        return format_quantity(float(value), axis.unit or "")
    except ValueError:
        return f"{value:.4g} {axis.unit}".rstrip()


def render(res, count: int, con) -> None:
    from rich.table import Table

    n_ok = int(res.stable.sum())
    con.print(
        f"Sweep of {res.design}: {res.size} points over "
        + " × ".join(
            f"{a.name} {_axis_value(a.values.min(), a)}..{_axis_value(a.values.max(), a)} "
            f"({a.values.size})"
            for a in res.axes
        )
        + f"; stable at {n_ok} of {res.size}",
        style="bold",
    )
    if int((~res.valid).sum()):
        con.print(f"no equilibrium inside the bounds at {int((~res.valid).sum())} points")
    t = Table(
        title=f"Worst {min(count, res.size)} points", title_justify="left", header_style="bold"
    )
    for c in (
        *[a.name for a in res.axes],
        "stable",
        "dominant pole",
        "min ζ",
        "PM",
        "GM up",
        "GM down",
        "overshoot",
        "settling",
    ):
        t.add_column(c)
    for i in res.worst(count):
        d = res.dominant[i]
        t.add_row(
            *[_axis_value(res.points[a.name][i], a) for a in res.axes],
            "yes" if res.stable[i] else ("NO" if res.valid[i] else "no equilibrium"),
            f"{d.real:.4g} ± j{abs(d.imag):.4g}" if abs(d.imag) > 0 else f"{d.real:.4g}",
            _f(res.damping[i]),
            _f(res.phase_margin[i], ".3g", "°"),
            _f(res.gain_margin_up[i], ".3g", " dB"),
            _f(res.gain_margin_down[i], ".3g", " dB"),
            _f(100 * res.overshoot[i], ".4g", " %"),
            _f(res.settling_time[i], ".4g", " s"),
        )
    con.print(t)


def main(
    spec_path: Path,
    overrides: tuple[str, ...],
    *,
    design: str,
    over: tuple[str, ...],
    csv: Path | None,
    plot_file: Path | None,
    jobs: int,
    worst: int,
    json: bool = False,
    frozen_blocks: bool = False,
) -> int:
    def body() -> int:
        from maglev_design.cli.reuse import option_tag, reuse, spec_key
        from maglev_design.cli.simulate import load_checked
        from maglev_design.errors import UsageError
        from maglev_design.sim.sweep import parse_axis

        if not over:
            raise UsageError("--over NAME=LOW..HIGH:N is required (e.g. --over M=1kg..30kg:50)")
        Outputs.file(csv, "--csv")
        Outputs.file(plot_file, "--plot", (".png", ".svg"))
        spec = load_checked(spec_path, overrides, (design,))
        axes = [parse_axis(o, spec) for o in over]
        if len({a.name for a in axes}) != len(axes):
            raise UsageError("--over: each parameter can be swept once")

        def compute():
            from maglev_design.pipeline import run

            err(f"designing {design} (spec changed or not cached) ...")
            dr = run(spec, (design,))
            return _sweep_with_progress(dr, design, axes, jobs, spec_path, overrides, frozen_blocks)

        key = spec_key(spec_path, overrides, (design,))
        tag = option_tag(f"sweep-{design}", {"over": list(over), "frozen_blocks": frozen_blocks})
        res = reuse(key, tag, f"sweep of {design}", compute)
        _write_files(res, csv, plot_file)
        if json:
            print_json(_document(spec, res))
        else:
            render(res, worst, _stdout_console())
        for path in (csv, plot_file):
            if path is not None:
                err(f"wrote {path}")
        bad = int((~res.stable).sum())
        if bad:
            err(
                f"design '{design}' is unstable (or has no equilibrium) at {bad} of {res.size} points"
            )
        return IMPOSSIBLE if bad else OK

    return run_command(body)


def _stdout_console():
    from rich.console import Console

    return Console(
        file=sys.stdout,
        highlight=False,
        soft_wrap=True,
        markup=False,
        width=None if sys.stdout.isatty() else 200,
    )


def _write_files(res, csv: Path | None, plot_file: Path | None) -> None:
    """The CSV and the heat map, written together once both are made."""
    from maglev_design.sim.sweep import sweep_csv

    outputs = Outputs()
    if csv is not None:
        outputs.add(csv, sweep_csv(res))
    if plot_file is not None:
        from maglev_design.emit.plots import sweep_heatmap

        outputs.add(plot_file, sweep_heatmap(res, fmt=_fmt(plot_file)))
    outputs.commit()


def _document(spec, res) -> dict:
    """``sweep --json``: the grid (SI, with each axis' unit) and every point's figures."""
    return {
        "spec": {"name": spec.name, "file": spec.file},
        "design": res.design,
        "axes": [
            {"name": a.name, "unit": a.unit or "", "values": [float(v) for v in a.values]}
            for a in res.axes
        ],
        "size": res.size,
        "stable_points": int(res.stable.sum()),
        "points": res.rows(),
    }


def _sweep_with_progress(dr, design, axes, jobs, spec_path, overrides, frozen_blocks=False):
    """Run the sweep with a progress bar on a terminal's stderr; report the points per second."""
    import time

    from rich.console import Console

    from maglev_design.sim.sweep import run_sweep

    total = 1
    for a in axes:
        total *= a.values.size
    econ = Console(file=sys.stderr)
    t0 = time.perf_counter()
    options = {
        "jobs": jobs,
        "spec_path": str(spec_path),
        "overrides": overrides,
        "frozen_blocks": frozen_blocks,
    }
    if not econ.is_terminal:  # no bar to draw: rich.progress is not even imported
        res = run_sweep(dr, design, axes, **options)
        _report_rate(res, time.perf_counter() - t0, jobs)
        return res
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    with Progress(
        TextColumn("sweep {task.description}"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total}"),
        TimeRemainingColumn(),
        console=econ,
        transient=True,
        disable=not econ.is_terminal,
    ) as prog:
        task = prog.add_task(design, total=total)
        res = run_sweep(
            dr,
            design,
            axes,
            progress=lambda done, _tot: prog.update(task, completed=done),
            **options,
        )
    _report_rate(res, time.perf_counter() - t0, jobs)
    return res


def _report_rate(res, seconds: float, jobs: int) -> None:
    err(
        f"{res.size} points in {seconds:.2f} s ({res.size / seconds:.0f} points/s, "
        f"{jobs} job{'s' if jobs > 1 else ''})"
    )


def _fmt(path: Path) -> str:
    from maglev_design.errors import UsageError

    ext = path.suffix.lower().lstrip(".")
    if ext not in ("png", "svg", "pdf"):
        raise UsageError(f"{path}: the image format is chosen by the extension: .png, .svg or .pdf")
    return ext
