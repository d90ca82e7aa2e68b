"""Safe YAML reading that remembers where every key is.

``read_yaml`` returns the plain data (``yaml.SafeLoader``: no Python tags, ever) and a map from
key paths (``("parameters", "m")``) to 1-based line numbers, so every later error can name the
file, the line and the key.
"""

from __future__ import annotations

from dataclasses import dataclass

import yaml

from maglev_design.errors import Problem, SpecError

Path = tuple[str, ...]


@dataclass(frozen=True)
class YamlDocument:
    """The data of a YAML file and the line of each key path (see :func:`read_yaml`)."""

    data: object
    lines: dict[Path, int]
    file: str
    #: problems of the text that do not stop the reading (duplicate keys, merge keys); validation
    #: reports them together with its own, so one run lists every problem of the file
    problems: tuple[Problem, ...] = ()

    def line(self, path: Path) -> int | None:
        """Line of ``path``, or of its nearest ancestor that has one."""
        path = tuple(path)
        while path:
            if path in self.lines:
                return self.lines[path]
            path = path[:-1]
        return self.lines.get((), None)

    def problem(self, path: Path, message: str) -> Problem:
        return Problem(self.file, self.line(path), ".".join(str(p) for p in path), message)


#: limits applied while the YAML is composed, before any node tree is complete (docs/spec.md)
_MAX_NODES = 50_000
MAX_DEPTH = 64


class _LimitedLoader(yaml.SafeLoader):
    """``SafeLoader`` that counts nodes and nesting while it composes, so a huge or deeply nested
    document is refused after ``_MAX_NODES`` nodes instead of after it was read whole."""

    def __init__(self, stream, file: str):
        super().__init__(stream)
        self.file = file
        self._nodes = 0
        self._depth = 0

    def compose_node(self, parent, index):
        self._nodes += 1
        line = self.peek_event().start_mark.line + 1
        if self._nodes > _MAX_NODES:
            raise SpecError.single(
                self.file, line, "", f"document too large (more than {_MAX_NODES} nodes)"
            )
        if self._depth >= MAX_DEPTH:
            raise SpecError.single(
                self.file, line, "", f"YAML nesting is too deep (more than {MAX_DEPTH} levels)"
            )
        self._depth += 1
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


def _construct_int(loader: _LimitedLoader, node):
    """YAML integers, with one located error for those Python will not convert (over 4300 digits)."""
    try:
        return yaml.SafeLoader.construct_yaml_int(loader, node)
    except ValueError:
        digits = sum(c.isdigit() for c in str(node.value))
        raise SpecError.single(
            loader.file,
            node.start_mark.line + 1,
            "",
            f"integer with {digits} digits is too large for a number",
        ) from None


_LimitedLoader.add_constructor("tag:yaml.org,2002:int", _construct_int)


def read_yaml(text: str, file: str) -> YamlDocument:
    """Parse one YAML document safely and record the line of every mapping key.

    Examples
    --------
    >>> doc = read_yaml("a: 1\\nb:\\n  c: 2\\n", "x.yaml")
    >>> doc.data, doc.lines[("b", "c")]
    ({'a': 1, 'b': {'c': 2}}, 3)
    """
    fast = _read_with_libyaml(text, file)
    if fast is not None:
        return fast
    try:
        loader = _LimitedLoader(text, file)
    except (
        yaml.reader.ReaderError
    ) as exc:  # raised by the constructor: NUL and other control characters
        line = text[: exc.position].count("\n") + 1
        char = f"#x{exc.character:04x}" if isinstance(exc.character, int) else repr(exc.character)
        raise SpecError.single(
            file, line, "", f"not valid YAML: character {char} is not allowed"
        ) from None
    try:
        node = loader.get_single_node()
        if node is None:
            raise SpecError.single(file, 1, "", "the file is empty; expected a YAML mapping")
        problems: list[Problem] = []
        lines: dict[Path, int] = {(): node.start_mark.line + 1}
        count = [0]
        _walk(node, (), lines, problems, file, count)
        if count[0] > _MAX_NODES:
            raise SpecError(problems)
        data = loader.construct_document(node)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = None if mark is None else mark.line + 1
        what = (exc.problem or exc.context or "invalid YAML").strip()
        if "python/" in str(exc) or "could not determine a constructor" in str(exc):
            what = f"tag not allowed (a spec is data, not code): {what}"
        elif (
            exc.context
            and exc.context_mark is not None
            and mark is not exc.context_mark
            and exc.context_mark.line != mark.line
        ):  # e.g. an unclosed '{' found lines later
            what += f" ({exc.context.strip()} at line {exc.context_mark.line + 1})"
        raise SpecError.single(file, line, "", f"not valid YAML: {what}") from None
    except yaml.YAMLError as exc:
        raise SpecError.single(
            file, None, "", f"not valid YAML: {' '.join(str(exc).split())}"
        ) from None
    except RecursionError:
        raise SpecError.single(file, None, "", "YAML nesting is too deep") from None
    finally:
        loader.dispose()
    if not isinstance(data, dict):
        raise SpecError.single(
            file, 1, "", f"expected a mapping at the top level, got {type(data).__name__}"
        )
    return YamlDocument(data, lines, file, tuple(problems))


_NODE_EVENTS = (yaml.ScalarEvent, yaml.AliasEvent, yaml.CollectionStartEvent)


def _within_limits(events) -> bool:
    """Whether a stream of parser events stays within ``_MAX_NODES`` nodes and ``MAX_DEPTH``
    levels, counted as ``_LimitedLoader.compose_node`` counts them."""
    nodes = depth = 0
    for event in events:
        if isinstance(event, _NODE_EVENTS):
            nodes += 1
            if nodes > _MAX_NODES or depth >= MAX_DEPTH:
                return False
            depth += isinstance(event, yaml.CollectionStartEvent)
        elif isinstance(event, yaml.CollectionEndEvent):
            depth -= 1
    return True


def _read_with_libyaml(text: str, file: str) -> YamlDocument | None:
    """:func:`read_yaml` by libyaml's C parser, or None for the Python route to take over.

    Composing in Python is most of a spec's reading (55 ms of the E-I spec; libyaml composes it in
    under 8 ms).  The C loader cannot count nodes while it composes, so its parser's events are
    counted first; the constructor is PyYAML's ``SafeConstructor`` either way.  Anything but a
    plain valid document within the limits (a YAML error, too many nodes, too deep, a huge
    integer, libyaml absent) returns None, and the Python route reads it again and names the
    problem exactly as it always did."""
    if not getattr(yaml, "__with_libyaml__", False):
        return None
    try:
        if not _within_limits(yaml.parse(text, Loader=yaml.CSafeLoader)):
            return None
        loader = yaml.CSafeLoader(text)
        try:
            node = loader.get_single_node()
            if node is None:
                return None
            problems: list[Problem] = []
            lines: dict[Path, int] = {(): node.start_mark.line + 1}
            count = [0]
            _walk(node, (), lines, problems, file, count)
            if count[0] > _MAX_NODES:
                return None
            data = loader.construct_document(node)
        finally:
            loader.dispose()
    except (yaml.YAMLError, ValueError, RecursionError):
        return None
    return YamlDocument(data, lines, file, tuple(problems)) if isinstance(data, dict) else None


def _walk(node, path: Path, lines, problems: list[Problem], file: str, count: list[int]) -> None:
    count[0] += 1
    if count[0] > _MAX_NODES:
        if count[0] == _MAX_NODES + 1:
            problems.append(
                Problem(
                    file,
                    node.start_mark.line + 1,
                    ".".join(path),
                    f"document too large (more than {_MAX_NODES} nodes, aliases included)",
                )
            )
        return
    if isinstance(node, yaml.MappingNode):
        seen: set[str] = set()
        for key_node, value_node in node.value:
            key = str(key_node.value)
            if key_node.tag == "tag:yaml.org,2002:merge":
                problems.append(
                    Problem(
                        file,
                        key_node.start_mark.line + 1,
                        ".".join(path),
                        "YAML merge keys (<<) are not supported",
                    )
                )
                continue
            if key in seen:
                problems.append(
                    Problem(
                        file, key_node.start_mark.line + 1, ".".join((*path, key)), "duplicate key"
                    )
                )
            seen.add(key)
            lines[(*path, key)] = key_node.start_mark.line + 1
            _walk(value_node, (*path, key), lines, problems, file, count)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            lines[(*path, str(i))] = item.start_mark.line + 1
            _walk(item, (*path, str(i)), lines, problems, file, count)
