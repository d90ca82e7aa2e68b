"""The E-I design after a parameter edit beside the Octave peer, and ``sweep -j 1`` beside ``-j 2``.

    python benchmarks/design_sweep.py [--runs 5] [--before /path/to/other/checkout]
                                      [--no-design] [--no-sweep] [--priority]

Whole processes, interleaved (one run of each command in turn, so the shared machine's load hits
them alike), medians of wall time and of CPU time (user + system of the child and its waited-for
children, from ``os.wait4``), and their ratios:

* ``maglev design specs/ei_levitator.yaml --json`` with a new ``--set M=...`` each run (the
  document cache misses; the circuits' formula cache is warm, as after any earlier design)
  against the ESPE annex scripts in GNU Octave (``../shared/peers/octave/espe_all.m`` run by
  ``octave --no-gui -q``; issue 17's budget: at most 6x).  ``--before DIR`` adds the same design
  run from another checkout (``PYTHONPATH=DIR``, this interpreter), e.g. the commit before a change;
* ``maglev sweep specs/inteco_mls.yaml -d state_feedback`` over 100 x 100 points with ``-j 1`` and
  ``-j 2`` (issue 17: ``-j 2`` at least 1.6x faster on two cores, by wall), a new ``--set g=...``
  each run, and the sweep phase alone as the command reports it (``N points in X s``); then, in
  one process, the serial part before the sweep and ``run_sweep`` with 1 and 2 jobs (the CPU of
  this process and of its forked children).  ``--before DIR`` times that checkout's sweeps too.

``--priority`` runs each command in a session of its own weighted as nice -20.  Linux shares the
CPU between sessions (autogroup), not processes: while other sessions keep both cores busy,
``-j 2`` gets no more CPU than ``-j 1`` and the wall ratio says nothing about the code.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# ``../shared/peers`` of the main checkout; a worktree one level deeper finds it one level up
PEERS = next(
    (d / "shared" / "peers" for d in ROOT.parents if (d / "shared" / "peers").is_dir()),
    ROOT.parent / "shared" / "peers",
)
EI, MLS = "specs/ei_levitator.yaml", "specs/inteco_mls.yaml"


#: ``--priority``: each measured command in a session of its own whose scheduling group weighs
#: as nice -20 (see :func:`_own_group`)
PRIORITY = {"on": False}


def _own_group() -> None:
    """In the child before exec: a new session, hence a new autogroup, weighted as nice -20.

    With ``kernel.sched_autogroup_enabled`` (Linux' default) the CPU is shared fairly between
    sessions, not processes: while other sessions keep both cores busy, the two processes of
    ``sweep -j 2`` share the one session's share and cannot run faster than ``-j 1``, whatever the
    code does.  Weighting the measured session approximates an idle machine (needs
    CAP_SYS_NICE; without it the weight stays and only the new session remains).
    """
    os.setsid()
    try:
        with open("/proc/self/autogroup", "w") as f:
            f.write("-20")
    except OSError:
        pass


def run(cmd: list[str], cwd: Path, env: dict) -> tuple[float, float, str]:
    """``(wall s, CPU s, stderr)`` of one child process (and its children); in a session of its
    own when ``--priority`` is on."""
    wall, cpu, _, err = child(cmd, cwd, env, own_group=PRIORITY["on"])
    return wall, cpu, err


def child(
    cmd: list[str], cwd: Path, env: dict, own_group: bool = False
) -> tuple[float, float, float, str]:
    """``(wall s, CPU s, peak MiB, stderr)`` of one child process and its waited-for children
    (``os.wait4``); ``own_group`` runs it in a session of its own (:func:`_own_group`).  Also
    ``peers.py``'s measurement."""
    start = time.perf_counter()
    proc = subprocess.Popen(
        cmd,
        cwd=cwd,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_own_group if own_group else None,
    )
    err = proc.stderr.read()
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    if os.waitstatus_to_exitcode(status) not in (0, 1):
        raise SystemExit(f"{' '.join(cmd)} failed: {err[-400:]}")
    return wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024, err


def maglev(checkout: Path | None = None) -> tuple[list[str], dict]:
    env = dict(os.environ)
    if checkout is not None:
        env["PYTHONPATH"] = str(checkout)
    return [sys.executable, "-m", "maglev_design"], env


def rows(args, cache: Path) -> list[tuple[str, object, Path, dict]]:
    """``(label, command of the run index, cwd, env)``."""
    out = []
    if not args.no_design:
        if (PEERS / "octave" / "espe_all.m").exists() and shutil.which("octave"):
            peer = ["octave", "--no-gui", "-q", "espe_all.m"]
            out.append(("Octave peer", lambda i: peer, PEERS / "octave", dict(os.environ)))
        for label, checkout in (("E-I design, edited", None), ("E-I design, before", args.before)):
            if label.endswith("before") and checkout is None:
                continue
            cmd, env = maglev(checkout)
            env["MAGLEV_CACHE_DIR"] = str(cache / label.replace(" ", "_").replace(",", ""))
            out.append(
                (
                    label,
                    lambda i, cmd=cmd: (
                        cmd + ["design", EI, "--json", "--set", f"M={29.9 - 0.01 * i} kg"]
                    ),
                    checkout or ROOT,  # `python -m` puts the working directory first on sys.path
                    env,
                )
            )
    if not args.no_sweep:
        for checkout in (None, args.before) if args.before else (None,):
            out += _sweep_rows(cache, checkout)
    return out


def _sweep_rows(cache: Path, checkout: Path | None) -> list:
    """``sweep -j 1`` and ``-j 2`` over 10^4 points (of ``checkout``, or this one)."""
    out = []
    cmd, env = maglev(checkout)
    tag = "" if checkout is None else ", before"
    env["MAGLEV_CACHE_DIR"] = str(cache / f"sweep{tag.strip(', ')}")
    over = ["--over", "m=30g..60g:100", "--over", "x10=5mm..11mm:100"]
    for jobs in (1, 2):
        out.append(
            (
                f"sweep 10^4, -j {jobs}{tag}",
                # a new spec value each run (and per -j): a sweep whose spec and options did
                # not change is served from the result cache and would time nothing
                lambda i, jobs=jobs: (
                    cmd
                    + ["sweep", MLS, "-d", "state_feedback", *over]
                    + ["-j", str(jobs), "--set", f"g={9.78 + 1e-6 * (2 * i + jobs)}"]
                ),
                checkout or ROOT,
                env,
            )
        )
    return out


#: ``sweep -j 2`` against ``-j 1`` over 10^4 points, by wall (issue 17, build item 3)
SPEEDUP_BUDGET = 1.6

PHASES = """
import os, resource, sys, time
for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(name, "1")
t0, c0 = time.perf_counter(), time.process_time()
from maglev_design.cli.simulate import load_checked
from maglev_design.pipeline import run
from maglev_design.sim.sweep import parse_axis, run_sweep
spec = load_checked(sys.argv[1], (sys.argv[2],), ("state_feedback",))
axes = [parse_axis(o, spec) for o in ("m=30g..60g:100", "x10=5mm..11mm:100")]
dr = run(spec, ("state_feedback",))
print(f"serial  imports, load, design   wall {time.perf_counter() - t0:6.3f} s  CPU "
      f"{time.process_time() - c0:6.3f} s   sympy imported: {'sympy' in sys.modules}")
for jobs in (1, 2, 1, 2):
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    t, c = time.perf_counter(), time.process_time()
    run_sweep(dr, "state_feedback", axes, jobs=jobs)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    child = after.ru_utime + after.ru_stime - kids.ru_utime - kids.ru_stime
    print(f"run_sweep -j {jobs}                 wall {time.perf_counter() - t:6.3f} s  CPU "
          f"{time.process_time() - c:6.3f} s here + {child:6.3f} s in children")
"""


def phases() -> None:
    """In one process: the serial part before the sweep, then ``run_sweep`` with 1 and 2 jobs
    (wall, this process' CPU and the forked children's)."""
    env = {**os.environ, "MAGLEV_CACHE_DIR": tempfile.mkdtemp(prefix="maglev-phases-")}
    for edit in ("g=9.7811", "g=9.7812"):  # the first writes the model's plan (cold)
        out = subprocess.run(
            [sys.executable, "-c", PHASES, MLS, edit],
            cwd=ROOT,
            env=env,
            capture_output=True,
            text=True,
            check=True,
        )
    print("in-process phases (plan warm):")
    print(out.stdout, end="")
    shutil.rmtree(env["MAGLEV_CACHE_DIR"], ignore_errors=True)


def _phase(err: str) -> float | None:
    m = re.search(r"(\d+) points in ([\d.]+) s", err)
    return float(m.group(2)) if m else None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--before", type=Path, default=None, help="another checkout to time too")
    ap.add_argument("--no-design", action="store_true")
    ap.add_argument("--no-sweep", action="store_true")
    ap.add_argument(
        "--priority",
        action="store_true",
        help="run each command in a session of its own weighted as nice -20 (Linux autogroup): "
        "on a machine other sessions keep busy, the wall ratios then approach an idle machine's",
    )
    args = ap.parse_args()
    PRIORITY["on"] = args.priority
    with tempfile.TemporaryDirectory(prefix="maglev-bench-") as tmp:
        table = rows(args, Path(tmp))
        for _, cmd, cwd, env in table:  # warm-up: page cache, formula cache, .pyc files
            run(cmd(-1), cwd, env)
        times: dict[str, list[tuple[float, float, float | None]]] = {r[0]: [] for r in table}
        for i in range(args.runs):
            for label, cmd, cwd, env in table:
                wall, cpu, err = run(cmd(i), cwd, env)
                times[label].append((wall, cpu, _phase(err)))
    med = {
        k: (
            statistics.median(w for w, _, _ in v),
            statistics.median(c for _, c, _ in v),
            statistics.median(p for _, _, p in v) if all(p is not None for *_, p in v) else None,
        )
        for k, v in times.items()
    }
    print(
        f"{args.runs} interleaved runs, medians; load average {os.getloadavg()[0]:.1f}"
        + ("; each run in its own session at autogroup nice -20" if args.priority else "")
    )
    print(f"{'run':<24}{'wall s':>9}{'CPU s':>9}{'phase s':>9}")
    for k, (w, c, p) in med.items():
        print(f"{k:<24}{w:>9.3f}{c:>9.3f}{'' if p is None else f'{p:9.3f}':>9}")
    if "Octave peer" in med:
        ow, oc, _ = med["Octave peer"]
        for k in ("E-I design, edited", "E-I design, before"):
            if k in med:
                print(f"{k} / Octave: {med[k][0] / ow:.1f}x wall, {med[k][1] / oc:.1f}x CPU")
    for tag in ("", ", before"):
        if f"sweep 10^4, -j 1{tag}" not in med:
            continue
        (w1, c1, p1), (w2, c2, p2) = med[f"sweep 10^4, -j 1{tag}"], med[f"sweep 10^4, -j 2{tag}"]
        ratio = w1 / w2
        verdict = "within budget" if ratio >= SPEEDUP_BUDGET else "UNDER budget"
        print(f"sweep{tag} -j 1 / -j 2: {ratio:.2f}x wall (whole process; {verdict} >= ", end="")
        print(f"{SPEEDUP_BUDGET}x)", end="")
        print(f", {p1 / p2:.2f}x sweep phase" if p1 and p2 else "", end="")
        print(f"; CPU {c1:.2f} s vs {c2:.2f} s")
    if "sweep 10^4, -j 1" in med:
        phases()


if __name__ == "__main__":
    main()
