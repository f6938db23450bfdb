"""Scenario files read into dataclasses with Drake's ``yaml_load_typed``, errors located.

:func:`load_typed` checks the document's bounds with :func:`hds_pbd.safeio.compose_yaml`
(aliases, depth, size, duplicate keys; broken YAML named by file and line), then reads it
with :func:`pydrake.common.yaml.yaml_load_typed` (unknown keys are an error, absent ones
keep the defaults). Drake's own errors name neither the file nor, for some, the key; they
are raised again as :class:`~hds_pbd.errors.InputError` naming the file, the line, the key
(inside a nested dataclass, its dotted path: ``scenario.section.key``) and the value.
Drake is imported on the first call only.
"""

import copy
import dataclasses as dc
import re
import typing
from typing import Any

import yaml

from hds_pbd.errors import InputError
from hds_pbd.safeio import compose_yaml

__all__ = ["load_typed"]

_MAP_TAG = "tag:yaml.org,2002:map"

_KINDS = {
    "float": "a number",
    "int": "a whole number",
    "bool": "true or false",
    "str": "text",
    "list": "a list",
    "dict": "a mapping",
    "NoneType": "empty",
    "ndarray": "a list of numbers",
}


def load_typed(
    schema: type,
    text: str,
    source: str,
    *,
    child_name: str | None = None,
    defaults: Any = None,
) -> Any:
    """Read YAML ``text`` (from ``source``) into an instance of the dataclass ``schema``.

    Parameters
    ----------
    schema
        The dataclass to read into (nested dataclasses, Drake's config structs and
        ``pydrake.common.schema`` distributions as its fields).
    text
        The document.
    source
        The file it came from, for the messages.
    child_name
        Read the document's top-level key of this name (a scenario), not its root.
    defaults
        The values of keys the document leaves out (default ``schema()``).

    Returns
    -------
    object
        An instance of ``schema``.

    Raises
    ------
    InputError
        Broken YAML, a document over the bounds, an unknown key or a value of the wrong
        type: naming ``source``, the line, the key (``child_name.key``; in a nested
        dataclass ``child_name.field.key``) and the value.
    """
    from pydrake.common.yaml import yaml_load_typed

    root = compose_yaml(text, source)
    defaults = schema() if defaults is None else defaults
    try:
        return yaml_load_typed(schema=schema, data=text, child_name=child_name, defaults=defaults)
    except (RuntimeError, ValueError, TypeError, AssertionError, KeyError) as e:
        raise _located(e, schema, root, source, child_name, defaults) from None


def _located(
    error: Exception,
    schema: type,
    root: Any,
    source: str,
    child_name: str | None,
    defaults: Any,
) -> InputError:
    """``error`` as an InputError naming the key whose value Drake refused."""
    node = root
    if child_name is not None and isinstance(root, yaml.MappingNode):
        node = next((v for k, v in root.value if k.value == child_name), None)
    prefix = f"{child_name}." if child_name is not None else ""
    found = _locate(schema, node, defaults, prefix, source)
    return found if found is not None else InputError(_plain(error), source)


def _locate(schema: type, node: Any, defaults: Any, prefix: str, source: str) -> InputError | None:
    """The first key of mapping ``node`` that Drake refuses, as an InputError (``None`` if
    each key alone loads): an unknown key, else the key's value, looked for inside it
    first where the field is a dataclass (a section: ``prefix.section.key``)."""
    from pydrake.common.yaml import yaml_load_typed

    if not isinstance(node, yaml.MappingNode):
        return None
    fields = {f.name: f.type for f in dc.fields(schema)}
    for key, value in node.value:
        if key.value not in fields and key.value != "<<":
            return InputError(
                f"unknown field (known: {', '.join(sorted(fields))})",
                source,
                line=key.start_mark.line + 1,
                field=f"{prefix}{key.value}",
            )
        one = yaml.serialize(yaml.MappingNode(_MAP_TAG, [(key, value)]))
        try:
            yaml_load_typed(schema=schema, data=one, defaults=defaults)
        except (RuntimeError, ValueError, TypeError, AssertionError, KeyError) as e:
            section = _section(fields.get(key.value))
            if section is not None and isinstance(value, yaml.MappingNode):
                inner = getattr(defaults, key.value, None)
                found = _locate(
                    section,
                    value,
                    inner if isinstance(inner, section) else section(),
                    f"{prefix}{key.value}.",
                    source,
                )
                if found is not None:
                    return found
            scalar = section is not None and not isinstance(value, yaml.MappingNode)
            return InputError(
                "must be a mapping of fields" if scalar else _plain(e),
                source,
                line=key.start_mark.line + 1,
                field=f"{prefix}{key.value}",
                value=_shown(value),
            )
    return None


def _section(field_type: Any) -> type | None:
    """The dataclass a field holds (``T`` or ``T | None``), or ``None``."""
    if dc.is_dataclass(field_type) and isinstance(field_type, type):
        return field_type
    args = [a for a in typing.get_args(field_type) if a is not type(None)]
    if len(args) == 1 and dc.is_dataclass(args[0]) and isinstance(args[0], type):
        return args[0]
    return None


def _shown(node: Any) -> Any:
    """A node's value as the file spells it (a scalar's text, else the node's YAML)."""
    if isinstance(node, yaml.ScalarNode):
        if node.style is None:  # plain: the value YAML reads
            try:
                return yaml.safe_load(node.value)
            except yaml.YAMLError:
                pass
        return node.value
    flow = copy.deepcopy(node)
    stack = [flow]
    while stack:
        n = stack.pop()
        if isinstance(n, yaml.CollectionNode):
            n.flow_style = True
            stack.extend(n.value if isinstance(n, yaml.SequenceNode) else sum(n.value, ()))
    return " ".join(yaml.serialize(flow).split()).removesuffix("...").strip()


def _options(text: str) -> str:
    """The types of a Drake sum type's repr, as a file writes them (``!Uniform``)."""
    names = [c.rsplit(".", 1)[-1].split("𝓣")[0] for c in re.findall(r"<class '([^']+)'>", text)]
    return ", ".join(_KINDS.get(n, f"!{n}") for n in names if n != "NoneType")


def _plain(error: Exception) -> str:
    """Drake's message for ``error`` in a few words."""
    text = str(error).splitlines()[0] if str(error) else type(error).__name__
    m = re.search(
        r"Expected a <class '(\w+)'> value .* got (?:non-scalar )?yaml data of type "
        r"<class '(\w+)'>",
        text,
    )
    if m:
        return f"must be {_KINDS.get(m[1], m[1])}, not {_KINDS.get(m[2], m[2])}"
    m = re.search(r"The fields \[(.*)\] were unknown to the schema", text)
    if m:
        return f"unknown key {m[1]}"
    m = re.search(r"The yaml type tag value '(\w+)' did not match .* \((\(.*\))\)", text)
    if m:
        return f"!{m[1]} is not one of: {_options(m[2])}"
    m = re.search(
        r"cannot accept a yaml value .* of type <class '(\w+)'>; only one of (.*) are", text
    )
    if m:
        return f"must be one of: {_options(m[2])}; not {_KINDS.get(m[1], m[1])}"
    m = re.search(r"could not convert string to (\w+)", text)
    if m:
        return f"must be {_KINDS.get(m[1], m[1])}"
    m = re.search(r"float64\[(\d+), 1\]", str(error))
    if m:
        return f"needs vectors of {m[1]} values"
    return text
