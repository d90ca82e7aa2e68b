"""maglev side by side with the peers a user would otherwise run, as whole processes, in one run.

    python benchmarks/peers.py [--runs 5] [--no-ei] [--no-sweep]

The peers live in ``../shared/peers/`` (see its README; a benchmark may read them, a test may
not): the ESPE thesis' own annex scripts in GNU Octave (``octave/espe_all.m``, needs
``apt-get install -y octave octave-control``) and the same workload as a plain python-control
script (``espe_pycontrol.py``).  The machines are shared and noisy, so every row is timed
interleaved with the Octave peer (one run of each in turn) and reported as a ratio of medians, CPU
time (user + system of the child, from ``os.wait4``) beside wall time, with the child's peak
memory.

Rows (issue 17 budgets in brackets, ratios to the Octave peer):
- ``maglev --help``                                            [<= 0.5x]
- ``maglev validate specs/inteco_mls.yaml``
- MLS design after a parameter edit (a new ``--set x10=...`` each run: the document cache misses)
                                                               [<= 3x]
- MLS design with every cache empty (the design and structure caches)  [<= 6x]
- E-I design after a parameter edit (a new ``--set M=...``)    [<= 6x]
- a 10^4-point sweep and 1 s of simulated closed loop (the peers have none: their ratio to the
  Octave run is shown as a yardstick only)
- the same sweep with ``-j 1`` and ``-j 2`` interleaved: the wall ratio of the whole process and
  of the sweep phase   [>= 1.6x]  (each run a session of its own weighted as nice -20: see
  ``sweep_jobs``)
Peak memory of a design: <= 120 MiB.
"""

from __future__ import annotations

import argparse
import compileall
import math
import os
import shutil
import statistics
import sys
import tempfile
from pathlib import Path

import design_sweep  # benchmarks/ is the script's directory: on sys.path

ROOT = Path(__file__).resolve().parent.parent
#: ``../shared/peers`` of the checkout, or of an ancestor (a worktree sits one level deeper)
PEERS = next(
    (d / "shared" / "peers" for d in ROOT.parents if (d / "shared" / "peers").is_dir()),
    ROOT.parent / "shared" / "peers",
)
BUDGET = {
    "help": 0.5,
    "MLS design, edited": 3.0,
    "MLS design, cold": 6.0,
    "E-I design, edited": 6.0,
}
#: peak memory of a design (issue 17), MiB
MEMORY_BUDGET = 120.0


def maglev() -> list[str]:
    exe = shutil.which("maglev", path=str(Path(sys.executable).parent)) or shutil.which("maglev")
    return [exe] if exe else [sys.executable, "-m", "maglev_design"]


def measure(cmd: list[str], cwd: Path, env: dict) -> tuple[float, float, float]:
    """(wall s, CPU s, peak MiB) of one child process."""
    return design_sweep.child(cmd, cwd, env)[:3]


def octave_peer() -> tuple[list[str], Path] | None:
    if shutil.which("octave-cli") is None or not (PEERS / "octave" / "espe_all.m").exists():
        return None
    return ["octave-cli", "-q", "--no-gui", "espe_all.m"], PEERS / "octave"


def rows(args, cache: Path) -> list[tuple[str, object]]:
    """(label, command factory): a factory gets the run index, so each edit is a new value."""
    mls, ei = "specs/inteco_mls.yaml", "specs/ei_levitator.yaml"
    m = maglev()
    out: list[tuple[str, object]] = [
        ("help", lambda i: m + ["--help"]),
        ("validate", lambda i: m + ["validate", mls]),
        (
            "MLS design, edited",
            lambda i: m + ["design", mls, "--json", "--set", f"x10={7.5 + 0.01 * i} mm"],
        ),
        ("MLS design, cold", lambda i: m + ["design", mls, "--json", "--no-cache"]),
    ]
    if not args.no_ei:
        out.append(
            (
                "E-I design, edited",
                lambda i: m + ["design", ei, "--json", "--set", f"M={1.0 + 0.01 * i} kg"],
            )
        )
    if not args.no_sweep:
        out.append(
            (
                "sweep 10^4 points",
                lambda i: (
                    m
                    + [
                        "sweep",
                        mls,
                        "-d",
                        "state_feedback",
                        "--over",
                        "m=30g..60g:100",
                        "--over",
                        "x10=5mm..11mm:100",
                        # a new spec value each run: sweep results are reused from the cache
                        # when nothing changed, and this row times the sweep itself
                        "--set",
                        f"g={9.78 + 1e-6 * i}",
                    ]
                ),
            )
        )
        out.append(
            (
                "simulate 1 s",  # a new spec value each run, as the sweep (no cached simulation)
                lambda i: (
                    m
                    + [
                        "simulate",
                        mls,
                        "-d",
                        "pd",
                        "--t-end",
                        "1 s",
                        "--set",
                        f"g={9.78 + 1e-6 * i}",
                    ]
                ),
            )
        )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--no-ei", action="store_true", help="skip the E-I design (slowest row)")
    ap.add_argument("--no-sweep", action="store_true", help="skip the sweep and simulate rows")
    args = ap.parse_args()
    peer = octave_peer()
    if peer is None:
        print("note: octave-cli or ../shared/peers/octave missing: ratios to Octave are not shown")
    tmp = Path(tempfile.mkdtemp(prefix="maglev-bench-"))
    compileall.compile_dir(ROOT / "maglev_design", quiet=1)
    env = {**os.environ, "MAGLEV_CACHE_DIR": str(tmp / "cache")}
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    py_peer = (
        [sys.executable, str(PEERS / "espe_pycontrol.py")]
        if (PEERS / "espe_pycontrol.py").exists()
        else None
    )
    results: dict[str, list[tuple[float, float, float]]] = {}
    for label, make in [
        *rows(args, tmp / "cache"),
        *([("python-control peer", lambda i: py_peer)] if py_peer else []),
    ]:
        ours, theirs = [], []
        for i in range(args.runs):
            if label == "MLS design, cold":
                shutil.rmtree(tmp / "cache", ignore_errors=True)
            ours.append(measure(make(i), ROOT, env))
            if peer is not None:
                theirs.append(measure(peer[0], peer[1], env))
        results[label] = ours
        results.setdefault("Octave peer", []).extend(theirs)
        report(label, ours, theirs)
    if not args.no_sweep:
        sweep_jobs(args.runs, env)
    shutil.rmtree(tmp, ignore_errors=True)


def report(label: str, ours, theirs) -> None:
    wall = statistics.median(r[0] for r in ours)
    cpu = statistics.median(r[1] for r in ours)
    mem = max(r[2] for r in ours)
    line = f"{label:22s} wall {wall:7.3f} s  cpu {cpu:7.3f} s  peak {mem:6.1f} MiB"
    if "design" in label:
        line += " (ok)" if mem <= MEMORY_BUDGET else f" (OVER {MEMORY_BUDGET:g})"
    if theirs:
        o_wall = statistics.median(r[0] for r in theirs)
        o_cpu = statistics.median(r[1] for r in theirs)
        ratio, wall_ratio = cpu / o_cpu, wall / o_wall
        line += (
            f"   Octave cpu {o_cpu:6.3f} s wall {o_wall:6.3f} s"
            f"   ratio cpu {ratio:5.2f}x wall {wall_ratio:5.2f}x{verdict(label, ratio, wall_ratio)}"
        )
    print(line, flush=True)


def verdict(label: str, cpu_ratio: float, wall_ratio: float) -> str:
    """Budget verdict of a row: both the CPU and the wall ratio must be within it."""
    budget = BUDGET.get(label)
    if budget is None:
        return ""
    over = [name for name, r in (("cpu", cpu_ratio), ("wall", wall_ratio)) if r > budget]
    return "  within budget" if not over else f"  OVER budget {budget}x ({', '.join(over)})"


#: ``sweep -j 2`` against ``-j 1`` over 10^4 points, by wall on two cores (issue 17, item 3)
SWEEP_SPEEDUP_BUDGET = 1.6


def sweep_jobs(runs: int, env: dict) -> None:
    """``sweep -j 1`` and ``-j 2`` over the same 10^4 points, interleaved run by run: the speed-up
    by wall of the whole process and of the sweep phase the command reports (``N points in X s``:
    what ``-j`` parallelises; the start-up, the spec and the one design before it stay serial),
    with the verdict (CPU is user + system of the process and its workers).

    Each run sets a new spec value (``g``), so no sweep is served from the result cache; the
    values differ from the sweep row's above for the same reason.  Each run is a session of its
    own weighted as nice -20 where that is permitted (``design_sweep._own_group``): Linux shares
    the CPU between sessions (autogroup), so while other sessions keep both cores busy the two
    processes of ``-j 2`` get one session's share and the ratio would measure the machine.
    """
    cmd = maglev() + ["sweep", "specs/inteco_mls.yaml", "-d", "state_feedback"]
    cmd += ["--over", "m=30g..60g:100", "--over", "x10=5mm..11mm:100"]
    # warm-up: the plan, the .pyc files
    design_sweep.child(cmd + ["--set", "g=9.7899"], ROOT, env, own_group=True)
    times: dict[int, list[tuple[float, float, float]]] = {1: [], 2: []}
    for i in range(runs):
        for jobs in (1, 2):
            edit = f"g={9.79 + 1e-6 * (2 * i + jobs)}"
            edited = cmd + ["-j", str(jobs), "--set", edit]
            wall, cpu, _, err = design_sweep.child(edited, ROOT, env, own_group=True)
            times[jobs].append((wall, cpu, design_sweep._phase(err) or math.nan))
    (w1, c1, p1), (w2, c2, p2) = (
        tuple(statistics.median(r[k] for r in times[j]) for k in range(3)) for j in (1, 2)
    )
    # raising the weight needs root (or CAP_SYS_NICE); otherwise the sessions keep nice 0
    weight = "nice -20" if os.geteuid() == 0 else "nice 0 (not root)"
    print(
        f"{'sweep 10^4, -j 1 : -j 2':22s} wall {w1:7.3f} s : {w2:7.3f} s = {w1 / w2:4.2f}x"
        f"{_speedup_verdict(w1 / w2)}; the sweep phase {p1:6.3f} s : {p2:6.3f} s = "
        f"{p1 / p2:4.2f}x{_speedup_verdict(p1 / p2)}; cpu {c1:6.3f} s : {c2:6.3f} s; "
        f"load {os.getloadavg()[0]:.1f}, each run a session of its own at {weight}",
        flush=True,
    )


def _speedup_verdict(ratio: float) -> str:
    met = "within budget" if ratio >= SWEEP_SPEEDUP_BUDGET else "UNDER budget"
    return f" ({met} >= {SWEEP_SPEEDUP_BUDGET}x)"


if __name__ == "__main__":
    main()
