"""The ``measurements`` section of a spec: lab tables and the fits to run on them.

Only the description lives here (tables in SI, which model to fit to which columns, which spec
parameters a fit yields); the fitting itself is in :mod:`maglev_design.identify`.  Every problem is
reported through the :class:`~maglev_design.spec.validate.Checker` with its line and key, so a bad
table (columns of different length, a cell in the wrong unit, an unknown column or model) is one
:class:`~maglev_design.errors.SpecError` together with every other problem of the file.

Only the standard library is imported (the CLI must start fast).

Format (see ``docs/identification.md``)::

    measurements:
      tables:
        inductance:                      # UNMdP table 2.1
          source: UNMdP 2022, table 2.1
          columns:
            Yg: {unit: mm, values: [0, 1, 2, 3, 4, 5, 6.5, 8.23, .inf]}
            L:  {unit: mH, values: [76.45, 33.42, 22.64, 18.8, 16.44, 14.9, 14.4, 12.4, 8.89]}
      fits:
        inductance_line:
          table: inductance
          model: inductance_linear
          x: Yg
          y: L
          range: [2 mm, 5 mm]
          yields: {a: La, b: Lb}         # model parameter -> spec parameter
          use: false                     # true | least_squares | thesis: replace the typed values

Bare numbers in a column are in the column's unit (``4`` in an ``mm`` column is 4 mm); text cells
(``"4 mm"``) are converted and must have the column's dimension; ``.inf``/``inf``/``∞`` is an
infinite value (the "no I piece" row of table 2.1).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from maglev_design.errors import UnitError
from maglev_design.spec.expr import Expression
from maglev_design.spec.units import DIMENSIONLESS, Dims, dimension_name, parse_quantity, parse_unit

if TYPE_CHECKING:
    from maglev_design.spec.schema import Parameter
    from maglev_design.spec.validate import Checker

LENGTH: Dims = (0, 1, 0, 0)
TIME: Dims = (0, 0, 1, 0)
CURRENT: Dims = (0, 0, 0, 1)
INDUCTANCE: Dims = (1, 2, -2, -2)
VOLTAGE: Dims = (1, 2, -3, -1)
FORCE: Dims = (1, 1, -2, 0)
CURRENT_RATE: Dims = (0, 0, -1, 1)


def _mul(a: Dims, b: Dims, n: int = 1) -> Dims:
    return tuple(x + n * y for x, y in zip(a, b, strict=True))  # type: ignore[return-value]


@dataclass(frozen=True)
class Model:
    """A fit model: which columns it reads (``x``/``y`` or a list), its options and parameters.

    ``x_dims``/``y_dims`` are the required dimensions of the columns (None: any);
    ``parameters(x_dims, y_dims, options)`` gives ``name -> dims`` of the fitted parameters;
    ``methods`` are the methods it is fitted with (``thesis`` when the thesis has its own).
    """

    help: str
    options: tuple[str, ...] = ()
    x_dims: Dims | None = None
    y_dims: Dims | None = None
    methods: tuple[str, ...] = ("least_squares",)
    columns: bool = False  # reads a list of columns (``columns: [...]``) instead of x and y
    table: bool = True


def _line_params(x: Dims, y: Dims, names=("a", "b")) -> dict[str, Dims]:
    return {names[0]: _mul(y, x, -1), names[1]: y}


MODELS: dict[str, Model] = {
    "linear": Model(
        "y = a*x + b, least squares (optionally over a range of x; inverse x = y/a - b/a)",
        ("range", "inverse"),
    ),
    "polynomial": Model("y = c0 + c1*x + ... + cN*x^N, least squares", ("range", "degree")),
    "actuator_line": Model(
        "static actuator i = ki*u + ci (ESPE i(u))", ("range",), DIMENSIONLESS, CURRENT
    ),
    "inductance_linear": Model(
        "L(Yg) = a*Yg + b over a gap range (UNMdP eq. 2.20)", ("range",), LENGTH, INDUCTANCE
    ),
    "inductance_reciprocal": Model(
        "L(Yg) = L_inf + k/Yg (leakage plus the ideal gap law)", ("range",), LENGTH, INDUCTANCE
    ),
    "slope_law": Model(
        "|di/dt| = V/L(Yg) with L(Yg) = a*Yg + b (or L_inf + k/Yg): fits the inductance "
        "from current slopes (UNMdP eq. 4.2)",
        ("range", "voltage", "inductance"),
        LENGTH,
        CURRENT_RATE,
    ),
    "force_law": Model(
        "F = x3^2*(P1/P2)*exp(-x1/P2) with a known force (ESPE Ec. 1.4); x: position x1, "
        "y: current x3",
        ("range", "force"),
        LENGTH,
        CURRENT,
        ("thesis", "least_squares"),
    ),
    "time_constant": Model(
        "fi(x1) = (P1/P2)*exp(-x1/P2) (ESPE Ec. 1.5)",
        ("range",),
        LENGTH,
        TIME,
        ("thesis", "least_squares"),
    ),
    "mean": Model(
        "average of each column (ESPE tables 1.4, 1.8): the least-squares constant",
        (),
        methods=("thesis", "least_squares"),
        columns=True,
    ),
    "mean_of": Model(
        "average of parameters of other fits (ESPE: ki = mean of tables 1.4 and 1.8)",
        ("of",),
        methods=("thesis",),
        table=False,
    ),
}
FIT_KEYS = {
    "table": "name of the table",
    "model": f"one of: {', '.join(MODELS)}",
    "x": "column of x",
    "y": "column of y",
    "columns": "list of columns (model mean)",
    "range": "[min, max] of x, in the x unit",
    "inverse": "true: also the inverse line x = y/a - b/a",
    "degree": "polynomial degree",
    "force": "force of force_law: an expression over parameters (e.g. m*g) or a column",
    "voltage": "coil voltage of slope_law: an expression over parameters (e.g. 24 V)",
    "inductance": "slope_law inductance model: linear (default) or reciprocal",
    "of": "mean_of: list of 'fit.parameter'",
    "yields": "model parameter -> spec parameter",
    "use": "false | true (least squares) | least_squares | thesis: replace the typed parameters",
    "expect": "parameter -> the value the thesis prints (compared to its printed digits)",
    "description": "free text",
    "source": "citation",
}
USE = {False: "", True: "least_squares", "least_squares": "least_squares", "thesis": "thesis"}


@dataclass(frozen=True)
class Column:
    """One measured column, in SI (``unit`` is the unit it was written in)."""

    name: str
    unit: str
    values: tuple[float, ...]
    dims: Dims = DIMENSIONLESS
    description: str = ""


@dataclass(frozen=True)
class Table:
    """A lab table: named columns of equal length."""

    name: str
    columns: tuple[Column, ...]
    description: str = ""
    source: str = ""
    invalid: tuple[str, ...] = field(
        default=(), compare=False, repr=False
    )  # columns with bad cells (reported)

    def column(self, name: str) -> Column:
        for c in self.columns:
            if c.name == name:
                return c
        raise KeyError(name)

    @property
    def rows(self) -> int:
        return len(self.columns[0].values) if self.columns else 0


@dataclass(frozen=True)
class FitSpec:
    """One entry of ``measurements.fits`` (checked, in SI)."""

    name: str
    model: str
    table: str = ""
    x: str = ""
    y: str = ""
    columns: tuple[str, ...] = ()
    range: tuple[float, float] | None = None
    degree: int = 1
    inverse: bool = False
    force: Expression | None = None
    force_column: str = ""
    voltage: Expression | None = None
    inductance: str = "linear"
    of: tuple[tuple[str, str], ...] = ()
    yields: Mapping[str, str] = field(default_factory=dict)
    expect: tuple[
        tuple[str, float, float], ...
    ] = ()  # (parameter, printed value, rounding tolerance)
    use: str = ""  # "" | least_squares | thesis
    parameter_dims: Mapping[str, Dims] = field(default_factory=dict)
    description: str = ""
    source: str = ""
    line: int | None = None


@dataclass(frozen=True)
class Measurements:
    """The ``measurements`` section: tables and fits."""

    tables: tuple[Table, ...] = ()
    fits: tuple[FitSpec, ...] = ()

    def table(self, name: str) -> Table:
        for t in self.tables:
            if t.name == name:
                return t
        raise KeyError(name)

    @property
    def used(self) -> tuple[FitSpec, ...]:
        """Fits whose results replace typed parameter values."""
        return tuple(f for f in self.fits if f.use)


def model_parameters(
    model: str,
    x: Dims | None,
    y: Dims | None,
    degree: int = 1,
    columns: Mapping[str, Dims] | None = None,
    inductance: str = "linear",
    inverse: bool = False,
) -> dict[str, Dims]:
    """Names and dimensions of the parameters a model yields.

    Examples
    --------
    >>> model_parameters("force_law", LENGTH, CURRENT)
    {'P1': (1, 2, -2, -2), 'P2': (0, 1, 0, 0)}
    >>> list(model_parameters("polynomial", LENGTH, VOLTAGE, degree=2))
    ['c0', 'c1', 'c2']
    """
    x = x or DIMENSIONLESS
    y = y or DIMENSIONLESS
    if model == "linear":
        return {**_line_params(x, y), **({"a_inv": _mul(x, y, -1), "b_inv": x} if inverse else {})}
    if model == "polynomial":
        return {f"c{k}": _mul(y, x, -k) for k in range(degree + 1)}
    if model == "actuator_line":
        return _line_params(x, y, ("ki", "ci"))
    if model == "inductance_linear" or (model == "slope_law" and inductance == "linear"):
        return _line_params(LENGTH, INDUCTANCE)
    if model in ("inductance_reciprocal", "slope_law"):
        return {"L_inf": INDUCTANCE, "k": _mul(INDUCTANCE, LENGTH)}
    if model == "force_law":
        return {"P1": INDUCTANCE, "P2": LENGTH}
    if model == "time_constant":
        return {"P1": _mul(TIME, LENGTH), "P2": LENGTH}
    if model == "mean":
        return dict(columns or {})
    if model == "mean_of":
        return {"value": x}
    raise KeyError(model)


# --------------------------------------------------------------------------------------------
_INF = re.compile(r"^\s*([+-]?)\s*(?:\.?inf|infinity|∞)\s*(\S.*)?$", re.I)


def _cell(ck: Checker, path, value, unit: str) -> float | None:
    """A table cell in SI: bare numbers are in the column unit; text is 'number unit'."""
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        ck.add(path, f"expected a number or a 'value unit' string, got {type(value).__name__}")
        return None
    scale = parse_unit(unit).scale if unit else 1.0
    if isinstance(value, (int, float)):
        if math.isinf(value):
            return float(value)
        if math.isnan(value):
            ck.add(path, "value is not a number (nan)")
            return None
        return float(value) * scale
    m = _INF.match(value)
    if m:
        if m.group(2):
            try:
                if parse_unit(m.group(2)).dims != parse_unit(unit or "1").dims:
                    ck.add(path, f"expected the unit of the column ({unit or '1'}), got {value!r}")
                    return None
            except UnitError as exc:
                ck.add(path, str(exc))
                return None
        return -math.inf if m.group(1) == "-" else math.inf
    try:
        if re.fullmatch(r"\s*[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?\s*", value):
            return float(value) * scale
        return parse_quantity(value, unit or "1")
    except (UnitError, ValueError) as exc:
        ck.add(path, str(exc))
        return None


def _tables(ck: Checker, raw) -> tuple[Table, ...]:
    out = []
    for name, value in ck.mapping(("measurements", "tables"), raw or {}).items():
        path = ("measurements", "tables", name)
        if not ck.name(path, name, symbol=False):
            continue
        t = ck.mapping(
            path, value, {"columns": "", "description": "", "source": ""}, required=("columns",)
        )
        columns: list[Column] = []
        invalid: list[str] = []
        lengths: dict[str, int] = {}
        for cname, cvalue in ck.mapping((*path, "columns"), t.get("columns", {})).items():
            cpath = (*path, "columns", cname)
            if not ck.name(cpath, cname, symbol=False):
                continue
            invalid.append(cname)
            if isinstance(cvalue, list):
                cvalue = {"values": cvalue}
            c = ck.mapping(
                cpath, cvalue, {"unit": "", "values": "", "description": ""}, required=("values",)
            )
            unit = ck.unit((*cpath, "unit"), c.get("unit"))
            raw_values = c.get("values")
            if not isinstance(raw_values, list) or not raw_values:
                if "values" in c:
                    ck.add((*cpath, "values"), "expected a non-empty list of values")
                continue
            cells = [
                _cell(ck, (*cpath, "values", str(i)), v, unit) for i, v in enumerate(raw_values)
            ]
            lengths[cname] = len(cells)
            if any(v is None for v in cells):
                continue
            dims = parse_unit(unit).dims if unit else DIMENSIONLESS
            columns.append(
                Column(
                    cname,
                    unit,
                    tuple(cells),
                    dims,
                    ck.text((*cpath, "description"), c.get("description")),
                )
            )
            invalid.pop()
        if lengths and len(set(lengths.values())) > 1:
            first, n = next(iter(lengths.items()))
            for cname, m in lengths.items():
                if m != n:
                    ck.add(
                        (*path, "columns", cname, "values"),
                        f"{m} values, but column '{first}' has {n}: every column of a table needs one value per row",
                    )
        if not lengths and "columns" in t:
            ck.add((*path, "columns"), "a table needs at least one column")
        out.append(
            Table(
                name,
                tuple(columns),
                ck.text((*path, "description"), t.get("description")),
                ck.text((*path, "source"), t.get("source")),
                tuple(invalid),
            )
        )
    return tuple(out)


def check_measurements(
    ck: Checker, raw, parameters: Mapping[str, Parameter], constants: set[str]
) -> Measurements:
    """Validate the ``measurements`` section (every problem reported, nothing fitted)."""
    m = ck.mapping(
        ("measurements",),
        raw,
        {
            "tables": "name -> {columns: {name: {unit, values}}}",
            "fits": "name -> {table, model, x, y, yields, use, ...}",
        },
    )
    tables = _tables(ck, m.get("tables", {}))
    by_name = {t.name: t for t in tables}
    fits: list[FitSpec] = []
    dims_of: dict[str, dict[str, Dims]] = {}
    for name, value in ck.mapping(("measurements", "fits"), m.get("fits", {}) or {}).items():
        fit = _fit(ck, name, value, by_name, parameters, constants, dims_of)
        if fit is not None:
            fits.append(fit)
            dims_of[name] = dict(fit.parameter_dims)
    claimed: dict[str, str] = {}
    for fit in fits:
        if not fit.use:
            continue
        for target in fit.yields.values():
            if target in claimed:
                ck.add(
                    ("measurements", "fits", fit.name, "use"),
                    f"parameter '{target}' is already taken from fit '{claimed[target]}'",
                )
            claimed[target] = fit.name
    return Measurements(tables, tuple(fits))


def _column(ck: Checker, path, table: Table | None, name, want: Dims | None, what: str) -> str:
    if not isinstance(name, str):
        ck.add(path, f"expected a column name, got {name!r}")
        return ""
    if table is None:
        return name
    try:
        col = table.column(name)
    except KeyError:
        if name in table.invalid:
            return ""  # its bad cells are reported already
        ck.add(
            path,
            f"no column '{name}' in table '{table.name}' (columns: {', '.join(c.name for c in table.columns)})",
        )
        return ""
    if want is not None and col.dims != want:
        ck.add(
            path,
            f"column '{name}' is {dimension_name(col.dims)} ({col.unit or '1'}); {what} "
            f"needs {dimension_name(want)}",
        )
        return ""
    return name


def _fit(
    ck: Checker,
    name: str,
    value,
    tables: Mapping[str, Table],
    parameters: Mapping[str, Parameter],
    constants: set[str],
    dims_of: Mapping[str, Mapping[str, Dims]],
) -> FitSpec | None:
    path = ("measurements", "fits", name)
    if not ck.name(path, name, symbol=False):
        return None
    f = ck.mapping(path, value, FIT_KEYS, required=("model",))
    if not f:
        return None
    model_name = f.get("model")
    if not isinstance(model_name, str) or model_name not in MODELS:
        if "model" in f:
            ck.add((*path, "model"), f"unknown model {model_name!r}; known: {', '.join(MODELS)}")
        return None
    model = MODELS[model_name]
    allowed = {"model", "yields", "use", "expect", "description", "source", *model.options}
    allowed |= (
        {"table", "columns"} if model.columns else ({"table", "x", "y"} if model.table else set())
    )
    bad = [k for k in f if k not in allowed]
    for k in bad:
        ck.add(
            (*path, k),
            f"not an option of model '{model_name}'; expected one of: {', '.join(sorted(allowed))}",
        )
    if bad:
        return None
    table = None
    if model.table:
        if "table" not in f:
            ck.add(path, "missing required key 'table'")
            return None
        table = tables.get(f["table"]) if isinstance(f["table"], str) else None
        if table is None:
            ck.add(
                (*path, "table"),
                f"no table {f['table']!r} in measurements.tables "
                f"(tables: {', '.join(tables) or 'none'})",
            )
            return None
    kw: dict = {}
    x_dims = y_dims = None
    col_dims: dict[str, Dims] = {}
    if model.columns:
        cols = f.get("columns")
        if not isinstance(cols, list) or not cols:
            ck.add((*path, "columns"), "expected a non-empty list of column names")
            return None
        names = [
            _column(ck, (*path, "columns", str(i)), table, c, None, "") for i, c in enumerate(cols)
        ]
        if not all(names):
            return None
        kw["columns"] = tuple(names)
        col_dims = {c: table.column(c).dims for c in names}
    elif model.table:
        for role, want in (("x", model.x_dims), ("y", model.y_dims)):
            if role not in f:
                ck.add(path, f"missing required key '{role}' (a column of table '{table.name}')")
                return None
            kw[role] = _column(
                ck, (*path, role), table, f[role], want, f"model '{model_name}' {role}"
            )
            if not kw[role]:
                return None
        x_dims, y_dims = table.column(kw["x"]).dims, table.column(kw["y"]).dims
    if "range" in f:
        r = f["range"]
        unit = table.column(kw["x"]).unit if table is not None and kw.get("x") else ""
        if not isinstance(r, list) or len(r) != 2:
            ck.add((*path, "range"), "expected [min, max] (in the unit of the x column)")
            return None
        lo, hi = (_cell(ck, (*path, "range", str(i)), v, unit) for i, v in enumerate(r))
        if lo is None or hi is None:
            return None
        if not lo < hi:
            ck.add((*path, "range"), "min must be below max")
            return None
        kw["range"] = (lo, hi)
    if "degree" in f:
        d = f["degree"]
        if not isinstance(d, int) or isinstance(d, bool) or not 0 <= d <= 10:
            ck.add((*path, "degree"), "expected a whole number from 0 to 10")
            return None
        kw["degree"] = d
    if "inverse" in f:
        if not isinstance(f["inverse"], bool):
            ck.add((*path, "inverse"), "expected true or false")
            return None
        kw["inverse"] = f["inverse"]
    if model_name == "force_law":
        force = f.get("force")
        if force is None:
            ck.add(path, "missing required key 'force' (an expression such as m*g, or a column)")
            return None
        if (
            isinstance(force, str)
            and table is not None
            and force in {c.name for c in table.columns}
        ):
            kw["force_column"] = _column(ck, (*path, "force"), table, force, FORCE, "the force")
            if not kw["force_column"]:
                return None
        else:
            kw["force"] = _constant(ck, (*path, "force"), force, constants, FORCE)
            if kw["force"] is None:
                return None
    if model_name == "slope_law":
        if "voltage" not in f:
            ck.add(path, "missing required key 'voltage' (an expression such as 24 or Vcc)")
            return None
        kw["voltage"] = _constant(ck, (*path, "voltage"), f["voltage"], constants, VOLTAGE)
        if kw["voltage"] is None:
            return None
        ind = f.get("inductance", "linear")
        if ind not in ("linear", "reciprocal"):
            ck.add((*path, "inductance"), "expected linear or reciprocal")
            return None
        kw["inductance"] = ind
    if model_name == "mean_of":
        of = f.get("of")
        if not isinstance(of, list) or len(of) < 2:
            ck.add((*path, "of"), "expected a list of at least two 'fit.parameter' names")
            return None
        refs = []
        for i, item in enumerate(of):
            fit_name, _, pname = str(item).partition(".")
            if fit_name not in dims_of or pname not in dims_of[fit_name]:
                known = ", ".join(f"{k}.{p}" for k, v in dims_of.items() for p in v) or "none"
                ck.add(
                    (*path, "of", str(i)),
                    f"{item!r} is not a parameter of an earlier fit (known: {known})",
                )
                return None
            refs.append((fit_name, pname))
        dims = {dims_of[a][b] for a, b in refs}
        if len(dims) > 1:
            ck.add((*path, "of"), "the parameters averaged have different dimensions")
            return None
        kw["of"] = tuple(refs)
        x_dims = dims.pop()
    params = model_parameters(
        model_name,
        x_dims,
        y_dims,
        kw.get("degree", 1),
        col_dims,
        kw.get("inductance", "linear"),
        kw.get("inverse", False),
    )
    expect = []
    for pname, value in ck.mapping((*path, "expect"), f.get("expect", {}) or {}).items():
        epath = (*path, "expect", pname)
        if pname not in params:
            ck.add(
                epath,
                f"model '{model_name}' has no parameter '{pname}' (parameters: {', '.join(params)})",
            )
            continue
        v = _expected(ck, epath, value, params[pname])
        if v is not None:
            expect.append((pname, *v))
    yields: dict[str, str] = {}
    for pname, target in ck.mapping((*path, "yields"), f.get("yields", {}) or {}).items():
        ypath = (*path, "yields", pname)
        if pname not in params:
            ck.add(
                ypath,
                f"model '{model_name}' has no parameter '{pname}' (parameters: {', '.join(params)})",
            )
            continue
        if not isinstance(target, str) or target not in parameters:
            ck.add(ypath, f"{target!r} is not a parameter of the spec")
            continue
        unit = parameters[target].unit
        if unit and parse_unit(unit).dims != params[pname]:
            ck.add(
                ypath,
                f"unit mismatch: '{pname}' of this fit is {dimension_name(params[pname])}, parameter "
                f"'{target}' is {dimension_name(parse_unit(unit).dims)} ({unit})",
            )
            continue
        yields[pname] = target
    use_raw = f.get("use", False)
    if not isinstance(use_raw, (bool, str)) or use_raw not in USE:
        ck.add((*path, "use"), "expected false, true (least squares), least_squares or thesis")
        return None
    use = USE[use_raw]
    if use and use not in model.methods:
        ck.add(
            (*path, "use"), f"model '{model_name}' is fitted by {' and '.join(model.methods)} only"
        )
        return None
    if use and not yields:
        ck.add((*path, "use"), "'use' needs 'yields' (which spec parameters the fit replaces)")
        return None
    return FitSpec(
        name,
        model_name,
        table=table.name if table else "",
        **kw,
        yields=yields,
        use=use,
        expect=tuple(expect),
        parameter_dims=params,
        description=ck.text((*path, "description"), f.get("description")),
        source=ck.text((*path, "source"), f.get("source")),
        line=ck.doc.line(path),
    )


def _constant(ck: Checker, path, value, constants: set[str], want: Dims) -> Expression | None:
    """A number (SI), a quantity like ``'24 V'`` or an expression over parameters (``m*g``)."""
    if isinstance(value, str) and _QUANTITY.match(value):
        try:
            si = parse_quantity(value, _unit_of(want))
        except UnitError as exc:
            ck.add(path, str(exc))
            return None
        return ck.expression(path, repr(si), constants)
    return ck.expression(path, value, constants)


_QUANTITY = re.compile(r"^\s*[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?\s*[A-Za-zµμ]+\s*$")


def _expected(ck: Checker, path, value, dims: Dims) -> tuple[float, float] | None:
    """A printed thesis value in SI and half a unit of its last printed digit (in SI)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        ck.add(path, "expected a number or a 'value unit' string")
        return None
    text = repr(value) if isinstance(value, float) else str(value)
    m = re.match(r"\s*[+-]?(\d*)(?:\.(\d*))?(?:[eE]([+-]?\d+))?", text)
    decimals = len(m.group(2) or "") - int(m.group(3) or 0) if m else 0
    number = float(m.group(0)) if m and m.group(0).strip() else 0.0
    if isinstance(value, str):
        try:
            unit_text = text[m.end() :].strip() if m else ""
            if unit_text and parse_unit(unit_text).dims != dims:
                ck.add(path, f"unit mismatch: expected {dimension_name(dims)}, got {value!r}")
                return None
            si = parse_quantity(value)
        except UnitError as exc:
            ck.add(path, str(exc))
            return None
    else:
        si = float(value)
    scale = si / number if number else 1.0
    return si, abs(0.5 * 10.0**-decimals * scale) * (1 + 1e-6)


def _unit_of(dims: Dims) -> str:
    return {FORCE: "N", VOLTAGE: "V"}.get(dims, "")
