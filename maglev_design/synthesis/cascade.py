"""The outer loop of the cascaded designs: lag or integrator around the inner lead loop.

UNMdP ch. 5.2 (analog) and 6.5 (w-plane): ``Gext = Kint/(1 + x/p)`` (lag) or ``Kint/x``
(integrator) around the inner closed loop, ``Kint`` limited by its own exact window and chosen by
a step-response target on the worst case; the reference gain ``F`` zeroes the DC error
(eq. 5.15-5.18, 6.36).  :func:`cascade_law` computes the
:class:`~maglev_design.laws.loop.CascadeLaw`; :func:`design_outer_loop` adds the explanation.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from maglev_design.errors import DesignError
from maglev_design.laws.common import DesignResult, Discretization, StepFigures
from maglev_design.laws.loop import (
    CascadeLaw,
    DifferenceEquation,
    GainWindow,
    LoopCase,
    ReferenceMapping,
    ReferencePoint,
)
from maglev_design.lti import TransferFunction
from maglev_design.synthesis import loops
from maglev_design.synthesis.gain_rules import (
    GainRule,
    inside,
    settling_gain,
    settling_probes,
    window_centre,
)
from maglev_design.synthesis.lead import integrator, lag_network
from maglev_design.synthesis.loopdesign import InnerDesign, sign_windows, windows_text
from maglev_design.synthesis.step_figures import closed_loop, step_response_figures

Probes = tuple[tuple[float, tuple[StepFigures | None, ...]], ...]


def design_outer_loop(
    inner: InnerDesign,
    feedback: Sequence[TransferFunction],
    gain: GainRule,
    *,
    pole: float | None = None,
    sign: str = "auto",
    plane: str = "s",
    feedback_z: Sequence[TransferFunction | None] | None = None,
    settling_band: float = 0.02,
    reference: dict | None = None,
) -> DesignResult:
    """Outer loop around the inner closed loops: Kint window per sign, Kint, F, cases.

    ``feedback``: the outer feedback path per point (order of ``inner.points``, design plane);
    ``gain``: ``value`` (Kint), ``settling`` or ``window_centre``; ``pole``: the lag pole ``p``
    [rad/s] (``None``: the integrator ``Kint/x``); ``feedback_z``: the implemented feedback per
    point (plane ``w``); ``reference``: ``{"offset": V0, "gaps": [...], "step": dV}`` for the
    mapping ``V_yref = H(0) Yg + V0``.  Returns a design of kind ``lag`` or ``integrator``.

    Raises
    ------
    DesignError
        Empty window, a given Kint outside it, or a settling target that no stable Kint meets.
    """
    from maglev_design.synthesis.loop_explain import cascade_notes, cascade_tables

    law, probes = cascade_law(
        inner,
        feedback,
        gain,
        pole=pole,
        sign=sign,
        plane=plane,
        feedback_z=feedback_z,
        settling_band=settling_band,
        reference=reference,
    )
    discrete = ()
    if law.controller_z is not None:
        outer_eq = law.difference_equations[1].text
        discrete = (Discretization("tustin", law.dt, law.controller_z, outer_eq),)
    return DesignResult(
        kind="integrator" if pole is None else "lag",
        plane=plane,
        target=None,
        controller=law.controller,
        gains=cascade_gains(law),
        closed_loop=law.nominal.closed_loop,
        feedback_sign=law.sign,
        discrete=discrete,
        tables=cascade_tables(law, gain, probes, plane),
        notes=cascade_notes(law, gain),
        loop=law,
    )


@dataclass(frozen=True)
class OuterPaths:
    """The fixed paths of the outer loop per point: ``Gext`` shape, inner loops, feedback."""

    shape: TransferFunction
    shape_z: TransferFunction | None
    inner: InnerDesign
    feedback: tuple[TransferFunction, ...]
    feedback_z: tuple[TransferFunction | None, ...]
    band: float

    def loop(self, i: int) -> TransferFunction:
        """The outer open loop at ``Kint = 1`` (design plane)."""
        return self.inner.closed[i] * self.feedback[i] * self.shape

    def closed(self, i: int, k: float, s: int, F: float = 1.0):
        """``(T, Tz)``: the outer closed loop at ``Kint = k`` (design plane, and z for a w design)."""
        T = loops.feedback_loop(self.shape * k * self.inner.closed[i], self.feedback[i], s) * F
        Tz = None
        if self.shape_z is not None:
            H = self.feedback_z[i] or TransferFunction((1.0,), (1.0,), self.inner.dt)
            Tz = loops.feedback_loop(self.shape_z * k * self.inner.closed_z[i], H, s) * F
        return T, Tz

    def figures(self, k: float, s: int) -> tuple[StepFigures | None, ...]:
        """Step figures of every point at ``Kint = k`` (the implemented loop)."""
        return tuple(self._each_figures(k, s))

    def implemented(self, i: int, k: float, s: int) -> TransferFunction:
        """The loop of :meth:`closed` whose step is measured (z for a w design), built alone."""
        if self.shape_z is None:
            return loops.feedback_loop(self.shape * k * self.inner.closed[i], self.feedback[i], s)
        H = self.feedback_z[i] or TransferFunction((1.0,), (1.0,), self.inner.dt)
        return loops.feedback_loop(self.shape_z * k * self.inner.closed_z[i], H, s)

    def _each_figures(self, k: float, s: int):
        for i in range(len(self.inner.points)):
            yield step_response_figures(self.implemented(i, k, s), self.band)

    def meets(self, k: float, s: int, gain: GainRule) -> bool:
        """Every point settles within the target with at most the target overshoot.

        The points are tried in turn and the first one that misses decides (a generator, so the
        rest are not computed)."""
        return all(
            f is not None
            and f.settling_time <= gain.settling_time
            and f.overshoot <= gain.overshoot
            for f in self._each_figures(k, s)
        )


def cascade_law(
    inner: InnerDesign,
    feedback: Sequence[TransferFunction],
    gain: GainRule,
    *,
    pole: float | None = None,
    sign: str = "auto",
    plane: str = "s",
    feedback_z: Sequence[TransferFunction | None] | None = None,
    settling_band: float = 0.02,
    reference: dict | None = None,
) -> tuple[CascadeLaw, Probes]:
    """The cascade law (see :func:`design_outer_loop`) and the gains probed by a settling rule."""
    paths = _outer_paths(inner, feedback, feedback_z, pole, plane, settling_band)
    points = inner.points
    loops_of = {p.name: paths.loop(i) for i, p in enumerate(points)}
    windows = sign_windows(loops_of)
    chosen, why = _outer_sign(paths, windows, sign, gain)
    window = windows[chosen].robust
    Kint, probes = _kint(paths, window, chosen, gain)
    if not window.contains(Kint):
        raise DesignError(
            f"Kint = {Kint:.5g} lies outside the stable window {window.describe()} "
            f"({loops.SIGN_NAMES[chosen]} outer feedback)"
        )
    nominal_i = next(i for i, p in enumerate(points) if p.nominal)
    kp = loops.dc_gain(loops_of[points[nominal_i].name] * Kint)
    F = loops.reference_gain(kp, chosen)
    cases = [_outer_case(paths, i, loops_of, windows, Kint, chosen, F) for i in range(len(points))]
    controller_z = paths.shape_z * Kint if paths.shape_z is not None else None
    equations = ()
    if controller_z is not None:
        equations = difference_equations(inner, controller_z, F, chosen)
    ref = None
    if reference:
        ref = reference_mapping(reference, points[nominal_i].feedback, F, kp, chosen)
    law = CascadeLaw(
        inner=inner.law,
        inner_kind=inner.result.kind,
        Kint=Kint,
        pole=pole,
        F=F,
        kp=kp,
        controller=paths.shape * Kint,
        sign=chosen,
        sign_choice=why,
        windows=windows,
        nominal=cases[nominal_i],
        cases=tuple(c for i, c in enumerate(cases) if i != nominal_i),
        reference=ref,
        difference_equations=equations,
        controller_z=controller_z,
        dt=inner.dt,
    )
    return law, probes


def _outer_paths(inner, feedback, feedback_z, pole, plane, band) -> OuterPaths:
    shape = lag_network(1.0, pole) if pole is not None else integrator(1.0)
    shape_z = None
    if plane == "w":
        from maglev_design.synthesis.wplane import from_w

        shape_z = from_w(shape, inner.dt)
    fz = tuple(feedback_z) if feedback_z is not None else (None,) * len(inner.points)
    return OuterPaths(shape, shape_z, inner, tuple(feedback), fz, band)


def _outer_sign(paths: OuterPaths, windows, sign: str, gain: GainRule) -> tuple[int, str]:
    """The outer feedback sign (one whose window holds the given Kint or meets the target)."""

    def fits(s: int, w: GainWindow) -> bool:
        if gain.rule == "value":
            return w.contains(gain.value)
        if gain.rule == "settling":
            hi = w.high if w.high < math.inf else w.low * 1e6
            return paths.meets(inside(w.low, hi, 0.98), s, gain)
        return True

    chosen, why = loops.choose_sign({s: w.robust for s, w in windows.items()}, sign, fits)
    if chosen == 0:
        raise DesignError(
            "the outer loop cannot be stabilised with either feedback sign: "
            + windows_text(windows, -1)
            + "; "
            + windows_text(windows, 1)
        )
    if windows[chosen].robust.empty:
        raise DesignError(
            f"no Kint stabilises every case with {loops.SIGN_NAMES[chosen]} outer feedback: "
            + windows_text(windows, chosen)
        )
    return chosen, why


def _kint(paths: OuterPaths, window: GainWindow, sign: int, gain: GainRule):
    """``(Kint, probes)``: the gain by its rule and, for ``settling``, the figures shown beside it."""
    if gain.rule == "value":
        return gain.value, ()
    if gain.rule == "window_centre":
        return window_centre(window), ()
    Kint = settling_gain(window, sign, lambda k, s: paths.meets(k, s, gain), gain)
    probes = tuple((k, paths.figures(k, sign)) for k in sorted({Kint, *settling_probes(window)}))
    return Kint, probes


def _outer_case(paths: OuterPaths, i, loops_of, windows, Kint, sign, F) -> LoopCase:
    p = paths.inner.points[i]
    T, Tz = paths.closed(i, Kint, sign, F)
    L = loops_of[p.name]
    return LoopCase(
        name=p.name,
        parameters=dict(p.parameters),
        closed_loop=closed_loop(Tz if Tz is not None else T, paths.band),
        gain_window=windows[sign].cases[p.name],
        nyquist=loops.nyquist_count(L, Kint, sign),
        closed_loop_w=closed_loop(T, paths.band, with_step=False) if Tz is not None else None,
        loop_roots=loops.closed_loop_poles(L, Kint, sign),
    )


def difference_equations(
    inner: InnerDesign, controller_z: TransferFunction, F: float, sign: int
) -> tuple[DifferenceEquation, ...]:
    """The controller as the thesis codes it (eq. 6.40-6.43): two recurrences, two junctions."""
    from maglev_design.synthesis.wplane import error_equation, recurrence

    inner_eq = inner.result.discrete[0].difference_equation if inner.result.discrete else ""
    return (
        DifferenceEquation("6.40", inner_eq),
        DifferenceEquation("6.41", recurrence(controller_z, "Ve_ext", "Vref_c")),
        DifferenceEquation("6.42", error_equation("Ve_int", ((1.0, "Vref_c"),), "Y_g", inner.sign)),
        DifferenceEquation("6.43", error_equation("Ve_ext", ((F, "Y_ref"),), "Y_g", sign)),
    )


def reference_mapping(
    ref: dict, H: TransferFunction, F: float, kp: float, sign: int
) -> ReferenceMapping:
    """``V_yref = H(0) Yg + V0`` per wanted gap, rounded to ``step``, and the gap it reaches."""
    H0 = loops.dc_gain(H)
    offset = ref.get("offset", 0.0)
    step = ref.get("step")
    ratio = 1.0 if math.isinf(kp) else F * kp / (1 - sign * kp)  # V_estim / V_yref at DC
    points = []
    for y in ref.get("gaps", ()):
        v = H0 * y + offset
        used = round(v / step) * step if step else v
        v_est = used * ratio
        points.append(ReferencePoint(y, v, used, v_est, (v_est - offset) / H0))
    return ReferenceMapping(H0, offset, step, tuple(points))


def cascade_gains(law: CascadeLaw) -> dict:
    """``gains`` of a lag/integrator design (the finite ones)."""
    gains = {
        "Kint": law.Kint,
        "F": law.F,
        "kp": _finite(law.kp),
        "Kint_low": law.window.low,
        "Kint_high": _finite(law.window.high),
    }
    if law.pole is not None:
        gains["pole"] = law.pole
    return {k: v for k, v in gains.items() if v is not None}


def _finite(x):
    return x if isinstance(x, (int, float)) and math.isfinite(x) else None
