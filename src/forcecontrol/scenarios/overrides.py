"""Override any scenario field by dotted path (``controller.K_Pp=500``), from the command
line or a YAML file."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, cast

import yaml

from ..errors import ConfigError, UnknownNameError

if TYPE_CHECKING:
    from _typeshed import DataclassInstance


def parse_assignment(text: str) -> tuple[str, Any]:
    """``"a.b=value"`` → ("a.b", value parsed as YAML: numbers, lists, strings, null)."""
    if "=" not in text:
        raise ConfigError(f"--set: expected path=value, got {text!r}")
    path, raw = text.split("=", 1)
    path = path.strip()
    if not path:
        raise ConfigError(f"--set: expected path=value, got {text!r}")
    return path, parse_value(raw)


def parse_value(raw: str) -> Any:
    """A command-line value: a number (``1e5`` included, which YAML 1.1 would leave a
    string), else YAML (lists, true/false, null) with the numbers in it read the same way
    (``[1e5, 2]`` is two numbers), else the text itself. The YAML of ``--config`` is read
    by the same rule (:func:`load_yaml`)."""
    text = raw.strip()
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    try:
        return _numbers(yaml.safe_load(text)) if text else ""
    except yaml.YAMLError:
        return text


class _UniqueKeyLoader(yaml.SafeLoader):
    """YAML's safe loader, refusing a key given twice in one mapping (plain YAML keeps the
    last silently: a task file's second ``stiffness:`` would quietly replace the first)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            line = key_node.start_mark.line + 1
            try:
                first = seen.get(key)
            except TypeError:  # an unhashable key: the base constructor names it
                break
            seen[key] = line
            if first is not None:
                raise yaml.constructor.ConstructorError(
                    None, None, f"the key {key!r} is given twice (lines {first} and {line}); expected each key once",
                    key_node.start_mark)
        return super().construct_mapping(node, deep=deep)


def load_yaml(path: str | Path) -> dict[str, Any]:
    """A YAML file of nested overrides, flattened to dotted paths. Text values are read as
    ``--set`` reads them (:func:`parse_value`), so that ``stiffness: 1e5`` is a number in
    both."""
    p = Path(path)
    if p.is_dir():
        raise ConfigError(f"--config: expected a YAML file, got {str(p)!r} (a directory)")
    if not p.is_file():
        raise ConfigError(f"--config: expected a YAML file, got {str(p)!r} (no such file)")
    try:
        data = yaml.load(p.read_text(encoding="utf-8"), Loader=_UniqueKeyLoader)  # noqa: S506 - a safe loader
    except UnicodeDecodeError as exc:
        raise ConfigError(f"--config: expected a UTF-8 text file, got {str(p)!r} (byte {exc.start} is not UTF-8)") from None
    except yaml.YAMLError as exc:
        problem = getattr(exc, "problem", None)
        first = problem if isinstance(problem, str) and "given twice" in problem else str(exc).splitlines()[0]
        raise ConfigError(f"--config: {str(p)!r} is not valid YAML: {first}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"--config: expected a mapping of fields at the top of {str(p)!r}, got {type(data).__name__}")
    return _flatten(data)


def _flatten(data: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in data.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = _numbers(v)
    return out


def _numbers(value: Any) -> Any:
    """Text leaves that are numbers (YAML 1.1 reads ``1e5`` as text) as numbers, in lists
    and mappings too."""
    if isinstance(value, str):
        for kind in (int, float):
            try:
                return kind(value.strip())
            except ValueError:
                pass
        return value
    if isinstance(value, list):
        return [_numbers(v) for v in value]
    if isinstance(value, dict):
        return {k: _numbers(v) for k, v in value.items()}
    return value


def merge_overrides(*groups: Mapping[str, Any]) -> dict[str, Any]:
    """One mapping of overrides from several, in order, where the last assignment of a path
    wins: a later path moves to the end, so that it is applied after everything before it
    (``controller={K_Pp: 800}`` then ``controller.K_Pp=500`` ends at 500)."""
    out: dict[str, Any] = {}
    for group in groups:
        for path, value in group.items():
            out.pop(path, None)
            out[path] = value
    return out


def apply_overrides(obj: Any, overrides: Mapping[str, Any]) -> Any:
    """A copy of the frozen dataclass ``obj`` with each dotted path set to its value.

    Values are coerced to the type of the field's current value (a number stays a number,
    a tuple of numbers stays one), but for a field whose default is None, which takes the
    value as given (or None); an unknown path or an uncoercible value raises naming the path.
    """
    for path, value in overrides.items():
        obj = _set(obj, path.split("."), value, path)
    return obj


def _set(obj: Any, parts: list[str], value: Any, path: str) -> Any:
    if not dataclasses.is_dataclass(obj):
        raise UnknownNameError(f"{path}: {'.'.join(parts)!r} is below a value that has no fields")
    fields = {f.name: f for f in dataclasses.fields(obj) if f.init and not f.name.startswith("_")}
    head = parts[0]
    if head not in fields:
        raise UnknownNameError(f"{path}: no field {head!r} here; fields are {sorted(fields)}")
    current = getattr(obj, head)
    if len(parts) > 1:
        new = _set(current, parts[1:], value, path)
    elif fields[head].default is None:
        # an optional field (None by default: a value of any form, or none): its current
        # value's type says nothing of the next one (a file's ``cutoff_hz: 100`` is a whole
        # number, ``q0`` a list), so the value is taken as given (None resets it) and checked
        # by the dataclass's own validation, which names the field
        new = _freeze(value)
    else:
        new = _coerce(current, value, path)
    try:
        return dataclasses.replace(cast("DataclassInstance", obj), **{head: new})
    except ConfigError as exc:
        raise ConfigError(_with_path(str(exc), path)) from None


def _with_path(message: str, path: str) -> str:
    """Name the user's dotted path in a message that names only the field."""
    if message.startswith(path + ":"):
        return message
    leaf = path.rsplit(".", 1)[-1]
    if message.startswith(leaf + ":"):
        return path + message[len(leaf):]
    return f"{path}: {message}"


def _coerce(current: Any, value: Any, path: str) -> Any:
    if dataclasses.is_dataclass(current):
        if isinstance(value, dict):
            return apply_overrides(current, _flatten(value))
        raise ConfigError(f"{path}: expected a mapping of its fields {[f.name for f in dataclasses.fields(current)]}, got {value!r}")
    if isinstance(current, bool):
        if isinstance(value, bool):
            return value
        raise ConfigError(f"{path}: expected true or false, got {value!r}")
    if isinstance(current, int) and not isinstance(current, bool):
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        if isinstance(value, float) and value.is_integer():
            return int(value)
        raise ConfigError(f"{path}: expected a whole number, got {value!r}")
    if isinstance(current, float):
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
        if isinstance(value, (list, tuple)):  # a diagonal or matrix gain where a scalar was
            return _coerce_sequence((current,), value, path)
        raise ConfigError(f"{path}: expected a number, got {value!r}")
    if isinstance(current, str):
        if isinstance(value, str):
            return value
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return value  # e.g. substeps: "auto" or a number
        raise ConfigError(f"{path}: expected a string, got {value!r}")
    if isinstance(current, tuple):
        return _coerce_sequence(current, value, path)
    if current is None:
        return _freeze(value)
    raise ConfigError(f"{path}: cannot override a field of type {type(current).__name__}")


#: leaf names of the fields that are gain or stiffness matrices (``K_Pp``, ``K_D``,
#: ``stiffness``, ``twist_stiffness``): there a scalar means the isotropic gain. Elsewhere
#: (a position, a normal, q0, a list of values) a tuple wants a list.
_GAIN_NAME = re.compile(r"K_[A-Za-z]{1,3}|(\w+_)?stiffness")


def _coerce_sequence(current: tuple, value: Any, path: str) -> tuple | float:
    numeric = all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in _leaves(current))
    if numeric and isinstance(value, (int, float)) and not isinstance(value, bool):
        if _GAIN_NAME.fullmatch(path.rsplit(".", 1)[-1]):
            return float(value)  # a scalar gain where a diagonal was (isotropic)
        raise ConfigError(f"{path}: expected a list of numbers like {list(current)!r}, got {value!r}")
    if not isinstance(value, (list, tuple)):
        raise ConfigError(f"{path}: expected a list like {list(current)!r}, got {value!r}")
    if numeric:
        for x in _leaves(value):
            if not isinstance(x, (int, float)) or isinstance(x, bool):
                raise ConfigError(f"{path}: expected numbers, got {value!r}")
    return _freeze(value)


def _leaves(x: Any):
    if isinstance(x, (list, tuple)):
        for y in x:
            yield from _leaves(y)
    else:
        yield x


def _freeze(value: Any) -> Any:
    if isinstance(value, list):
        return tuple(_freeze(v) for v in value)
    return value
