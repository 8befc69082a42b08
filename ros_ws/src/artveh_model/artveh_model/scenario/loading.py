"""Loading a scenario file: YAML 1.2 with unique keys, one-line errors with the key path."""
from __future__ import annotations

import math
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from ..errors import ScenarioError
from ._base import _KeyedError
from .limits import MAX_FILE_BYTES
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


# YAML 1.2 core schema scalars (PyYAML resolves YAML 1.1: ``1e12`` without a dot is a string
# there, ``010`` octal, ``yes`` a boolean, ``1:30`` sexagesimal). The patterns are the spec's.
_INT_RE = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")
_FLOAT_RE = re.compile(r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
                       r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$")
_BOOL_RE = re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$")
_NULL_RE = re.compile(r"^(?:~|null|Null|NULL|)$")


class _Yaml12Resolver(yaml.resolver.BaseResolver):
    """Implicit tags of the YAML 1.2 core schema."""


for _tag, _regexp, _first in (
    ("tag:yaml.org,2002:bool", _BOOL_RE, "tTfF"),
    ("tag:yaml.org,2002:int", _INT_RE, "-+0123456789"),
    ("tag:yaml.org,2002:float", _FLOAT_RE, "-+0123456789."),
    ("tag:yaml.org,2002:null", _NULL_RE, ["~", "n", "N", ""]),
):
    _Yaml12Resolver.add_implicit_resolver(_tag, _regexp, list(_first))


class _UniqueKeyLoader(yaml.reader.Reader, yaml.scanner.Scanner, yaml.parser.Parser, yaml.composer.Composer,
                       yaml.constructor.SafeConstructor, _Yaml12Resolver):
    """A safe loader with YAML 1.2 core scalars that rejects duplicate mapping keys (PyYAML
    silently keeps the last)."""

    def __init__(self, stream: str) -> None:
        yaml.reader.Reader.__init__(self, stream)
        yaml.scanner.Scanner.__init__(self)
        yaml.parser.Parser.__init__(self)
        yaml.composer.Composer.__init__(self)
        yaml.constructor.SafeConstructor.__init__(self)
        _Yaml12Resolver.__init__(self)


def _construct_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
    loader.flatten_mapping(node)
    out: dict[Any, Any] = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=deep)
        try:
            seen = key in out
        except TypeError:  # an unhashable key (a list or mapping as a key)
            raise yaml.constructor.ConstructorError(
                None, None, "a key must be a plain value", key_node.start_mark) from None
        if seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r}", key_node.start_mark
            )
        out[key] = loader.construct_object(value_node, deep=deep)
    return out


def _construct_int(loader: _UniqueKeyLoader, node: yaml.ScalarNode) -> int:
    text = str(loader.construct_scalar(node))
    if text.startswith("0o"):
        return int(text[2:], 8)
    if text.startswith("0x"):
        return int(text[2:], 16)
    return int(text, 10)  # YAML 1.2: a leading zero is decimal


def _construct_float(loader: _UniqueKeyLoader, node: yaml.ScalarNode) -> float:
    text = str(loader.construct_scalar(node)).lower()
    if text.endswith(".inf"):
        return -math.inf if text.startswith("-") else math.inf
    if text == ".nan":
        return math.nan
    return float(text)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
_UniqueKeyLoader.add_constructor("tag:yaml.org,2002:int", _construct_int)
_UniqueKeyLoader.add_constructor("tag:yaml.org,2002:float", _construct_float)


def read_scenario_data(path: str | Path) -> Any:
    """The data of a scenario file, read as every artveh process reads it (not validated).

    YAML 1.2 core scalars (``1e12`` is a number), unique keys, at most
    :data:`~.limits.MAX_FILE_BYTES` bytes.

    Raises:
        ScenarioError: One line for a missing, unreadable, oversized or malformed file.
    """
    p = Path(path)
    source = str(path)
    try:
        if p.is_dir():
            raise ScenarioError(f"{source}: <file>: is a directory, not a scenario file")
        size = p.stat().st_size
        if size > MAX_FILE_BYTES:
            raise ScenarioError(f"{source}: <file>: {size} bytes, more than the {MAX_FILE_BYTES} a scenario may have")
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"{source}: <file>: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(" ".join(f"{source}: <file>: cannot read: {exc}".splitlines())) from None
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 - a SafeConstructor loader
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        where = f"line {mark.line + 1} column {mark.column + 1}: " if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ScenarioError(" ".join(f"{source}: <yaml>: {where}{problem}".splitlines())) from None
    except RecursionError:  # deeply nested flow collections
        raise ScenarioError(f"{source}: <yaml>: nested too deeply") from None


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file.

    Args:
        path: File path.

    Returns:
        The validated :class:`Scenario`.

    Raises:
        ScenarioError: One line ``"<file>: <key.path>: <problem>"`` for a missing,
            unreadable or oversized file or a directory (key ``<file>``), a YAML error (key
            ``<yaml>``, with line and column), or any schema problem.
    """
    return parse_scenario(read_scenario_data(path), str(path))
