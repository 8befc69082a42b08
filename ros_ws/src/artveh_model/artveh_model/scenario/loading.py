"""Loading a scenario file: YAML with unique keys, one-line errors with the key path."""
from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from ..errors import ScenarioError
from ._base import _KeyedError
from .model import Scenario


def _dotted(loc: tuple[Any, ...]) -> str:
    # Tags of our unions start with '#'; they are not keys of the file.
    parts = [str(p) for p in loc if not (isinstance(p, str) and p.startswith("#"))]
    return ".".join(parts) if parts else "<root>"


def _problem(err: Mapping[str, Any]) -> tuple[tuple[Any, ...], str]:
    loc = tuple(err.get("loc", ()))
    etype = err.get("type", "")
    msg = str(err.get("msg", "invalid value"))
    ctx = err.get("ctx") or {}
    exc = ctx.get("error")
    if isinstance(exc, _KeyedError):
        return loc + exc.key, str(exc)
    if etype == "extra_forbidden":
        return loc, "unknown key"
    if etype == "missing":
        return loc, "missing required key"
    if etype in ("obstacle_type", "reference_type"):
        return loc + ("type",), msg
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    if etype not in ("missing",) and "input" in err and not isinstance(err["input"], (dict, list)):
        msg = f"{msg} (got {err['input']!r})"
    return loc, msg


def _format_validation_error(source: str, exc: ValidationError) -> str:
    errors = exc.errors()
    loc, msg = _problem(errors[0])
    more = f" (and {len(errors) - 1} more error{'s' if len(errors) > 2 else ''})" if len(errors) > 1 else ""
    line = f"{source}: {_dotted(loc)}: {msg}{more}"
    return " ".join(line.splitlines())


def parse_scenario(data: Any, source: str = "<scenario>") -> Scenario:
    """Validate already-parsed scenario data.

    Args:
        data: The mapping read from a scenario file.
        source: Name for messages (usually the file path).

    Returns:
        The validated :class:`Scenario`.

    Raises:
        ScenarioError: One line ``"<source>: <key.path>: <problem>"``.
    """
    if not isinstance(data, Mapping):
        kind = "empty" if data is None else type(data).__name__
        raise ScenarioError(f"{source}: <root>: expected a mapping of scenario keys, got {kind}")
    try:
        return Scenario.model_validate(dict(data))
    except ValidationError as exc:
        raise ScenarioError(_format_validation_error(source, exc)) from None


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that rejects duplicate mapping keys (PyYAML silently keeps the last)."""


def _construct_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
    loader.flatten_mapping(node)
    out: dict[Any, Any] = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in out:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r}", key_node.start_mark
            )
        out[key] = loader.construct_object(value_node, deep=deep)
    return out


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file.

    Args:
        path: File path.

    Returns:
        The validated :class:`Scenario`.

    Raises:
        ScenarioError: One line ``"<file>: <key.path>: <problem>"`` for a missing or
            unreadable file (key ``<file>``), a YAML error (key ``<yaml>``, with line and
            column), or any schema problem.
    """
    p = Path(path)
    source = str(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"{source}: <file>: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{source}: <file>: cannot read: {exc}") from None
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        where = f"line {mark.line + 1} column {mark.column + 1}: " if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ScenarioError(" ".join(f"{source}: <yaml>: {where}{problem}".splitlines())) from None
    return parse_scenario(data, source)
