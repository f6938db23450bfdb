"""Reading a YAML file's values with every error at its key and line.

:func:`yaml_lines` maps each key and list item of a composed document to its line;
:class:`YamlReader` checks values against a format and raises
:class:`~hds_pbd.errors.InputError` naming the file, the line, the key and the value. The
task model (:mod:`hds_pbd.task_model`) and the demonstration sketches
(:mod:`hds_pbd.demonstration.waypoints`) are read with them.
"""

from __future__ import annotations

import math
import re
from typing import Any

import yaml

from hds_pbd.errors import InputError

__all__ = ["NAME_PATTERN", "YamlReader", "join_key", "yaml_lines"]

NAME_PATTERN = re.compile(r"^[A-Za-z0-9_]+$")
"""A name in a file: letters, digits and underscores (``-`` and ``+`` build the contact
labels ``a-4+c-3``; ``.`` is kept for generated names)."""


def yaml_lines(
    node: yaml.Node | None, path: str = "", out: dict[str, int] | None = None
) -> dict[str, int]:
    """``dotted.path[i]`` → 1-based line of every key and item of a composed document.

    Parameters
    ----------
    node
        The document's node tree (:func:`hds_pbd.safeio.compose_yaml`).
    path, out
        The prefix of the keys and the map filled (for the recursion).
    """
    out = {} if out is None else out
    if isinstance(node, yaml.MappingNode):
        for k, v in node.value:
            sub = f"{path}.{k.value}" if path else str(k.value)
            out.setdefault(sub, k.start_mark.line + 1)
            yaml_lines(v, sub, out)
    elif isinstance(node, yaml.SequenceNode):
        for i, v in enumerate(node.value):
            sub = f"{path}[{i}]"
            out.setdefault(sub, v.start_mark.line + 1)
            yaml_lines(v, sub, out)
    return out


class YamlReader:
    """Checks values against a format, raising :class:`InputError` at their line.

    Parameters
    ----------
    source
        The file's name, for the errors.
    lines
        :func:`yaml_lines` of its document.
    """

    def __init__(self, source: str, lines: dict[str, int]) -> None:
        self.source = source
        self.lines = lines

    def error(self, message: str, path: str, value: Any = None) -> InputError:
        probe = path
        while probe and probe not in self.lines:
            probe = re.sub(r"(\.[^.\[]*|\[\d+\])$", "", probe)
        return InputError(
            message,
            source=self.source,
            line=self.lines.get(probe),
            field=path or None,
            value=value,
        )

    def mapping(
        self, data: Any, path: str, required: tuple[str, ...], optional: tuple[str, ...] = ()
    ) -> dict:
        if not isinstance(data, dict):
            raise self.error("must be a mapping", path, data)
        known = required + optional
        for key in data:
            if key not in known:
                raise self.error(
                    f"unknown key (expected one of: {', '.join(known)})", join_key(path, key)
                )
        for key in required:
            if key not in data:
                raise self.error("missing key", join_key(path, key))
        return data

    def number(self, data: Any, path: str, *, minimum: float | None = None, above=None) -> float:
        if isinstance(data, bool) or not isinstance(data, (int, float)):
            raise self.error("must be a number", path, data)
        value = float(data)
        if not math.isfinite(value):
            raise self.error("must be finite", path, data)
        if minimum is not None and value < minimum:
            raise self.error(f"must be >= {minimum:g}", path, data)
        if above is not None and value <= above:
            raise self.error(f"must be > {above:g}", path, data)
        return value

    def vector(self, data: Any, path: str, n: int, *, minimum=None) -> tuple[float, ...]:
        if not isinstance(data, list) or len(data) != n:
            raise self.error(f"must be a list of {n} numbers", path, data)
        return tuple(self.number(v, f"{path}[{i}]", minimum=minimum) for i, v in enumerate(data))

    def text(self, data: Any, path: str) -> str:
        if not isinstance(data, str):
            raise self.error("must be text", path, data)
        return data

    def name(self, data: Any, path: str) -> str:
        if isinstance(data, int) and not isinstance(data, bool):
            data = str(data)  # an edge numbered 4 (unquoted) is named "4"
        if not isinstance(data, str) or not NAME_PATTERN.match(data):
            raise self.error("a name is letters, digits and _ only", path, data)
        return data

    def choice(self, data: Any, path: str, options: tuple[str, ...]) -> str:
        if data not in options:
            raise self.error(f"must be one of: {', '.join(options)}", path, data)
        return str(data)

    def flag(self, data: Any, path: str) -> bool:
        if not isinstance(data, bool):
            raise self.error("must be true or false", path, data)
        return data


def join_key(path: str, key: Any) -> str:
    """``path.key`` (``key`` alone at the top level)."""
    return f"{path}.{key}" if path else str(key)
