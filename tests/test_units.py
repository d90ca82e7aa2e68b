"""Tests for maglev_design.spec.units: quantities, units, dimensions and formatting."""

from __future__ import annotations

import math
import subprocess
import sys
from fractions import Fraction

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from maglev_design.errors import UnitError
from maglev_design.spec.units import (
    DIMENSIONLESS,
    Unit,
    dimension_name,
    format_quantity,
    parse_quantity,
    parse_unit,
)

TWO_PI = 2 * math.pi

# ----------------------------------------------------------------------------- parse_quantity

GOOD = [
    # (value, expected unit, SI value)
    ("8 mm", None, 0.008),
    ("8 mm", "m", 0.008),
    ("8mm", "m", 0.008),
    ("  8   mm  ", "m", 0.008),
    ("0.0448 kg", "kg", 0.0448),
    ("44.8 g", "kg", 0.0448),
    ("3 mg", "kg", 3e-6),
    ("16.44 mH", "H", 0.01644),
    ("2.835e-2 m", "m", 0.02835),
    ("2.835E-2 m", "m", 0.02835),
    ("80 %", None, 0.8),
    ("80 %", "", 0.8),
    ("80%", "1", 0.8),
    ("1.5e-3", None, 1.5e-3),
    ("1.5e-3", "kg", 1.5e-3),
    ("-3", "A", -3.0),
    ("+3.5", None, 3.5),
    (".5 m", "m", 0.5),
    ("5. m", "m", 5.0),
    ("\u22125 mA", "A", -0.005),  # unicode minus
    ("6 A/V", "A/V", 6.0),
    ("1.77e-5 N*m^2/A^2", "N*m^2/A^2", 1.77e-5),
    ("1.77e-5 N·m²/A²", "N*m^2/A^2", 1.77e-5),
    ("1.77e-5 kg*m^3*s^-2*A^-2", "N*m^2/A^2", 1.77e-5),
    ("25 cm^2", None, 25e-4),
    ("25 cm**2", None, 25e-4),
    ("25 cm²", "m^2", 25e-4),
    ("2 cm³", "m^3", 2e-6),
    ("1 krad/s", "rad/s", 1000.0),
    ("3571.4 Hz", "Hz", 3571.4),
    ("3571.4 Hz", "1/s", 3571.4),
    ("3571.4 Hz", None, 3571.4),
    ("53.33 mV/A", "V/A", 0.05333),
    ("53.33 mV/A", "ohm", 0.05333),
    ("200 kΩ", "Ω", 200e3),
    ("200 k\u2126", "ohm", 200e3),  # OHM SIGN
    ("200 kohm", "ohm", 200e3),
    ("9.81 m/s^2", "m/s^2", 9.81),
    ("9.81 m/s²", "m*s^-2", 9.81),
    ("9.81 m·s⁻²", "m/s^2", 9.81),
    ("1 kg*m/s²", "N", 1.0),
    ("1 kg⋅m/s²", "N", 1.0),
    ("1 N * m", "J", 1.0),
    ("5 V/m", "V/m", 5.0),
    ("2 m·s", "m*s", 2.0),
    ("3 1/s", "Hz", 3.0),
    ("3 s^-1", "Hz", 3.0),
    ("3 s⁻¹", "Hz", 3.0),
    ("5 ms", "s", 0.005),
    ("5 us", "s", 5e-6),
    ("5 µs", "s", 5e-6),
    ("5 μs", "s", 5e-6),
    ("5 ns", "s", 5e-9),
    ("5 pF", "F", 5e-12),
    ("1 µF", "F", 1e-6),
    ("5 mA", "A", 0.005),
    ("5 mV", "V", 0.005),
    ("1.2 T", "T", 1.2),
    ("3 mWb", "Wb", 3e-3),
    ("5 kN", "N", 5e3),
    ("2 MW", "W", 2e6),
    ("2 GHz", "Hz", 2e9),
    ("7 mJ", "J", 7e-3),
    ("3 mS", "S", 3e-3),
    ("3 uC", "C", 3e-6),
    ("1 cm", "m", 0.01),
    ("2 km", "m", 2000.0),
    ("90 deg", "rad", math.pi / 2),
    ("90°", "rad", math.pi / 2),
    ("180 °", None, math.pi),
    ("1 rad", "rad", 1.0),
    ("5 mrad", "rad", 5e-3),
    ("20 dB", "", 10.0),
    ("-20 dB", "1", 0.1),
    ("0 dB", None, 1.0),
    ("6 dB", "dB", 10 ** (6 / 20)),
    (3, "kg", 3.0),
    (2.5, None, 2.5),
    (Fraction(1, 4), "m", 0.25),
    (0, "m", 0.0),
]


@pytest.mark.parametrize(("value", "unit", "expected"), GOOD)
def test_parse_quantity_good(value, unit, expected):
    result = parse_quantity(value, unit)
    assert type(result) is float
    assert result == pytest.approx(expected, rel=1e-12, abs=0)


def test_exact_decimal_results():
    # prefixes are exact fractions: "16.44 mH" is the double nearest 0.01644, not 16.44 * 1e-3
    assert parse_quantity("16.44 mH") == 0.01644
    assert parse_quantity("53.33 mV/A") == 0.05333
    assert parse_quantity("25 cm²") == 0.0025


# ------------------------------------------------------------------- Hz <-> rad/s conversion


@pytest.mark.parametrize(
    ("value", "unit", "expected"),
    [
        ("1 Hz", "rad/s", TWO_PI),
        ("3571.4 Hz", "rad/s", 3571.4 * TWO_PI),
        ("2 kHz", "rad/s", 2000 * TWO_PI),
        ("50 Hz", "rad*s^-1", 50 * TWO_PI),
        ("1 krad/s", "rad/s", 1000.0),  # already angular: no conversion
        ("1 1/s", "rad/s", 1.0),  # 1/s is taken as rad/s
        ("3 s^-1", "rad/s", 3.0),
        ("5", "rad/s", 5.0),  # bare numbers are SI: no conversion
        (5, "rad/s", 5.0),
        ("360 deg/s", "rad/s", TWO_PI),
        ("1 krad/s", "Hz", 1000 / TWO_PI),  # the reverse direction
        (f"{TWO_PI} rad/s", "Hz", 1.0),
        ("360 deg/s", "Hz", 1.0),
        ("1 Hz", "Hz", 1.0),
        ("1 Hz", None, 1.0),  # no expected unit: Hz = 1/s
        ("1 Hz", "1/s", 1.0),
    ],
)
def test_hz_rad_rule(value, unit, expected):
    assert parse_quantity(value, unit) == pytest.approx(expected, rel=1e-12)


# ----------------------------------------------------------------------------- bad quantities

BAD = [
    # (value, expected unit, substrings of the message)
    ("4.7 k", None, ["'k' is a bare prefix"]),
    ("4.7 µ", None, ["bare prefix"]),
    ("2 G", None, ["bare prefix"]),
    ("30 mm", "kg", ["expected a mass (kg)", "'30 mm'", "(a length)"]),
    ("3 mm", "", ["expected a dimensionless quantity (1)", "(a length)"]),
    ("3 m", "N*m^2/A^2", ["kg·m³·s⁻²·A⁻²", "(N*m^2/A^2)", "a length"]),
    ("3 V", "A", ["expected a current (A)", "(a voltage)"]),
    ("3 H", "F", ["expected a capacitance (F)", "(an inductance)"]),
    ("3 Hz", "s", ["expected a time (s)", "(a frequency)"]),
    ("1 Hz", "rad", ["expected a dimensionless quantity", "a frequency"]),
    ("80 %", "m", ["expected a length", "dimensionless"]),
    ("1 dB", "m", ["expected a length", "dimensionless ratio"]),
    ("inf", None, ["not finite"]),
    ("-inf m", None, ["expected 'number [unit]'"]),
    ("nan", None, ["not finite"]),
    ("Infinity", "m", ["not finite"]),
    (math.inf, None, ["not finite"]),
    (math.nan, "m", ["not finite"]),
    ("1e999 m", None, ["not finite"]),
    ("1e400", None, ["not finite"]),
    ("1e300 Gm^3", None, ["not finite"]),
    ("1e299 Gm^3", None, ["not finite"]),
    ("1e300 Gm^3", "m^3", ["not finite"]),
    ("7000 dB", None, ["not finite"]),
    (True, None, ["expected a number"]),
    (False, "m", ["expected a number"]),
    (None, None, ["expected a number"]),
    ([1, 2], None, ["expected a number"]),
    ("", None, ["expected 'number [unit]'"]),
    ("mm", None, ["expected 'number [unit]'"]),
    ("kg*m/s²", None, ["expected 'number [unit]'"]),
    ("1,5 m", None, ["decimal comma"]),
    ("3 min", None, ["unknown unit 'min'", "known:"]),
    ("3 h", None, ["unknown unit 'h'"]),
    ("3 kkg", None, ["unknown unit 'kkg'"]),
    ("3 mkg", None, ["unknown unit 'mkg'"]),
    ("3 K", None, ["unknown unit 'K'"]),
    ("3 M", None, ["bare prefix"]),
    ("1 k%", None, ["'%' takes no prefix"]),
    ("1 kdeg", None, ["'deg' takes no prefix"]),
    ("1 m s", None, ["space between units", "'*'"]),
    ("1 W/m*K", None, ["ambiguous unit 'W/m*K'"]),
    ("1 m/s/s", None, ["more than one '/'"]),
    ("1 m^", None, ["cannot read unit factor 'm^'"]),
    ("1 m^x", None, ["cannot read unit factor"]),
    ("1 m^2.5", None, ["cannot read unit factor"]),
    ("1 N*", None, ["missing unit factor"]),
    ("1 *N", None, ["missing unit factor"]),
    ("1 /s", None, ["missing unit factor"]),
    ("1 dB*m", None, ["'dB' can only be the whole unit"]),
    ("1 m²⁻", None, ["cannot read unit factor 'm²⁻'"]),
    ("3 mm", "furlong", ["unknown unit 'furlong'"]),
]


@pytest.mark.parametrize(("value", "unit", "parts"), BAD)
def test_parse_quantity_bad(value, unit, parts):
    with pytest.raises(UnitError) as info:
        parse_quantity(value, unit)
    message = str(info.value)
    assert "\n" not in message
    for part in parts:
        assert part in message


def test_mass_given_in_mm_names_both_dimensions():
    with pytest.raises(UnitError, match=r"expected a mass \(kg\), got '30 mm' \(a length\)"):
        parse_quantity("30 mm", "kg")


def test_unit_error_is_value_error():
    with pytest.raises(ValueError):
        parse_quantity("3 furlongs")


def test_bare_numbers_are_si_even_for_percent_and_degrees():
    assert parse_quantity(0.8, "%") == 0.8
    assert parse_quantity("80 %", "%") == 0.8
    assert parse_quantity(1.5, "deg") == 1.5  # radians
    assert parse_quantity("90 deg", "deg") == pytest.approx(math.pi / 2)


def test_bare_numbers_match_any_expected_unit():
    for unit in ["kg", "m", "H", "A/V", "N*m^2/A^2", "rad/s", "1", "", "dB"]:
        assert parse_quantity(2.5, unit) == 2.5
        assert parse_quantity("2.5", unit) == 2.5


# ------------------------------------------------------------------------------ parse_unit


@pytest.mark.parametrize(
    ("text", "scale", "dims"),
    [
        ("", 1.0, DIMENSIONLESS),
        ("1", 1.0, DIMENSIONLESS),
        ("kg", 1.0, (1, 0, 0, 0)),
        ("g", 1e-3, (1, 0, 0, 0)),
        ("mm", 1e-3, (0, 1, 0, 0)),
        ("ms", 1e-3, (0, 0, 1, 0)),
        ("m", 1.0, (0, 1, 0, 0)),
        ("mH", 1e-3, (1, 2, -2, -2)),
        ("H", 1.0, (1, 2, -2, -2)),
        ("A/V", 1.0, (-1, -2, 3, 2)),
        ("N*m^2/A^2", 1.0, (1, 3, -2, -2)),
        ("rad/s", 1.0, (0, 0, -1, 0)),
        ("Hz", 1.0, (0, 0, -1, 0)),
        ("cm^2", 1e-4, (0, 2, 0, 0)),
        ("kΩ", 1e3, (1, 2, -3, -2)),
        ("T", 1.0, (1, 0, -2, -1)),
        ("Wb", 1.0, (1, 2, -2, -1)),
        ("%", 0.01, DIMENSIONLESS),
        ("deg", math.pi / 180, DIMENSIONLESS),
        ("1/s", 1.0, (0, 0, -1, 0)),
        ("m^0", 1.0, DIMENSIONLESS),
        ("m ^ 2", 1.0, (0, 2, 0, 0)),
        ("km^-1", 1e-3, (0, -1, 0, 0)),
        ("km^+1", 1e3, (0, 1, 0, 0)),
    ],
)
def test_parse_unit(text, scale, dims):
    unit = parse_unit(text)
    assert isinstance(unit, Unit)
    assert unit.scale == pytest.approx(scale, rel=1e-12)
    assert unit.dims == dims


def test_unit_flags_and_frozen():
    assert parse_unit("rad/s").angular and not parse_unit("rad/s").cyclic
    assert parse_unit("kHz").cyclic and not parse_unit("kHz").angular
    assert parse_unit("deg").angular
    with pytest.raises(AttributeError):
        parse_unit("m").scale = 2.0  # type: ignore[misc]
    assert parse_unit("m") == Unit(1.0, (0, 1, 0, 0))


def test_parse_unit_rejects_non_strings():
    with pytest.raises(UnitError, match="must be a string"):
        parse_unit(3)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("dims", "name"),
    [
        ((1, 0, 0, 0), "mass"),
        ((0, 1, 0, 0), "length"),
        ((0, 0, 1, 0), "time"),
        ((0, 0, 0, 1), "current"),
        ((1, 2, -3, -1), "voltage"),
        ((1, 2, -2, -2), "inductance"),
        ((-1, -2, 4, 2), "capacitance"),
        ((1, 2, -3, -2), "resistance"),
        ((1, 1, -2, 0), "force"),
        ((0, 0, -1, 0), "frequency"),
        ((0, 1, -1, 0), "velocity"),
        ((0, 1, -2, 0), "acceleration"),
        ((0, 0, 0, 0), "dimensionless quantity"),
        ((1, 2, -3, -3), "kg·m²·s⁻³·A⁻³"),
        ((1, 3, -2, -2), "kg·m³·s⁻²·A⁻²"),
        ((0, -1, 0, 1), "m⁻¹·A"),
    ],
)
def test_dimension_name(dims, name):
    assert dimension_name(dims) == name


# --------------------------------------------------------------------------- format_quantity


@pytest.mark.parametrize(
    ("value", "unit", "digits", "text"),
    [
        (0.008, "m", 4, "8 mm"),
        (0.01644, "H", 4, "16.44 mH"),
        (0.2840, "A", 4, "284 mA"),
        (1e-6, "F", 4, "1 µF"),
        (2630, "", 4, "2630"),
        (2630, "1", 4, "2630"),
        (-0.09276, "A", 4, "-92.76 mA"),
        (0, "m", 4, "0 m"),
        (0.0, "kg", 4, "0 kg"),
        (0.0448, "kg", 4, "44.8 g"),
        (2.5, "kg", 4, "2.5 kg"),
        (1500.0, "kg", 4, "1.5 Mg"),
        (3571.4, "Hz", 4, "3.571 kHz"),
        (3571.4, "Hz", 6, "3.5714 kHz"),
        (0.99996, "m", 4, "1 m"),
        (999.96, "V", 4, "1 kV"),
        (123456.0, "Ω", 3, "123 kΩ"),
        (284.0, "A", 2, "280 A"),
        (1000.0, "rad/s", 4, "1000 rad/s"),
        (6.0, "A/V", 4, "6 A/V"),
        (1.77e-5, "N*m^2/A^2", 4, "1.77e-05 N*m^2/A^2"),
        (0.8, "%", 4, "80 %"),
        (math.pi, "deg", 4, "180 deg"),
        (10.0, "dB", 4, "20 dB"),
        (0.008, "mm", 4, "8 mm"),
        (1e-15, "m", 4, "1e-15 m"),
        (1e300, "m", 4, "1e+300 m"),
        (1234567.0, "", 4, "1.235e+06"),
        (1e-7, "", 4, "1e-07"),
        (0.00012345, "", 3, "0.000123"),
        (1.0 / 3.0, "s", 4, "333.3 ms"),
        (math.inf, "m", 4, "inf m"),
    ],
)
def test_format_quantity(value, unit, digits, text):
    assert format_quantity(value, unit, digits) == text


def test_format_quantity_db_rejects_non_positive():
    with pytest.raises(UnitError, match="dB"):
        format_quantity(0.0, "dB")


def test_module_imports_only_stdlib():
    code = (
        "import sys, maglev_design.spec.units, maglev_design.spec.expr;"
        "bad = {'numpy', 'sympy'} & set(sys.modules); assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


# ------------------------------------------------------------------------ property tests

PREFIX_FACTORS = {
    "": Fraction(1), "p": Fraction(1, 10**12), "n": Fraction(1, 10**9), "u": Fraction(1, 10**6),
    "µ": Fraction(1, 10**6), "μ": Fraction(1, 10**6), "m": Fraction(1, 1000),
    "c": Fraction(1, 100), "k": Fraction(1000), "M": Fraction(10**6), "G": Fraction(10**9),
}  # fmt: skip
UNIT_FACTORS = {
    "g": Fraction(1, 1000), "m": Fraction(1), "s": Fraction(1), "A": Fraction(1),
    "N": Fraction(1), "J": Fraction(1), "W": Fraction(1), "V": Fraction(1), "Ω": Fraction(1),
    "ohm": Fraction(1), "S": Fraction(1), "F": Fraction(1), "H": Fraction(1), "T": Fraction(1),
    "Wb": Fraction(1), "C": Fraction(1), "Hz": Fraction(1), "rad": Fraction(1),
}  # fmt: skip
POWERS = {1: ["", "^1"], 2: ["^2", "**2", "²"], 3: ["^3", "³"], -1: ["^-1", "⁻¹"], -2: ["⁻²"]}

finite = st.one_of(
    st.just(0.0),
    st.floats(min_value=1e-250, max_value=1e250),
    st.floats(min_value=-1e250, max_value=-1e-250),
)


@settings(max_examples=200, deadline=None)
@given(
    x=finite,
    prefix=st.sampled_from(sorted(PREFIX_FACTORS)),
    unit=st.sampled_from(sorted(UNIT_FACTORS)),
    power=st.sampled_from(sorted(POWERS)),
    data=st.data(),
)
def test_property_prefix_factor(x, prefix, unit, power, data):
    spelling = data.draw(st.sampled_from(POWERS[power]))
    factor = (PREFIX_FACTORS[prefix] * UNIT_FACTORS[unit]) ** power
    result = parse_quantity(f"{x} {prefix}{unit}{spelling}")
    assert result == pytest.approx(x * float(factor), rel=1e-12, abs=1e-300)


FORMAT_UNITS = ["m", "H", "A", "F", "V", "Hz", "kg", "g", "s", "N", "Ω", "T", "rad", "rad/s",
                "A/V", "N*m^2/A^2", "V/m", "%", "deg", "", "1", "mm", "mH"]  # fmt: skip


@settings(max_examples=200, deadline=None)
@given(
    x=st.floats(min_value=-1e200, max_value=1e200).filter(lambda v: v == 0 or abs(v) > 1e-200),
    unit=st.sampled_from(FORMAT_UNITS),
    digits=st.integers(min_value=1, max_value=10),
)
def test_property_format_round_trip(x, unit, digits):
    text = format_quantity(x, unit, digits)
    back = parse_quantity(text, unit)
    assert back == pytest.approx(x, rel=10 ** (1 - digits), abs=1e-300)


@settings(max_examples=200, deadline=None)
@given(x=st.floats(min_value=-300, max_value=300), digits=st.integers(min_value=3, max_value=8))
def test_property_db_round_trip(x, digits):
    ratio = 10 ** (x / 20)
    back = parse_quantity(format_quantity(ratio, "dB", digits), "")
    # the dB value is rounded to `digits` significant digits: an absolute error in dB
    assert 20 * math.log10(back) == pytest.approx(x, abs=max(abs(x), 1) * 10 ** (1 - digits))


QUANTITY_ALPHABET = st.sampled_from(list("0123456789.eE+-* /^²³⁻¹·%°µΩ kmgsAVHNFTWbCzradeg \t()"))
VALID_QUANTITIES = [v for v, _, _ in GOOD if isinstance(v, str)]


@st.composite
def mutated_quantity(draw):
    text = draw(st.sampled_from(VALID_QUANTITIES))
    for _ in range(draw(st.integers(1, 3))):
        i = draw(st.integers(0, len(text)))
        if draw(st.booleans()) or not text:
            text = text[:i] + draw(QUANTITY_ALPHABET) + text[i:]
        else:
            text = text[:i] + text[i + 1 :]
    return text


@settings(max_examples=300, deadline=None)
@given(
    value=st.one_of(
        st.text(max_size=30), st.text(QUANTITY_ALPHABET, max_size=20), mutated_quantity()
    ),
    unit=st.one_of(st.none(), st.sampled_from(["kg", "m", "rad/s", "Hz", "", "dB", "N*m^2/A^2"])),
)
def test_property_random_text_only_unit_error(value, unit):
    try:
        result = parse_quantity(value, unit)
    except UnitError as exc:
        assert "\n" not in str(exc)
    else:
        assert isinstance(result, float) and math.isfinite(result)


@settings(max_examples=200, deadline=None)
@given(st.one_of(st.text(max_size=20), st.text(QUANTITY_ALPHABET, max_size=12)))
def test_property_random_unit_text_only_unit_error(text):
    try:
        unit = parse_unit(text)
    except UnitError:
        return
    assert len(unit.dims) == 4
