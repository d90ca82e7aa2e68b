"""Closed-loop simulation of a design on the spec's nonlinear model (and on its linearisation).

The plant is the spec's ``x' = f(x, u)`` (:class:`~maglev_design.sim.plant.NonlinearPlant`), the
controller the design's law (:mod:`maglev_design.sim.law`): continuous, or sampled with a
zero-order hold at its sample time and an optional computation delay.  The input is clipped to
the spec's input limits (``u`` in ``[uMIN, 1]`` for the MLS, ``i`` in 0-30 A for the E-I rig);
leaving a state's ``min``/``max`` (ball on the magnet, gap <= 0) ends that run: the model is not
valid there.  The same engine run on the linearised plant without limits is the *linear
prediction* the nonlinear run is compared with.

Integration is a fixed-step classical Runge-Kutta (RK4): sampled laws take ``n_sub`` steps per
sample (at least 4, more when the plant is fast); continuous laws take a step of 1/20 of the
fastest closed-loop time constant.  A continuous derivative action uses the model's exact
``dy/dt`` and a reference prefilter ``1/(1 + s/wf)`` with ``wf = 1/h`` (20 times the fastest
closed-loop pole) for ``dr/dt``; the closed-loop poles are the design's exactly.

Pure: nothing here prints or writes files.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from maglev_design.errors import DesignError, UsageError
from maglev_design.sim.integrate import (
    RunRecord,
    continuous_step,
    first_run,
    simulate_run,
    substeps_per_sample,
)
from maglev_design.sim.law import Law, law_from_design, linear_loop, series
from maglev_design.sim.measured import per_output_step, reference_in_measured_units, reference_note
from maglev_design.sim.numeric_rhs import input_reaches_derivative
from maglev_design.sim.plant import NonlinearPlant, OperatingPoints, operating_points
from maglev_design.sim.reference import Reference, parse_reference
from maglev_design.sim.response import response_figures, step_segments, summarize
from maglev_design.sim.results import Checks, Figures, RunSummary, Simulation, Trajectory

__all__ = [
    "Checks",
    "Figures",
    "RunSummary",
    "Simulation",
    "Trajectory",
    "default_reference",
    "default_t_end",
    "designed",
    "law_of",
    "loop_structure",
    "response_figures",
    "simulate",
    "simulate_design",
    "step_segments",
    "summarize",
    "trajectory_csv",
]


# -- the engine ------------------------------------------------------------------------------------
def _chain(blocks: Sequence[Mapping]) -> tuple | None:
    """Series blocks batched over runs: ``(A (B,k,k), B, C, D)``; blocks differ per run."""
    if not blocks or not blocks[0]:
        return None
    mats = [series(list(b)) for b in blocks]
    return tuple(np.stack([m[i] for m in mats]) for i in range(4))


def simulate(
    plant,
    ops: OperatingPoints,
    law: Law,
    reference: Reference,
    t_end: float,
    *,
    linear: bool = False,
    lin=None,
    forward: Sequence = (),
    feedback: Sequence = (),
    h: float | None = None,
    n_sub: int | None = None,
) -> Trajectory:
    """Run ``law`` around ``plant`` at the ``B`` operating points ``ops`` for ``t_end`` seconds.

    ``linear=True`` uses ``lin = (A, B, C)`` (batched ``(B, ...)``) instead of the nonlinear model,
    without limits.  ``forward``/``feedback`` are per-run lists of block transfer functions.
    Each run is integrated by RK4 on one compiled right-hand side (see :mod:`maglev_design.sim.rhs`).
    """
    if law.derivative and not linear and input_reaches_derivative(plant):
        raise DesignError(
            "a continuous derivative action needs an output whose derivative does not depend on "
            "the input; simulate one of its discretisations instead"
        )
    fw, fb = _chain(forward), _chain(feedback)
    runs = [
        simulate_run(
            plant,
            ops,
            b,
            law,
            reference,
            t_end,
            linear=linear,
            lin=lin,
            fw=fw,
            fb=fb,
            h=h,
            n_sub=n_sub,
        )
        for b in range(ops.size)
    ]
    return _stack_runs(runs, ops.x0.shape[0], linear)


def _stack_runs(runs: Sequence[RunRecord], n: int, linear: bool) -> Trajectory:
    """Runs of different lengths (one left the valid range early) as NaN-padded arrays."""
    size = len(runs)
    N = max(len(rr.t) for rr in runs)
    t = next(rr.t for rr in runs if len(rr.t) == N)

    def pad(field, shape):
        out = np.full((N, *shape, size), np.nan)
        for b, rr in enumerate(runs):
            a = np.asarray(getattr(rr, field), dtype=float)
            out[: len(a), ..., b] = a.reshape(len(a), *shape)
        return out

    X = pad("x", (n,))
    U, V, Y, R = (pad(k, ())[:, :] for k in ("u", "v", "y", "r"))
    S = np.zeros((N, size), dtype=bool)
    for b, rr in enumerate(runs):
        S[: len(rr.saturated), b] = rr.saturated
    return Trajectory(
        np.asarray(t),
        X,
        U,
        V,
        Y,
        R,
        S,
        tuple(rr.left for rr in runs),
        tuple(rr.left_at for rr in runs),
        linear,
    )


# -- the entry point -------------------------------------------------------------------------------
def default_reference(y0: float) -> str:
    """A small step around the operating point: 0.5 % of the operating output at t = 0."""
    return f"y0 + {0.005 * abs(y0) if y0 else 1e-4:.6g}*step(0)"


def _case_closed_loop_poles(result) -> list[complex]:
    """The stable closed-loop poles of a design's parameter cases (root-locus or loop laws)."""
    cases = list(getattr(result, "cases", ()))  # root-locus designs: typed CaseLoop
    law = getattr(result, "loop", None)
    if law is not None:  # a loop design: its cases are typed (laws/loop.py)
        cases += list(law.cases)
    return [p for c in cases if c.closed_loop.stable for p in c.closed_loop.poles]


def _state_feedback_dt(result) -> float | None:
    """The sample time of a state-feedback design (``result.state_feedback``)."""
    return result.state_feedback.dt


def default_t_end(result) -> float:
    """Long enough for the design's slowest closed-loop pole to settle (0.5-20 s)."""
    from maglev_design.analysis import _default_horizon

    cl = getattr(result, "closed_loop", None)
    if cl is None or not cl.poles or not cl.stable:
        return 2.0
    poles = list(cl.poles) + _case_closed_loop_poles(result)
    dt = None
    if result.state_feedback is not None:
        dt = _state_feedback_dt(result)
    elif result.controller is not None:
        dt = result.controller.dt
    return float(min(max(_default_horizon(poles, dt, 0.02), 0.5), 20.0))


def designed(design_run, name: str, purpose: str):
    """The computed design ``name`` of a run, or the error a command reports for it.

    ``purpose`` ends the message (``"simulate"`` -> "... nothing to simulate: <reason>").
    """
    result = design_run.designs.get(name)
    if result is None:
        raise UsageError(
            f"no such design (designs: {', '.join(design_run.designs) or 'none'})",
            option="design",
            subject=name,
        )
    if isinstance(result, DesignError):
        raise DesignError(
            f"design '{name}' cannot be met, nothing to {purpose}: {result.reason}", design=name
        )
    return result


def simulate_design(
    design_run,
    name: str,
    *,
    reference: str | None = None,
    t_end: float | None = None,
    implementation: str | None = None,
    delay: float = 0.0,
    cases: bool = False,
    plant: NonlinearPlant | None = None,
    band: float = 0.02,
) -> Simulation:
    """Simulate design ``name`` of a :class:`~maglev_design.pipeline.DesignRun`.

    Runs at the nominal point (and at every parameter case with ``cases=True``), on the nonlinear
    model and on its linearisation.  ``reference`` is a profile (:mod:`maglev_design.sim.reference`;
    default: a step of 0.5 % of the operating output).  An outer loop design carries its inner
    law, so the run need not hold the inner design.

    Examples
    --------
    >>> from maglev_design.pipeline import run
    >>> from maglev_design.spec.load import load_spec
    >>> r = run(load_spec("specs/inteco_mls.yaml"), only=("state_feedback",))  # doctest: +SKIP
    >>> sim = simulate_design(r, "state_feedback")  # doctest: +SKIP
    >>> round(sim.summary[0].figures.overshoot, 2)  # doctest: +SKIP
    0.41
    """
    result = designed(design_run, name, "simulate")
    plant = plant or NonlinearPlant(design_run.spec)
    points, labels = _simulated_points(design_run, cases)
    ops = operating_points(plant, points)
    law, gain, ref_notes = _law_for_reference(
        design_run, name, plant.n, implementation=implementation, delay=delay
    )
    values = _reference_values(design_run, ops)
    t_end = float(t_end) if t_end else default_t_end(result)
    lin = _linear_plants(points)
    kw = _loop_blocks(design_run.spec, name, points)
    kw.update(_integration_step(law, lin, kw, t_end))
    notes = []
    if reference is None:
        reference, note = _small_step(plant, ops, law, values, t_end, lin, kw)
        notes.append(note)
    linear_model = design_run.nominal.linear
    ref = parse_reference(
        reference, values, linear_model.units.get(linear_model.outputs[0]) or None
    )
    nonlinear = simulate(plant, ops, law, ref, t_end, lin=lin, **kw)
    linear = simulate(plant, ops, law, ref, t_end, linear=True, lin=lin, **kw)
    summary = summarize(nonlinear, ref, t_end, band, ops.u0[0])
    linear_summary = summarize(linear, ref, t_end, band, ops.u0[0])
    notes += _integration_notes(law, kw) + ref_notes
    return Simulation(
        name, law, ref, t_end, labels, nonlinear, linear, summary, linear_summary,
        _design_step(result, gain),
        plant.inputs[0], plant.outputs[0], tuple(notes), tuple(float(v) for v in ops.u0[0]),
        *_drawing_extras(linear_model, plant, result),
    )  # fmt: skip


def _reference_values(design_run, ops) -> dict[str, float]:
    """The names a reference profile may use: the parameters and ``y0``, the operating output."""
    values = {k: float(v) for k, v in design_run.nominal.values.items()}
    values["y0"] = float(ops.y0[0, 0])
    return values


def _design_step(result, gain: float):
    """The design's own step figures, per unit of the plant output (see ``sim/measured.py``)."""
    df = result.closed_loop.step if result.closed_loop is not None else None
    return per_output_step(df, gain) if gain != 1.0 else df


def _drawing_extras(linear_model, plant, result) -> tuple[str, str, float | None]:
    """The input and output units and the target overshoot, for the step figure."""
    units = linear_model.units
    target = result.target.overshoot if result.target is not None else None
    return units.get(plant.inputs[0], ""), units.get(plant.outputs[0], ""), target


def _law_for_reference(design_run, name: str, n: int, **kw) -> tuple[Law, float, list[str]]:
    """The law with its reference in the fed-back signal's units, the gain used and its note."""
    law = law_of(design_run, name, n, **kw)
    fbk = loop_structure(design_run.spec, name)[1]
    law, gain = reference_in_measured_units(law, design_run.nominal, fbk)
    if gain == 1.0:
        return law, gain, []
    lin = design_run.nominal.linear
    return law, gain, [reference_note(gain, fbk, lin.units.get(lin.outputs[0], ""))]


def _simulated_points(design_run, cases: bool):
    """The plant points to run (nominal, and every case with ``cases``) and their labels."""
    points = [design_run.nominal] + ([c.point for c in design_run.cases] if cases else [])
    labels = ("nominal", *(c.name for c in design_run.cases)) if cases else ("nominal",)
    return points, labels


def _linear_plants(points) -> tuple[np.ndarray, ...]:
    """``(A, B, C)`` of the linearised plant at every point, stacked ``(B, ...)``."""
    return tuple(
        np.stack([np.asarray(m) for m in M])
        for M in zip(*[p.linear.ss.arrays()[:3] for p in points], strict=True)
    )


def _loop_blocks(spec, name: str, points) -> dict:
    """The forward and feedback block transfer functions of design ``name`` at every point."""
    structure = loop_structure(spec, name)
    forward = [[p.blocks[b] for b in structure[0]] for p in points]
    feedback = [[p.blocks[b] for b in structure[1]] for p in points]
    return {"forward": forward, "feedback": feedback}


def _integration_step(law: Law, lin, kw: dict, t_end: float) -> dict:
    """The step size follows the nominal linear loop; the nonlinear and linear runs share it."""
    fw, fb = _chain(kw["forward"][:1]), _chain(kw["feedback"][:1])
    if law.dt is None:
        return {"h": continuous_step(law, tuple(m[:1] for m in lin), fw, fb, t_end)}
    return {"n_sub": substeps_per_sample(lin, fw, fb, law.dt)}


def _integration_notes(law: Law, kw: dict) -> list[str]:
    notes = []
    if law.derivative:
        notes.append(
            f"continuous derivative: exact dy/dt of the model, dr/dt through a prefilter at "
            f"{1.0 / kw['h']:.4g} rad/s (RK4 step {kw['h']:.3g} s)"
        )
    if law.dt is not None:
        notes.append(
            f"sampled law, ZOH at T = {law.dt:g} s, {kw['n_sub']} RK4 steps per sample"
            + (f", computation delay {law.delay:g} s" if law.delay else "")
        )
    return notes


def _small_step(plant, ops, law, values, t_end, lin, kw) -> tuple[str, str]:
    """The default reference: a step of 0.5 % of the output, smaller if the linear input would use
    more than half the input headroom (a derivative kick on the MLS saturates at a few µm)."""
    y0 = values["y0"]
    amp = 0.005 * abs(y0) if y0 else 1e-4
    probe = parse_reference(f"y0 + {amp!r}*step(0)", values)
    nominal = OperatingPoints(
        {k: v[:1] for k, v in ops.values.items()},
        *(a[:, :1] for a in (ops.x0, ops.u0, ops.y0, ops.xmin, ops.xmax, ops.umin, ops.umax)),
    )
    one = {k: (v[:1] if isinstance(v, list) else v) for k, v in kw.items()}
    trial = simulate(
        plant,
        nominal,
        law,
        probe,
        min(t_end, 0.5),
        linear=True,
        lin=tuple(m[:1] for m in lin),
        **one,
    )
    peak = float(np.nanmax(np.abs(trial.u[:, 0] - ops.u0[0, 0])))
    u0 = float(ops.u0[0, 0])
    room = min(u0 - float(ops.umin[0, 0]), float(ops.umax[0, 0]) - u0)
    unit = _output_unit(plant)
    note = f"reference: a step of {_amount(amp, unit)} (0.5 % of the operating output)"
    loop = linear_loop(
        law,
        *(m[:1] for m in lin),
        fwd=first_run(_chain(kw["forward"][:1])),
        fbk=first_run(_chain(kw["feedback"][:1])),
    )
    from maglev_design.analysis import is_stable

    if math.isfinite(room) and peak > 0.5 * room and is_stable(loop.poles()[0], law.dt):
        amp *= 0.5 * room / peak
        note = (
            f"reference: a step of {_amount(amp, unit)}, small enough for the linear prediction to use at most half "
            f"the input headroom {room:.3g} (0.5 % of the output would need {peak:.3g})"
        )
    return f"y0 + {_amount(amp, unit)}*step(0)", note


def _output_unit(plant) -> str:
    """The unit of the plant's (first) output, "" when the spec gives none."""
    model = getattr(getattr(plant, "spec", None), "model", None)
    outputs = getattr(model, "outputs", None) or ()
    return outputs[0].unit if outputs else ""


def _amount(value: float, unit: str) -> str:
    """A step amplitude in engineering units (``1.52 µm``) that the reference parser reads back."""
    from maglev_design.spec.units import format_quantity

    if unit:
        try:
            return format_quantity(value, unit, 3)
        except ValueError:
            pass
    return repr(float(f"{value:.3g}"))


def loop_structure(spec, name: str) -> tuple[tuple[str, ...], tuple[str, ...], str | None]:
    """``(forward blocks, feedback blocks, inner design)`` of design ``name``.

    Root-locus and state-feedback designs act on the plant directly (no blocks).  Loop designs
    (kinds ``lead``, ``lag``, ``integrator``) name theirs in ``forward``/``feedback``; an outer
    loop takes the forward path of its ``inner`` design and must feed back the same signal.
    """
    ds = next((d for d in spec.designs if d.name == name), None)
    if ds is None:
        return (), (), None
    inner = ds.options.get("inner")
    src = ds.options.get("inner_design") if inner else ds
    fwd = tuple(
        b
        for b in (src.options.get("forward", ()) if src is not None else ())
        if b not in ("controller", "plant")
    )
    fbk = tuple(ds.options.get("feedback", ()))
    if inner and src is not None and tuple(src.options.get("feedback", ())) != fbk:
        raise DesignError(
            f"design '{name}': the inner loop feeds back {list(src.options.get('feedback', ()))} and "
            f"the outer {list(fbk)}; the simulator needs one fed-back signal",
            design=name,
        )
    return fwd, fbk, inner


def law_of(design_run, name: str, n: int, **kw) -> Law:
    """The law of design ``name`` with its loop blocks resolved (a cascade law holds its inner)."""
    fwd, fbk, _ = loop_structure(design_run.spec, name)  # a cascade law carries its inner law
    return law_from_design(design_run.designs[name], n, forward=fwd, feedback=fbk, **kw)


def trajectory_csv(sim: Simulation) -> str:
    """The nominal run's trajectories as CSV (SI): t, r, y (nonlinear), y_linear, u, u_linear, states."""
    nl, li = sim.nonlinear, sim.linear
    n = min(len(nl.t), len(li.t))
    # state columns are prefixed: the output is often a state too (x1 would appear twice)
    states = [f"state_x{i + 1}" for i in range(nl.x.shape[1])]
    head = [
        "t",
        "r",
        sim.output_name,
        f"{sim.output_name}_linear",
        sim.input_name,
        f"{sim.input_name}_linear",
        *states,
    ]
    lines = [",".join(head)]
    for k in range(len(nl.t)):
        kl = min(k, n - 1)
        row = [
            nl.t[k],
            nl.r[k, 0],
            nl.y[k, 0],
            li.y[kl, 0],
            nl.u[k, 0],
            li.u[kl, 0],
            *nl.x[k, :, 0],
        ]
        lines.append(",".join(f"{v:.9g}" for v in row))
    return "\n".join(lines) + "\n"
