"""Robustness sweep: one design's fixed controller over a grid of parameter values, vectorised.

At every grid point the plant is linearised at its own equilibrium (batched Newton on the model's
numeric plan, :mod:`maglev_design.sim.grid`), the design's law (:mod:`maglev_design.sim.law`) is closed around it and the
loop is evaluated with batched numpy: ``numpy.linalg.eigvals`` of the stacked closed-loop
matrices (stability, dominant pole, damping), the loop frequency response on a common grid
(gain margins both ways and the phase margin, :mod:`maglev_design.margins`) and a batched step response (overshoot, settling time, final value).
No python-control object is built per point.

Pure: returns arrays; printing, CSV and plots belong to the CLI.
"""

from __future__ import annotations

import contextlib
import itertools
import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from maglev_design.errors import ModelError, UsageError
from maglev_design.margins import frequency_grid, response_margins
from maglev_design.sim.grid import GridLinearizer
from maglev_design.sim.law import Law, LinearLoop, linear_loop, series, zoh
from maglev_design.sim.plant import NonlinearPlant

_AXIS = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*=\s*(.+?)\s*\.\.\s*(.+?)\s*(?::\s*(\d+))?\s*$")


#: points a sweep grid may have; ``MAGLEV_MAX_GRID_POINTS`` raises it
MAX_GRID_POINTS = 1_000_000


def max_grid_points() -> int:
    raw = os.environ.get("MAGLEV_MAX_GRID_POINTS", "")
    return int(raw) if raw.isdigit() and int(raw) > 0 else MAX_GRID_POINTS


@dataclass(frozen=True)
class Axis:
    """One grid axis: a parameter name and its values (SI)."""

    name: str
    values: np.ndarray
    unit: str = ""


def parse_axis(text: str, spec) -> Axis:
    """``"M=1kg..30kg:50"`` (``:N`` points, default 11, linear spacing) for a parameter of ``spec``.

    Examples
    --------
    >>> from types import SimpleNamespace as NS
    >>> spec = NS(parameters=[NS(name="M", unit="kg")])
    >>> a = parse_axis("M=1kg..30kg:3", spec)
    >>> a.name, a.values.tolist()
    ('M', [1.0, 15.5, 30.0])
    """
    from maglev_design.errors import UnitError
    from maglev_design.spec.units import parse_quantity

    m = _AXIS.match(text)
    if not m:
        raise UsageError(
            "expected NAME=LOW..HIGH[:N], e.g. M=1kg..30kg:50", option="over", subject=text
        )
    name, lo, hi, count = m.group(1), m.group(2), m.group(3), int(m.group(4) or 11)
    params = {p.name: p for p in spec.parameters}
    if name not in params:
        raise UsageError(
            f"'{name}' is not a parameter (parameters: {', '.join(params)})",
            option="over",
            subject=text,
        )
    unit = params[name].unit or None

    def q(v: str) -> float:
        v = re.sub(r"^([+-]?[\d.]+(?:[eE][+-]?\d+)?)([A-Za-zµ%°])", r"\1 \2", v.strip())
        try:
            return parse_quantity(v, unit if unit not in ("1", "") else None)
        except UnitError as exc:
            raise UsageError(str(exc), option="over", subject=text) from None

    if count < 1 or count > 100_000:
        raise UsageError("N must be between 1 and 100000", option="over", subject=text)
    return Axis(
        name,
        np.linspace(q(lo), q(hi), count) if count > 1 else np.array([q(lo)]),
        params[name].unit,
    )


# -- batched loop figures ----------------------------------------------------------------------------
@dataclass(frozen=True)
class SweepResult:
    """Per-point figures of a sweep, flattened in grid order (the last axis varies fastest)."""

    design: str
    axes: tuple[Axis, ...]
    points: dict[str, np.ndarray]  # axis name -> (N,)
    valid: np.ndarray
    stable: np.ndarray
    poles: np.ndarray  # (N, nz) complex
    dominant: np.ndarray  # (N,) complex, s-plane equivalent
    damping: np.ndarray  # (N,) min zeta over the poles
    phase_margin: np.ndarray  # deg
    gain_margin_up: np.ndarray  # dB (gain increase left)
    gain_margin_down: np.ndarray  # dB (gain decrease left)
    overshoot: np.ndarray
    settling_time: np.ndarray
    final_value: np.ndarray
    dt: float | None

    @property
    def size(self) -> int:
        return self.valid.size

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(a.values.size for a in self.axes)

    def worst(self, count: int = 5) -> np.ndarray:
        """Indices of the worst points: unstable first (largest dominant real part), then least damped."""
        key_unstable = ~(self.stable & self.valid)
        score = np.where(
            key_unstable,
            -1e9 + np.nan_to_num(-self.dominant.real, nan=0.0),
            np.nan_to_num(self.damping, nan=-1.0),
        )
        return np.argsort(score, kind="stable")[:count]

    def rows(self) -> list[dict]:
        """One JSON-friendly dict per point."""
        out = []
        for i in range(self.size):
            row = {a.name: float(self.points[a.name][i]) for a in self.axes}
            row.update(
                {
                    "valid": bool(self.valid[i]),
                    "stable": bool(self.stable[i]),
                    "dominant_re": float(self.dominant[i].real),
                    "dominant_im": float(abs(self.dominant[i].imag)),
                    "damping": float(self.damping[i]),
                    "phase_margin_deg": float(self.phase_margin[i]),
                    "gain_margin_up_db": float(self.gain_margin_up[i]),
                    "gain_margin_down_db": float(self.gain_margin_down[i]),
                    "overshoot": float(self.overshoot[i]),
                    "settling_time": float(self.settling_time[i]),
                    "final_value": float(self.final_value[i]),
                }
            )
            out.append(row)
        return out


def step_batch(loop: LinearLoop, horizon: float, samples: int = 1500, band: float = 0.02):
    """Batched step response figures ``(overshoot, settling, final)`` of the stable points of ``loop``."""
    A, Br, Brd, C = loop.A, loop.Br, loop.Brd, loop.C
    N, nz = A.shape[0], A.shape[-1]
    if loop.dt is None:
        h = horizon / samples
        Ad, Bd = zoh(A, Br, h)
        z = Brd[..., 0].copy()  # impulse of dr/dt at t = 0 (continuous derivative on r)
        steps = samples
        with np.errstate(all="ignore"):
            final = -(C @ np.linalg.solve(A, Br))[:, 0, 0]
    else:
        stride = max(1, int(math.ceil(horizon / loop.dt / 3000)))  # at most ~3000 batched steps
        h = loop.dt * stride
        Ad, Bd = A, Br
        if stride > 1:
            Ad, Bd = np.linalg.matrix_power(A, stride), np.zeros_like(Br)
            P = np.broadcast_to(np.eye(nz), A.shape).copy()
            for _ in range(stride):
                Bd = Bd + P @ Br
                P = P @ A
        z = np.zeros((N, nz))
        steps = int(max(math.ceil(horizon / h), 10))
        with np.errstate(all="ignore"):
            final = (C @ np.linalg.solve(np.eye(nz) - A, Br))[:, 0, 0]
    Cv = C[:, 0, :]
    Bv = Bd[..., 0]
    ys = np.empty((steps + 1, N))
    ys[0] = np.einsum("nk,nk->n", Cv, z)
    with np.errstate(all="ignore"):
        for k in range(steps):
            z = np.einsum("nij,nj->ni", Ad, z) + Bv
            ys[k + 1] = np.einsum("nk,nk->n", Cv, z)
    t = np.arange(steps + 1) * h
    with np.errstate(all="ignore"):
        peak = np.max(ys * np.sign(final), axis=0) * np.sign(final)
        overshoot = np.maximum((peak - final) / np.abs(final), 0.0)
        outside = np.abs(ys - final) > band * np.abs(final)
        last = np.where(outside.any(axis=0), steps - np.argmax(outside[::-1], axis=0), 0)
        settling = np.where(last >= steps, np.nan, t[np.minimum(last, steps)])
    return overshoot, settling, final


def evaluate(
    law: Law, A, B, C, fwd=None, fbk=None, *, horizon: float | None = None, band: float = 0.02
):
    """Figures of ``law`` around ``N`` linear plants (batched; see :class:`SweepResult`)."""
    loop = linear_loop(law, A, B, C, fwd, fbk)
    poles = loop.poles()
    dt = law.dt
    if dt:
        stable = np.all(np.abs(poles) < 1 - 1e-9, axis=1)
        s = np.log(np.where(np.abs(poles) > 0, poles, 1e-300).astype(complex)) / dt
    else:
        stable = np.all(poles.real < -1e-9, axis=1)
        s = poles
    idx = np.argmax(s.real, axis=1)
    dominant = s[np.arange(len(s)), idx]
    with np.errstate(all="ignore"):
        zeta = np.where(np.abs(s) > 1e-9, -s.real / np.abs(s), 1.0)
    damping = np.min(zeta, axis=1)
    w = frequency_grid(poles[stable] if stable.any() else poles, dt)
    m = response_margins(w, loop.loop_gain(w), dt)
    pm, up, down = m.phase_margin_deg, m.gain_margin_up_db, m.gain_margin_down_db
    if horizon is None:
        sig = -s.real[stable]
        slow = float(np.min(sig)) if sig.size else 1.0
        horizon = float(min(1.5 * -math.log(band / 10) / max(slow, 1e-6), 20.0))
    ov, st, fv = step_batch(loop, horizon, band=band)
    nan = np.where(stable, 1.0, np.nan)
    return {
        "stable": stable,
        "poles": poles,
        "dominant": dominant,
        "damping": damping,
        "phase_margin": np.where(stable, pm, np.nan),
        "gain_margin_up": np.where(stable, up, np.nan),
        "gain_margin_down": np.where(stable, down, np.nan),
        "overshoot": ov * nan,
        "settling_time": st * nan,
        "final_value": fv * nan,
    }


def block_mats(
    spec,
    names: Sequence[str],
    vals: Mapping[str, np.ndarray],
    size: int,
    operating: Mapping[str, np.ndarray] | None = None,
):
    """Series blocks evaluated at every point (``None`` for no blocks).

    ``operating`` (state/input name -> (N,) equilibrium values) feeds the blocks that follow the
    operating point (:func:`maglev_design.model.blocks.blocks_at`); a point without an
    equilibrium (NaN) takes the first valid point's values, its figures are discarded anyway.
    """
    if not names:
        return None
    from maglev_design.model.blocks import located_blocks_at as blocks_at

    op = {k: np.asarray(v, float) for k, v in (operating or {}).items()}
    finite = np.all([np.isfinite(v) for v in op.values()], axis=0) if op else np.ones(size, bool)
    fallback = int(np.argmax(finite)) if finite.any() else None
    mats = []
    for i in range(size):
        j = i if finite[i] or fallback is None else fallback
        point = {k: float(v[i]) for k, v in vals.items()}
        tfs = blocks_at(spec, point, {k: float(v[j]) for k, v in op.items()} if op else None)
        mats.append(series([tfs[n] for n in names]))
    return tuple(np.stack([m[j] for m in mats]) for j in range(4))


def grid_points(axes: Sequence[Axis]) -> dict[str, np.ndarray]:
    """The full grid, flattened (last axis fastest); refused above :data:`MAX_GRID_POINTS`."""
    total = math.prod(len(a.values) for a in axes)
    limit = max_grid_points()
    if total > limit:
        sizes = " x ".join(str(len(a.values)) for a in axes)
        raise UsageError(
            f"the sweep grid has {sizes} = {total:,} points, above the limit of {limit:,} "
            "(use fewer points per axis or raise MAGLEV_MAX_GRID_POINTS)"
        )
    mesh = list(itertools.product(*[a.values for a in axes]))
    return {a.name: np.array([p[i] for p in mesh], dtype=float) for i, a in enumerate(axes)}


def sweep_chunk(
    lin: GridLinearizer,
    law: Law,
    points: Mapping[str, np.ndarray],
    *,
    forward=(),
    feedback=(),
    horizon: float | None = None,
    frozen: Mapping[str, float] | None = None,
) -> dict[str, np.ndarray]:
    """Evaluate one chunk of grid points (the unit of work of a ``--jobs`` worker).

    The blocks follow each point's operating point, or stay at ``frozen`` (state/input name ->
    value, e.g. the nominal equilibrium) when it is given.
    """
    size = next(iter(points.values())).size
    valid, x0, u0, A, B, C, D, vals = lin.linearize(points, size)
    if np.any(D != 0):
        raise ModelError("the sweep needs a plant without feedthrough (D = 0)", key="model.outputs")
    n = A.shape[-1]
    Ai = np.where(valid[:, None, None], A, -np.eye(n))
    plant = lin.plant
    op = {k: x0[i] for i, k in enumerate(plant.states)} | {
        k: u0[i] for i, k in enumerate(plant.inputs)
    }
    if frozen is not None:
        op = {k: np.full(size, float(frozen[k])) for k in op}
    fw = block_mats(lin.spec, forward, vals, size, op)
    fb = block_mats(lin.spec, feedback, vals, size, op)
    res = evaluate(law, Ai, B, C, fw, fb, horizon=horizon)
    res["valid"] = valid
    res["stable"] = res["stable"] & valid
    return res


def run_sweep(
    design_run,
    name: str,
    axes: Sequence[Axis],
    *,
    chunk: int = 250,
    progress=None,
    jobs: int = 1,
    spec_path: str | None = None,
    overrides: Sequence[str] = (),
    implementation: str | None = None,
    frozen_blocks: bool = False,
) -> SweepResult:
    """Sweep design ``name`` of ``design_run`` over the grid of ``axes``.

    The loop blocks follow each grid point's operating point (``blocks.*.schedule``); with
    ``frozen_blocks`` they stay at the nominal one, as a design fixed at its nominal gap sees it.

    ``progress(done, total)`` is called after every chunk.  ``jobs > 1`` evaluates chunks in
    ``jobs`` processes: this one and ``jobs - 1`` children forked from it where the platform can
    (they share its linearizer and law, :func:`_chunks_forked`), else ``jobs`` workers started
    afresh (each loads ``spec_path`` with ``overrides`` and receives the law).  The design is
    never run again in a worker, and the figures are those of one process to the bit.  Examples: ``docs/verification.md``
    and ``tests/test_sweep.py``.
    """
    from maglev_design.sim.closed_loop import default_t_end, designed, law_of, loop_structure

    spec = design_run.spec
    result = designed(design_run, name, "sweep")
    fwd, fbk, _ = loop_structure(spec, name)
    plant = NonlinearPlant(spec)
    law = law_of(design_run, name, plant.n, implementation=implementation)
    pts = grid_points(axes)
    total = next(iter(pts.values())).size
    horizon = default_t_end(result) * 1.2
    chunks = [{k: v[s : s + chunk] for k, v in pts.items()} for s in range(0, total, chunk)]
    nominal = design_run.nominal.equilibrium.values
    frozen = dict(nominal) if frozen_blocks else None
    if jobs > 1 and len(chunks) > 1 and _fork_context() is None:
        init = (spec_path, tuple(overrides), dict(nominal), law, fwd, fbk, frozen)
        parts = _chunks_in_workers(chunks, horizon, jobs, init, chunk, total, progress)
        return _sweep_result(name, axes, pts, parts, law.dt)
    lin = GridLinearizer(spec, plant, nominal)
    work = {"lin": lin, "law": law, "fwd": fwd, "fbk": fbk, "frozen": frozen}
    if jobs > 1 and len(chunks) > 1:
        # forked children start with this process' linearizer and law in memory: nothing to
        # import, load, derive or design again; this process works on the chunks too
        parts = _chunks_forked(work, chunks, horizon, jobs, chunk, total, progress)
    else:
        parts = _chunks_here(work, chunks, horizon, chunk, total, progress)
    return _sweep_result(name, axes, pts, parts, law.dt)


def _chunks_here(work: dict, chunks, horizon, chunk, total, progress) -> list[dict]:
    """Every chunk in this process, ``progress`` after each."""
    parts = []
    for i, pt in enumerate(chunks):
        parts.append(_chunk_of(work, pt, horizon))
        if progress:
            progress(min(i * chunk + chunk, total), total)
    return parts


def _chunk_of(work: dict, points, horizon) -> dict:
    """:func:`sweep_chunk` with the linearizer, law and blocks of ``work`` (this process or a worker)."""
    return sweep_chunk(
        work["lin"],
        work["law"],
        points,
        forward=work["fwd"],
        feedback=work["fbk"],
        horizon=horizon,
        frozen=work["frozen"],
    )


def _chunks_forked(work: dict, chunks, horizon, jobs, chunk, total, progress) -> list[dict]:
    """Every chunk, shared out between this process and ``jobs - 1`` forked children.

    Each process takes the next chunk not yet taken (a counter in shared memory), so a process
    the machine gives less CPU simply takes fewer; a child sends what it computed in one message
    when no chunk is left.  The parts are put back in grid order, so the figures are those of one
    process to the bit.  A chunk a child did not deliver (it failed or died) is computed here,
    which also raises its error as a one-process sweep would.
    """
    ctx = _fork_context()
    shared = _Shared(ctx.RawValue("l", 0), ctx.RawValue("l", 0), ctx.Lock())
    children = []
    try:
        for _ in range(min(jobs, len(chunks)) - 1):
            recv, send = ctx.Pipe(duplex=False)
            proc = ctx.Process(
                target=_child_share, args=(work, chunks, horizon, shared, send), daemon=True
            )
            proc.start()
            send.close()
            children.append((proc, recv))

        def report():
            if progress:
                progress(min(shared.finished.value * chunk, total), total)

        parts = _share(work, chunks, horizon, shared, report)
        for _proc, recv in children:
            with contextlib.suppress(EOFError, OSError):  # a child that died: see below
                parts.update(recv.recv())
    finally:
        for proc, recv in children:
            recv.close()
            proc.join()
    for i, pt in enumerate(chunks):
        if i not in parts:
            parts[i] = _chunk_of(work, pt, horizon)
    if progress:
        progress(total, total)
    return [parts[i] for i in range(len(chunks))]


@dataclass(frozen=True)
class _Shared:
    """What the processes of a forked sweep share: the next chunk to take, the chunks done."""

    taken: object  # multiprocessing RawValue
    finished: object
    lock: object


def _share(work: dict, chunks, horizon, shared: _Shared, report=None) -> dict[int, dict]:
    """Chunks taken one at a time until none is left: ``{chunk index: figures}``."""
    parts = {}
    while True:
        with shared.lock:
            i = shared.taken.value
            shared.taken.value = i + 1
        if i >= len(chunks):
            return parts
        parts[i] = _chunk_of(work, chunks[i], horizon)
        with shared.lock:
            shared.finished.value += 1
        if report:
            report()


def _child_share(work: dict, chunks, horizon, shared: _Shared, send) -> None:
    """A forked child's share, sent back in one message (nothing when it fails: the parent
    computes those chunks itself and raises what they raise)."""
    try:
        parts = _share(work, chunks, horizon, shared)
    except KeyboardInterrupt:  # Ctrl-C reaches the whole process group: the parent stops too
        send.close()
        return
    except Exception:  # the parent computes these chunks again and raises what they raise
        parts = {}
    try:
        send.send(parts)
    finally:
        send.close()


def _fork_context():
    """The ``fork`` start method where the platform has it (POSIX), else ``None``."""
    import multiprocessing

    try:
        return multiprocessing.get_context("fork")
    except ValueError:
        return None


def _chunks_in_workers(chunks, horizon, jobs, init, chunk, total, progress) -> list[dict]:
    """Chunks in ``jobs`` worker processes started afresh (no ``fork``), each loading the spec
    and receiving the law (``init``, see :func:`_worker_init`)."""
    from concurrent.futures import ProcessPoolExecutor, as_completed

    parts: list[dict | None] = [None] * len(chunks)
    kwargs = {"initializer": _worker_init, "initargs": init}
    with ProcessPoolExecutor(max_workers=jobs, **kwargs) as pool:
        futs = {pool.submit(_worker_chunk, pt, horizon): i for i, pt in enumerate(chunks)}
        for done, fut in enumerate(as_completed(futs), start=1):
            parts[futs[fut]] = fut.result()
            if progress:
                progress(min(done * chunk, total), total)
    return parts


def _sweep_result(name, axes, pts, parts, dt) -> SweepResult:
    """The chunks' figures joined in grid order (poles padded with NaN to one width)."""
    nz = max(p["poles"].shape[1] for p in parts)
    cat = {k: np.concatenate([p[k] for p in parts]) for k in parts[0] if k != "poles"}
    poles = np.concatenate(
        [
            np.pad(p["poles"], ((0, 0), (0, nz - p["poles"].shape[1])), constant_values=np.nan)
            for p in parts
        ]
    )
    return SweepResult(
        name,
        tuple(axes),
        pts,
        cat["valid"],
        cat["stable"],
        poles,
        cat["dominant"],
        cat["damping"],
        cat["phase_margin"],
        cat["gain_margin_up"],
        cat["gain_margin_down"],
        cat["overshoot"],
        cat["settling_time"],
        cat["final_value"],
        dt,
    )


_WORKER: dict = {}


def _worker_init(spec_path, overrides, nominal, law, fwd, fbk, frozen=None) -> None:
    """A worker's spec and grid linearizer; the law comes from the parent (no design run here)."""
    from maglev_design.spec.load import load_spec

    spec = load_spec(spec_path, overrides)
    lin = GridLinearizer(spec, nominal=nominal)
    _WORKER.update(lin=lin, law=law, fwd=fwd, fbk=fbk, frozen=frozen)


def _worker_chunk(points, horizon):
    return _chunk_of(_WORKER, points, horizon)


def sweep_csv(res: SweepResult) -> str:
    """Every grid point as CSV (SI, margins in dB and degrees)."""
    rows = res.rows()
    if not rows:
        return ""
    head = list(rows[0])
    lines = [",".join(head)]
    for r in rows:
        lines.append(
            ",".join(str(r[k]).lower() if isinstance(r[k], bool) else f"{r[k]:.9g}" for k in head)
        )
    return "\n".join(lines) + "\n"
