"""The command-line conventions of docs/cli.md, checked over every command (issue 20, and the
output items of issue 19): help and usage, completion, listed choices, one option naming rule
with hidden old spellings, results on stdout and warnings on stderr in every mode, strict JSON,
paths checked before the work and files written atomically."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import typing
from pathlib import Path

import pytest
from conftest import INTECO, ROOT, maglev_script, run_cli, run_console

from maglev_design.cli import app as app_module
from maglev_design.cli import cache

COMMANDS = ("design", "validate", "identify", "schema", "simulate", "plot", "report", "sweep")


def _strict(text: str):
    """``json.loads`` that refuses NaN and Infinity (RFC 8259)."""

    def refuse(name):
        raise ValueError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


# -- help, usage, choices --------------------------------------------------------------------------
@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_has_a_plain_usage_line(command):
    code, out, err = run_cli(command, "--help")
    assert code == 0 and err == ""
    usage = out.splitlines()[0]
    assert usage.startswith(f"Usage: maglev {command} [OPTIONS]")
    assert "{" not in usage and "}" not in usage
    hidden = {"--plot DIR", "-o DIR", "--out FILE"}  # old spellings: not shown
    assert not any(h in out for h in hidden if not (command == "sweep" and h == "--plot DIR"))


def test_no_arguments_prints_the_help_on_stdout():
    code, out, err = run_cli()
    assert code == 0 and err == ""
    assert out.startswith("Usage: maglev [OPTIONS] COMMAND") and "--install-completion" in out
    assert all(c in out for c in COMMANDS)


def test_enumerated_options_list_their_choices():
    """The choices the CLI lists are exactly the core's (so they cannot drift)."""
    from maglev_design.discretize import METHODS
    from maglev_design.emit.fixedpoint import PRECISIONS
    from maglev_design.emit.plots import KINDS

    assert typing.get_args(app_module.PlotKind) == (*KINDS, "all")
    assert set(typing.get_args(app_module.Precision)) == set(PRECISIONS)
    assert ("continuous", *METHODS) == app_module.IMPLEMENTATIONS
    assert "bode|nyquist|rlocus|step|pzmap" in run_cli("plot", "--help")[1]
    assert "float|double|q15|q31" in run_cli("design", "--help")[1]
    assert "|".join(app_module.IMPLEMENTATIONS) in run_cli("simulate", "--help")[1]
    code, _, err = run_cli("plot", str(INTECO), "-d", "pd", "--kind", "bodee", "-o", "x.png")
    assert code == 2 and "bode" in err
    code, _, err = run_cli("design", str(INTECO), "--emit-c", "x.h", "--precision", "q16")
    assert code == 2 and "q15" in err


def test_json_on_every_command_that_prints_results():
    for command in ("design", "validate", "identify", "simulate", "sweep"):
        assert "--json" in run_cli(command, "--help")[1], command


def test_sweep_jobs_help_promises_no_speed_up():
    text = " ".join(run_cli("sweep", "--help")[1].split())
    assert "may well be slower" in text


# -- completion ------------------------------------------------------------------------------------
def test_install_completion_in_bash(tmp_path):
    env = {**os.environ, "HOME": str(tmp_path), "SHELL": "/bin/bash"}
    proc = subprocess.run(
        [*maglev_script(), "--install-completion"],
        capture_output=True,
        text=True,
        env=env,
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    script = tmp_path / ".bash_completions" / "maglev.sh"
    assert "_maglev_completion" in script.read_text()
    assert str(script) in (tmp_path / ".bashrc").read_text()
    # what the installed script asks the program when <TAB> is pressed after `maglev des`
    ask = {
        **env,
        "_MAGLEV_COMPLETE": "complete_bash",
        "COMP_WORDS": "maglev des",
        "COMP_CWORD": "1",
    }
    proc = subprocess.run(maglev_script(), capture_output=True, text=True, env=ask, timeout=60)
    assert proc.stdout.split() == ["design"]
    # bash itself sources the script without an error
    bash = subprocess.run(
        ["bash", "-c", f"source '{script}' && complete -p maglev"],
        capture_output=True,
        text=True,
        env=env,
        timeout=60,
    )
    assert bash.returncode == 0 and "_maglev_completion" in bash.stdout


def test_show_completion_in_bash(tmp_path):
    env = {**os.environ, "HOME": str(tmp_path), "SHELL": "/bin/bash"}
    proc = subprocess.run(
        [*maglev_script(), "--show-completion"], capture_output=True, text=True, env=env, timeout=60
    )
    assert (
        proc.returncode == 0 and "complete -o default -F _maglev_completion maglev" in proc.stdout
    )


# -- typical invocations of every command: stdout, stderr, files -----------------------------------
def _invocations(tmp):
    """``(args, exit code, what stdout must hold, files that must exist)`` per command."""
    spec = str(INTECO)
    return [
        (["design", spec, "-d", "pd"], 0, "Linear model", []),
        (["validate", spec], 0, "ok: inteco_mls", []),
        (["identify", spec, "--out", f"{tmp}/fig"], 0, "identification", [f"{tmp}/fig/force.png"]),
        (["schema", "design"], 0, '"$schema"', []),
        (
            ["simulate", spec, "-d", "pd", "--t-end", "1.5s", "--csv", f"{tmp}/s.csv"],
            0,
            "Simulation of pd",
            [f"{tmp}/s.csv"],
        ),
        (["plot", spec, "-d", "pd", "-k", "pzmap", "-o", f"{tmp}/p.svg"], 0, "", [f"{tmp}/p.svg"]),
        (
            ["sweep", spec, "-d", "pd", "--over", "m=40g..50g:3", "--csv", f"{tmp}/w.csv"],
            0,
            "m 40 g..50 g (3)",
            [f"{tmp}/w.csv"],
        ),
    ]


def test_typical_invocations(tmp_path):
    for args, code, text, files in _invocations(tmp_path):
        got, out, err = run_cli(*args)
        assert got == code, (args, err)
        assert text in out, (args, out[:300])
        assert "Traceback" not in err and "warning:" not in out, args
        for f in files:
            assert os.path.getsize(f) > 0, (args, f)
        assert not list(tmp_path.rglob(".*.tmp")), args  # no temporary file left


def test_report_writes_its_folder(tmp_path):
    code, out, err = run_cli("report", str(INTECO), "--out", tmp_path / "rep", "--no-sim")
    assert code == 0 and out == "", err
    assert (tmp_path / "rep" / "report.html").stat().st_size > 0
    assert (tmp_path / "rep" / "report.md").exists() and list(
        (tmp_path / "rep" / "figures").iterdir()
    )


def test_simulate_csv_names_every_column_once(tmp_path):
    csv = tmp_path / "s.csv"
    code, _, err = run_cli(
        "simulate", INTECO, "-d", "pd", "--t-end", "1.5s", "--csv", csv, "--json"
    )
    assert code == 0, err
    head = csv.read_text().splitlines()[0].split(",")
    assert len(head) == len(set(head)) and head[:6] == [
        "t",
        "r",
        "x1",
        "x1_linear",
        "u",
        "u_linear",
    ]
    assert head[6:] == ["state_x1", "state_x2", "state_x3"]


def test_old_spellings_still_work_with_a_warning(tmp_path):
    code, _, err = run_cli("plot", INTECO, "-d", "pd", "-k", "pzmap", "--out", tmp_path / "p.png")
    assert code == 0 and "--out is deprecated" not in err and "plot --out FILE is deprecated" in err
    assert (tmp_path / "p.png").stat().st_size > 0
    code, _, err = run_cli("identify", INTECO, "--plot", tmp_path / "f")
    assert code == 0 and "--plot DIR is deprecated, use --out DIR" in err
    assert (tmp_path / "f" / "force.png").exists()


# -- --json parses, warnings reach stderr in both modes --------------------------------------------
def _warnings(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.startswith("warning: ")]


def test_design_warnings_on_stderr_in_both_modes():
    """pd's backward-Euler law is unstable in its sampled loop (|z| = 1.016): the document warns."""
    code, human, herr = run_cli("design", INTECO, "-d", "pd")
    assert code == 0 and "warning:" not in human
    code, out, jerr = run_cli("design", INTECO, "-d", "pd", "--json")
    doc = _strict(out)
    assert code == 0 and doc["warnings"]
    assert _warnings(herr) == _warnings(jerr) == [f"warning: {w}" for w in doc["warnings"]]
    assert any("backward_euler" in w and "unstable" in w for w in doc["warnings"])


def test_identify_warnings_on_stderr_in_both_modes():
    code, human, herr = run_cli("identify", INTECO)
    assert code == 0 and "warning:" not in human
    code, out, jerr = run_cli("identify", INTECO, "--json")
    doc = _strict(out)
    fits = doc["identification"]["fits"]
    expected = sum(len(r["warnings"]) for f in fits.values() for r in f["results"].values())
    assert expected > 0 and len(_warnings(herr)) == len(_warnings(jerr)) == expected
    assert _warnings(herr) == _warnings(jerr)


@pytest.mark.parametrize(
    "args",
    [
        ("validate", str(INTECO), "--json"),
        ("simulate", str(INTECO), "-d", "pd", "--t-end", "1.5s", "--json"),
        ("sweep", str(INTECO), "-d", "pd", "--over", "m=40g..50g:3", "--json"),
        ("schema", "spec"),
    ],
)
def test_json_of_each_command_parses(args):
    code, out, err = run_cli(*args)
    doc = _strict(out)
    assert code == 0 and isinstance(doc, dict), err
    if args[0] == "sweep":
        assert doc["axes"][0] == {"name": "m", "unit": "kg", "values": [0.04, 0.045, 0.05]}
        assert len(doc["points"]) == 3 and doc["stable_points"] == 3
    if args[0] == "validate":
        assert doc["valid"] and doc["designs"]["pd"] == "pd"


def test_strict_json_replaces_non_finite_numbers(capsys):
    from maglev_design.cli.console import print_json

    print_json({"simulations": {"pd": {"summary": [{"overshoot": float("inf")}]}}, "x": 1.0})
    doc = _strict(capsys.readouterr().out)
    assert doc["simulations"]["pd"]["summary"][0]["overshoot"] is None
    assert doc["non_finite"] == {"simulations.pd.summary.0.overshoot": "Infinity"}


def test_native_output_never_reaches_stdout():
    """What a C library prints on fd 1 (LAPACK's DLASCL message) goes to stderr instead."""
    code = (
        "import os; from maglev_design.cli.console import run_command, print_json\n"
        "def body():\n"
        "    os.write(1, b' ** On entry to DLASCL parameter number  4 had an illegal value\\n')\n"
        "    print_json({'a': 1})\n"
        "    return 0\n"
        "raise SystemExit(run_command(body))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd=ROOT
    )
    assert proc.returncode == 0
    assert _strict(proc.stdout) == {"a": 1}
    assert "DLASCL" in proc.stderr


# -- paths checked before the work, nothing written on error ---------------------------------------
def test_sweep_rejects_a_jpg_before_writing_the_csv(tmp_path):
    code, out, err = run_cli(
        "sweep", INTECO, "-d", "pd", "--over", "m=40g..50g:3",
        "--csv", tmp_path / "w.csv", "--plot", tmp_path / "w.jpg",
    )  # fmt: skip
    assert code == 2 and out == "" and ".png or .svg" in err
    assert list(tmp_path.iterdir()) == []


def test_design_writes_no_c_files_before_a_failing_bom(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    code, out, err = run_cli(
        "design", INTECO, "-d", "pd", "--emit-c", tmp_path / "x.h", "--bom", blocker / "bom.csv"
    )
    assert code == 2 and out == "" and "--bom" in err and "not a directory" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_identify_prints_nothing_before_a_failing_out(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    code, out, err = run_cli("identify", INTECO, "--out", blocker)
    assert code == 2 and out == "" and "is a file, expected a directory" in err


@pytest.mark.parametrize(
    "args",
    [
        ("simulate", str(INTECO), "-d", "pd", "--t-end", "0.1s", "--csv", "{missing}/s.csv"),
        ("plot", str(INTECO), "-d", "pd", "-k", "pzmap", "-o", "{missing}/p.png"),
        ("sweep", str(INTECO), "-d", "pd", "--over", "m=40g..50g:2", "--csv", "{missing}/w.csv"),
        ("report", str(INTECO), "--out", "{missing}/rep"),
    ],
)
def test_unwritable_outputs_are_one_line_errors(tmp_path, args):
    """A path below a regular file can never be written: exit 2 before any work, no traceback."""
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    args = [a.replace("{missing}", str(blocker / "sub")) for a in args]
    code, out, err = run_cli(*args)
    assert code == 2 and out == "" and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1 and "not a directory" in err


def test_read_only_folder_is_refused(tmp_path, monkeypatch):
    """A folder the user may not write in is refused before any work.  Root may write anywhere
    (CI runs as root), so the permission answer of ``os.access`` is the one of a normal user."""
    import maglev_design.cli.output as output

    ro = tmp_path / "ro"
    ro.mkdir()
    real_access = os.access
    monkeypatch.setattr(
        output.os, "access", lambda p, mode: False if Path(p) == ro else real_access(p, mode)
    )
    code, _, err = run_cli("plot", INTECO, "-d", "pd", "-k", "pzmap", "-o", ro / "p.png")
    assert code == 2 and "permission denied" in err
    assert not (ro / "p.png").exists()


def test_commit_leaves_nothing_when_one_file_fails(tmp_path):
    from maglev_design.cli.output import Outputs
    from maglev_design.errors import UsageError

    (tmp_path / "b").mkdir()
    outputs = Outputs()
    outputs.add(tmp_path / "a.txt", "first")
    outputs.add(tmp_path / "b", "cannot replace a directory")
    with pytest.raises(UsageError, match="cannot write"):
        outputs.commit()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b"]


def test_out_with_bom_writes_no_c_files_and_warns_on_an_empty_bom(tmp_path):
    """inteco_mls has no analog stages: the BOM is empty (a warning says so), no C files."""
    code, out, err = run_cli(
        "design", INTECO, "-d", "pd", "--bom", tmp_path / "bom.csv", "--out", tmp_path / "out",
        "--json",
    )  # fmt: skip
    assert code == 0, err
    assert "warning: --bom" in err and "no analog stages" in err
    assert (tmp_path / "bom.csv").read_text().startswith("ref,")
    assert not (tmp_path / "out").exists() or not list((tmp_path / "out").glob("*.[ch]"))
    assert "files" not in _strict(out)


# -- the cache serves only valid documents of this version -----------------------------------------
@pytest.mark.parametrize(
    "entry",
    ["{}", '{"schema_version": 1}', "[]", "BAD_VERSION"],
)
def test_cache_entry_not_a_document_is_recomputed(tmp_path, monkeypatch, lin_specs, entry):
    monkeypatch.setenv("MAGLEV_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(cache, "_source_fingerprint", lambda: "fixed-for-the-test")
    first = run_cli("design", lin_specs["inteco"], "--json")
    (path,) = (tmp_path / "cache").glob("*.json")
    if entry == "BAD_VERSION":
        doc = json.loads(path.read_text())
        doc["tool"]["version"] = "0.0.0-other"
        entry = json.dumps(doc)
    assert cache.valid_document(json.loads(path.read_text()))
    path.write_text(entry)
    assert not cache.valid_document(json.loads(entry))
    again = run_cli("design", lin_specs["inteco"], "--json")
    assert again == first and again[0] == 0
    code, out, err = run_cli("design", lin_specs["inteco"])  # the table view of the entry
    assert code == 0 and "Linear model" in out and "Traceback" not in err


def test_console_script_json_is_clean_on_stdout():
    code, out, err = run_console("validate", INTECO, "--json")
    assert code == 0 and _strict(out)["spec"]["name"] == "inteco_mls", err


def test_simulate_json_of_a_diverging_run_is_strict():
    """pd's backward-Euler law leaves the valid range (|z| = 1.016 in its sampled loop): the energy
    growth is unbounded; before, the document carried a bare ``Infinity``."""
    code, out, err = run_cli(
        "simulate", INTECO, "-d", "pd", "--implementation", "backward_euler", "--t-end", "3s",
        "--json",
    )  # fmt: skip
    assert code == 1 and "fails on the nonlinear model" in err
    doc = _strict(out)
    path = "simulations.pd.runs.0.nonlinear.checks.energy_growth"
    assert doc["non_finite"] == {path: "Infinity"}
    assert doc["simulations"]["pd"]["runs"][0]["nonlinear"]["checks"]["energy_growth"] is None


def test_simulate_prints_the_default_step_in_engineering_units():
    """The default step of inteco_mls' pd is 1.52e-6 m: printed as 1.52 µm, not a bare number."""
    import re

    code, out, err = run_cli("simulate", INTECO, "-d", "pd", "--t-end", "1.5s")
    assert code == 0, err
    assert re.search(r"reference y0 \+ 1\.52 µm\*step\(0\)", out), out[:400]
    assert "note: reference: a step of 1.52 µm" in out and "e-06" not in out


def test_design_document_with_a_non_finite_number_is_strict_and_valid(lin_specs, capsys):
    """A design document holding an infinite number prints as strict JSON (null in place, the path
    in non_finite, a field the shipped schema describes)."""
    from importlib import resources

    import jsonschema

    from maglev_design.cli.console import print_json

    code, out, _ = run_cli("design", lin_specs["inteco"], "--json")
    doc = json.loads(out)
    doc["parameters"]["m"] = float("inf")
    capsys.readouterr()
    print_json(doc)
    printed = _strict(capsys.readouterr().out)
    schema = json.loads(
        resources.files("maglev_design")
        .joinpath("schemas", "design-output.schema.json")
        .read_text()
    )
    assert printed["parameters"]["m"] is None
    assert printed["non_finite"] == {"parameters.m": "Infinity"}
    # the schema knows the non_finite field (the null itself breaks that field's number type, as
    # a non-finite value breaks the design it belongs to)
    jsonschema.Draft202012Validator(schema).validate(
        {**printed, "parameters": doc["parameters"] | {"m": 1.0}}
    )


def test_cache_entry_as_written_skips_the_schema_check_and_an_edited_one_takes_it(
    tmp_path, monkeypatch, lin_specs
):
    """The digest stored beside an entry lets a repeated design skip ``jsonschema`` (its import
    and check were 0.12 s of a 0.3 s repeated design); any other text of the entry is checked
    whole, and one that breaks the schema is recomputed."""
    import jsonschema

    monkeypatch.setenv("MAGLEV_CACHE_DIR", str(tmp_path / "cache"))
    checked = []
    real = jsonschema.Draft202012Validator
    monkeypatch.setattr(jsonschema, "Draft202012Validator", lambda s: checked.append(1) or real(s))
    first = run_cli("design", lin_specs["inteco"], "--json")
    (path,) = (tmp_path / "cache").glob("*.json")
    key = path.stem
    assert cache.load(key) == json.loads(first[1]) and checked == []
    doc = json.loads(path.read_text())
    doc["designs"]["pd"] = "not a design"  # JSON, right top-level fields, wrong inside
    path.write_text(json.dumps(doc))
    assert cache.load(key) is None and checked == [1]
    assert run_cli("design", lin_specs["inteco"], "--json") == first
