"""Reading the package's YAML files (scenarios, gains, cases, sweeps) strictly, into typed
dataclasses with Drake's ``yaml_load_typed``, with one-line messages naming the field.

``yaml_load_typed`` does the typing; what it reports for a mistyped or unknown field is a
long text of Drake's YAML nodes, so ``check_fields`` first walks the document against the
dataclass's type hints and names the first field that would fail, as a user wrote it.
"""

from __future__ import annotations

import dataclasses
import os
import re
import typing

import yaml
from pydrake.common.yaml import yaml_dump, yaml_load_typed

from satrise_drake.assembly.limits import LIMITS
from satrise_drake.systems.per_joint import describe

__all__ = ["check_fields", "describe", "load_typed", "read_yaml_file", "yaml_value"]


class _StrictLoader(yaml.SafeLoader):
    """PyYAML's safe loader that refuses a key written twice in one mapping, reads the
    numbers YAML 1.2 (and Drake's own reader) calls floats but YAML 1.1 does not: an exponent
    without a decimal point or without a sign (``1e-3``, ``2E5``, ``1.0e200``), and reads
    Drake's variant tags as Drake does (``_tagged``)."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"the key {key!r} appears twice", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def _tagged(loader, tag, node):
    """A tagged mapping (a variant of Drake's schema types, ``!Rpy {deg: [0, 0, 90]}``) as
    Drake's own reader gives it: the mapping with its tag under ``_tag``, which Drake's
    ``yaml_dump`` writes back as the tag."""
    if not isinstance(node, yaml.MappingNode):
        raise yaml.constructor.ConstructorError(
            None, None, f"the tag {tag!r} is for a mapping (a variant of Drake's schema, e.g. "
            "!Rpy {deg: [0, 0, 90]})", node.start_mark)
    result = loader.construct_mapping(node, deep=True)
    result["_tag"] = "!" + tag
    return result


_StrictLoader.add_multi_constructor("!", _tagged)
_StrictLoader.yaml_implicit_resolvers = {
    first: list(resolvers) for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


def yaml_value(text: str):
    """``text`` parsed as a YAML value as the package's files are read (``1e-4`` a number,
    no key twice).

    Raises:
        yaml.YAMLError: it is not YAML.
    """
    return yaml.load(text, Loader=_StrictLoader)


def read_yaml_file(path: str, kind: str):
    """The parsed contents of the YAML file ``path`` (a ``kind`` file, for the messages),
    read strictly: at most ``LIMITS.file_bytes``, no key twice in a mapping, no key of the
    top level that begins with ``_`` (Drake's reader would drop it silently).

    Raises:
        ValueError: one line: the file is missing, too large, or not valid YAML and why
            (never the file's contents).
    """
    if not os.path.isfile(path):
        raise ValueError(f"{kind} file not found: {path!r}")
    size = os.path.getsize(path)
    if size > LIMITS.file_bytes:
        raise ValueError(f"{kind} file {path!r} has {size:,} bytes, above the limit of "
                         f"{LIMITS.file_bytes:,}")
    try:
        with open(path, encoding="utf-8") as f:
            raw = yaml.load(f, Loader=_StrictLoader)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(error, "problem", None) or "malformed"
        raise ValueError(f"{kind} file {path!r} is not valid YAML{where}: {problem}") from None
    except UnicodeDecodeError:
        raise ValueError(f"{kind} file {path!r} is not text (UTF-8)") from None
    if isinstance(raw, dict):
        hidden = sorted(str(key) for key in raw if str(key).startswith("_"))
        if hidden:
            raise ValueError(f"{kind} file {path!r}: unknown field {hidden[0]!r}")
    return raw


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def check_fields(schema, raw, prefix: str = "", kind: str = "scenario") -> None:
    """Names the first unknown or mistyped field of ``raw`` against dataclass ``schema``.

    Fields typed ``dict`` (the controller and sensor blocks of a scenario) are not walked:
    their blocks are checked against their own dataclasses where they are read.

    Raises:
        ValueError: ``"unknown {kind} field 'a.b' (known: ...)"`` or ``"{kind} field 'a.b'
            must be ...; got ..."``.
    """
    if not isinstance(raw, dict):
        where = prefix.rstrip(".")
        what = f"{kind} field '{where}'" if where else f"a {kind} file"
        raise ValueError(f"{what} must be a mapping of fields; got {describe(raw)}")
    hints = typing.get_type_hints(schema)
    for key, value in raw.items():
        name = f"{prefix}{key}"
        if key not in hints:
            known = ", ".join(f.name for f in dataclasses.fields(schema))
            raise ValueError(f"unknown {kind} field {name!r} (known: {known})")
        hint = hints[key]
        origin = typing.get_origin(hint)
        if dataclasses.is_dataclass(hint):
            check_fields(hint, value, prefix=f"{name}.", kind=kind)
        elif hint is dict or origin is dict:
            if not isinstance(value, dict):
                raise ValueError(f"{kind} field {name!r} must be a mapping; got {describe(value)}")
            _, value_type = typing.get_args(hint) or (str, object)
            for key, item in value.items():
                if not isinstance(key, str):
                    raise ValueError(f"{kind} field {name!r} must map names; got the key "
                                     f"{describe(key)}")
                if value_type is float and not _is_number(item):
                    raise ValueError(f"{kind} field '{name}.{key}' must be a number; got "
                                     f"{describe(item)}")
                if value_type is str and not isinstance(item, str):
                    raise ValueError(f"{kind} field '{name}.{key}' must be a string; got "
                                     f"{describe(item)}")
        elif hint is float and not _is_number(value):
            raise ValueError(f"{kind} field {name!r} must be a number; got {describe(value)}")
        elif hint is int and (not _is_number(value) or value != int(value)):
            raise ValueError(f"{kind} field {name!r} must be a whole number; got "
                             f"{describe(value)}")
        elif hint is bool and not isinstance(value, bool):
            raise ValueError(f"{kind} field {name!r} must be true or false; got {describe(value)}")
        elif hint is str and not isinstance(value, str):
            raise ValueError(f"{kind} field {name!r} must be a string; got {describe(value)}")
        elif origin is list:
            (item,) = typing.get_args(hint) or (float,)
            what = {float: "a list of numbers", str: "a list of strings"}.get(item, "a list")
            if not isinstance(value, list):
                raise ValueError(f"{kind} field {name!r} must be {what}; got {describe(value)}")
            if item is float and not all(_is_number(v) for v in value):
                raise ValueError(f"{kind} field {name!r} must be a list of numbers; got "
                                 f"{describe(value)}")
            if item is str and not all(isinstance(v, str) for v in value):
                raise ValueError(f"{kind} field {name!r} must be a list of strings; got "
                                 f"{describe(value)}")


def load_typed(schema, raw: dict, defaults, where: str = "", kind: str = "scenario"):
    """``raw`` (a parsed YAML mapping) as an instance of dataclass ``schema``, starting from
    ``defaults`` (a field ``raw`` leaves out keeps its default), checked first by
    ``check_fields``. ``where`` prefixes the field names in messages (``"controllers.pid."``).

    Raises:
        ValueError: one line naming the first bad field.
    """
    check_fields(schema, raw, prefix=where, kind=kind)
    try:
        return yaml_load_typed(schema=schema, data=yaml_dump(raw), defaults=defaults)
    except Exception as error:  # noqa: BLE001 (any schema failure becomes one line)
        message = " ".join(str(error).split())
        raise ValueError(f"invalid {kind} fields{' in ' + where.rstrip('.') if where else ''}: "
                         f"{message[:200]}") from None
