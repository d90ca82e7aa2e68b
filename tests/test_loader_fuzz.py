"""Fuzzing the spec loader: whatever the text, ``read_yaml`` + ``apply_overrides`` + ``build_spec``
either succeed or raise :class:`SpecError` / :class:`UsageError` -- never any other exception.

Inputs: random text; the shipped specs' text with characters or lines deleted, inserted, replaced
or duplicated; the shipped specs with values swapped for random scalars, lists and mappings; and
random ``--set`` strings.  Every message is also checked to render as one line per problem.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import hashlib
import re

from conftest import EI, INTECO, without_designs
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from maglev_design.cli.console import error_lines
from maglev_design.errors import SpecError, UsageError
from maglev_design.spec.load import apply_overrides
from maglev_design.spec.validate import build_spec
from maglev_design.spec.yamlio import read_yaml

SETTINGS = settings(
    max_examples=300,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
#: the mutated texts are parsed by YAML each time: fewer examples keep the suite fast
SLOW = settings(SETTINGS, max_examples=150)
#: the foundation sections of both specs, the INTECO one with its designs (parsing cost grows
#: with the length of the text; the sections later issues add are theirs to fuzz)
TEXTS = [
    without_designs(INTECO.read_text(encoding="utf-8"), also=("designs",)),
    without_designs(EI.read_text(encoding="utf-8")),
]
PARAMETER_NAMES = sorted({m for t in TEXTS for m in re.findall(r"^  (\w+):", t, flags=re.M)})
#: spans that hold a value: after "key: " up to the end of the line, a comma or a closing brace
VALUE = re.compile(r"(?<=: )[^,{}\n#]+")


def load(text: str, overrides=()):
    """The loader pipeline of ``load_spec`` on text (no file needed)."""
    doc = read_yaml(text, "fuzz.yaml")
    apply_overrides(doc, list(overrides))
    return build_spec(doc, hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest())


@functools.cache
def _parsed(text: str):
    return read_yaml(text, "fuzz.yaml")


def load_parsed(text: str, overrides=()):
    """:func:`load` on a fresh copy of the parsed text (YAML parsing is the slow part)."""
    doc = _parsed(text)
    doc = dataclasses.replace(doc, data=copy.deepcopy(doc.data))
    apply_overrides(doc, list(overrides))
    return build_spec(doc, "0" * 64)


def check(text: str, overrides=(), loader=load) -> None:
    try:
        loader(text, overrides)
    except (SpecError, UsageError) as exc:
        lines = error_lines(exc)
        assert lines and all("\n" not in line and "\r" not in line for line in lines), lines
        if isinstance(exc, SpecError):
            assert len(lines) == len(exc.problems)


# -- strategies ----------------------------------------------------------------------------------------
scalars = st.one_of(
    st.integers(min_value=-(10**30), max_value=10**30).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(
        [
            ".inf",
            "-.inf",
            ".nan",
            "~",
            "null",
            "true",
            "no",
            "0x1F",
            "0o17",
            "1e3",
            "1_000",
            "2020-01-01",
            "8 mm",
            "8 kg",
            "80 %",
            "1/0",
            "x1**2",
            "exp(-x1)",
            "'quoted'",
            '"x"',
            "!!python/name:os.system",
            "&a 1",
            "*a",
            "[",
            "{",
            "}",
            "]",
            ":",
            "- 1",
            "|",
            ">",
            "'x3**2*(Femp1/Femp2)'",
            "9" * 400,
            "1e400",
            "x.real",
            "__import__('os')",
        ]
    ),
    st.text(alphabet=st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=12),
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4).map(lambda v: "[" + ", ".join(v) + "]"),
        st.dictionaries(
            st.sampled_from(["value", "unit", "kind", "min", "x", "num", "1"]), inner, max_size=3
        ).map(lambda d: "{" + ", ".join(f"{k}: {v}" for k, v in d.items()) + "}"),
    ),
    max_leaves=6,
)


@st.composite
def mutated(draw) -> str:
    text = draw(st.sampled_from(TEXTS))
    for _ in range(draw(st.integers(1, 4))):
        op = draw(
            st.sampled_from(
                [
                    "delete",
                    "insert",
                    "replace_char",
                    "delete_line",
                    "duplicate_line",
                    "replace_line",
                    "swap_value",
                    "indent",
                ]
            )
        )
        lines = text.split("\n")
        if op in ("delete", "insert", "replace_char"):
            i = draw(st.integers(0, max(0, len(text) - 1)))
            j = min(len(text), i + draw(st.integers(1, 8)))
            piece = draw(st.text(max_size=6)) if op != "delete" else ""
            text = text[:i] + piece + text[j if op != "insert" else i :]
        elif op in ("delete_line", "duplicate_line", "replace_line", "indent"):
            k = draw(st.integers(0, len(lines) - 1))
            if op == "delete_line":
                del lines[k]
            elif op == "duplicate_line":
                lines.insert(k, lines[k])
            elif op == "indent":
                lines[k] = draw(st.sampled_from(["", " ", "  ", "\t", "    "])) + lines[k].lstrip()
            else:
                lines[k] = draw(st.text(max_size=30))
            text = "\n".join(lines)
        else:
            spans = list(VALUE.finditer(text))
            if spans:
                m = draw(st.sampled_from(spans))
                text = text[: m.start()] + draw(values) + text[m.end() :]
    return text


override_items = st.one_of(
    st.text(max_size=30),
    st.builds(
        lambda n, v: f"{n}={v}", st.sampled_from(PARAMETER_NAMES + ["x11", "M", "nope", ""]), values
    ),
    st.builds(
        lambda p, v: f"{p}={v}",
        st.sampled_from(
            [
                "designs.pd.overshoot",
                "designs.pd",
                "designs.new.kind",
                "designs.0",
                "model.states.x1.min",
                "model.dynamics.x1",
                "operating_point.fix.x1",
                "operating_point.solve.0",
                "operating_point.solve.9",
                "parameters.m.value",
                "parameters.m.unit",
                "name",
                "name.x",
                "cases.light.M",
                "blocks.estimator.num.0",
                "model",
                "designs..x",
                "a.b",
                ".",
                "parameters.",
                "parameters.m.value.x",
            ]
        ),
        values,
    ),
)


# -- the properties ------------------------------------------------------------------------------------
@SETTINGS
@given(st.text(max_size=300))
def test_random_text(text):
    check(text)


@SETTINGS
@given(mutated())
def test_mutated_specs(text):
    check(text)


@SETTINGS
@given(st.lists(override_items, min_size=1, max_size=4))
def test_random_overrides(items):
    check(TEXTS[0], items, load_parsed)
    check(TEXTS[1], items, load_parsed)


@SLOW
@given(mutated(), st.lists(override_items, max_size=2))
def test_mutated_specs_with_overrides(text, items):
    check(text, items)


def test_shipped_specs_load():
    for text in TEXTS:
        spec = load(text)
        assert spec.parameters and (spec.model is not None)
    assert {d.name for d in load(TEXTS[0]).designs} >= {"pd"}


# -- libyaml's route reads exactly what the Python route reads ------------------------------------
def python_route(text: str):
    """``read_yaml`` with the libyaml route switched off (PyYAML's pure-Python composer)."""
    from unittest import mock

    from maglev_design.spec import yamlio

    with mock.patch.object(yamlio, "_read_with_libyaml", lambda text, file: None):
        try:
            return yamlio.read_yaml(text, "fuzz.yaml")
        except SpecError as exc:
            return exc


def same_reading(text: str) -> None:
    """Where libyaml's route accepts a text, the Python route reads the same data, lines and
    problems; where it declines, ``read_yaml`` gives what the Python route gives."""
    from maglev_design.spec.yamlio import _read_with_libyaml

    fast, slow = _read_with_libyaml(text, "fuzz.yaml"), python_route(text)
    if fast is None:
        return
    assert not isinstance(slow, SpecError), (text, slow)
    assert repr(fast.data) == repr(slow.data)  # repr: a .nan equals itself
    assert (fast.lines, fast.problems) == (slow.lines, slow.problems)


@SETTINGS
@given(mutated())
def test_libyaml_route_agrees_on_mutated_specs(text):
    same_reading(text)


@SETTINGS
@given(st.text(max_size=300))
def test_libyaml_route_agrees_on_random_text(text):
    same_reading(text)


def test_libyaml_route_reads_the_shipped_specs_and_declines_over_the_limits():
    from maglev_design.spec import yamlio

    for text in (INTECO.read_text(encoding="utf-8"), EI.read_text(encoding="utf-8")):
        fast, slow = yamlio._read_with_libyaml(text, "fuzz.yaml"), python_route(text)
        assert fast is not None and fast == slow
    deep = "a: " + "[" * (yamlio.MAX_DEPTH + 1) + "]" * (yamlio.MAX_DEPTH + 1)
    assert yamlio._read_with_libyaml(deep, "x.yaml") is None
    assert "too deep" in str(python_route(deep))
    wide = "a: [" + ", ".join(["1"] * 50_001) + "]"
    assert yamlio._read_with_libyaml(wide, "x.yaml") is None
    assert "too large" in str(python_route(wide))
