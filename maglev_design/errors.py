"""One error hierarchy for the whole toolkit.

Every error the toolkit raises on purpose derives from :class:`MaglevError`; each subclass also
derives from the builtin that describes it best, so ``except ValueError`` keeps working for callers
who do not know this package.  Messages carry structured fields so the CLI can render them in one
line (``file:line: key: message``) and tests can assert on the fields instead of the text.
"""

from __future__ import annotations

from dataclasses import dataclass


class MaglevError(Exception):
    """Base class of every error raised on purpose by maglev-design."""

    #: exit status the CLI uses for this kind of error (see ``cli/console.py``)
    exit_code: int = 1


@dataclass(frozen=True)
class Problem:
    """One problem found in a spec: where it is and what is wrong.

    Examples
    --------
    >>> str(Problem("specs/a.yaml", 12, "parameters.m", "expected a mass, got 'mm'"))
    "specs/a.yaml:12: parameters.m: expected a mass, got 'mm'"
    """

    file: str
    line: int | None
    key: str
    message: str

    def __str__(self) -> str:
        where = self.file if self.line is None else f"{self.file}:{self.line}"
        key = f" {self.key}:" if self.key else ""
        return f"{where}:{key} {self.message}"


class SpecError(ValueError, MaglevError):
    """A spec (or an override of it) is invalid.  Carries every problem found in one run."""

    exit_code = 2

    def __init__(self, problems: list[Problem] | tuple[Problem, ...]):
        self.problems = tuple(problems)
        super().__init__("; ".join(str(p) for p in self.problems))

    @classmethod
    def single(cls, file: str, line: int | None, key: str, message: str) -> SpecError:
        return cls([Problem(file, line, key, message)])


class ExpressionError(ValueError, MaglevError):
    """A math string in a spec is not an allowed expression (no location; the loader adds it)."""

    exit_code = 2


class UnitError(ValueError, MaglevError):
    """A quantity string cannot be parsed or has the wrong dimension (the loader adds the location)."""

    exit_code = 2


class UsageError(ValueError, MaglevError):
    """A command-line option is invalid (unknown ``--set`` name, malformed value, ...)."""

    exit_code = 2


class ModelError(ValueError, MaglevError):
    """The model described by a valid spec cannot be built (no equilibrium, degenerate Jacobian)."""

    exit_code = 2

    def __init__(self, message: str, *, key: str = "", file: str = "", line: int | None = None):
        self.key, self.file, self.line = key, file, line
        super().__init__(message)


class DesignError(ArithmeticError, MaglevError):
    """A design request is understood but cannot be met (e.g. no P gain stabilises the plant).

    ``reason`` is the explanation for a human; ``design`` the name of the design in the spec.
    """

    exit_code = 1

    def __init__(self, reason: str, *, design: str = "", details: dict | None = None):
        self.reason, self.design, self.details = reason, design, dict(details or {})
        super().__init__(reason)
