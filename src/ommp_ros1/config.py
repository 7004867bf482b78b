"""Strict loading of component configuration dataclasses.

Each component (global planner, local planner, driver, ...) owns one frozen
dataclass, possibly nested, whose defaults are the paper's values. This module
turns a plain dictionary (a rosparam namespace or a YAML file) into such an
object: unknown keys are rejected with the valid ones listed, values are
type-checked, and the dataclass's ``validate()`` (if any) runs last so that
cross-field nonsense raises instead of being logged and ignored.
"""
from __future__ import annotations

import dataclasses
import typing
from pathlib import Path
from typing import Any, Mapping, Type, TypeVar

import yaml

from .errors import ConfigError

T = TypeVar("T")


def load_yaml(path: str | Path) -> Any:
    """Read a YAML file, naming the file in any error.

    Raises:
        ConfigError: the file is missing, unreadable or not valid YAML.
    """
    try:
        with open(path, encoding="utf-8") as stream:
            return yaml.safe_load(stream)
    except OSError as err:
        raise ConfigError(f"{path}: cannot read ({err.strerror})") from err
    except yaml.YAMLError as err:
        raise ConfigError(f"{path}: malformed YAML: {err}") from err


def from_dict(cls: Type[T], data: Mapping[str, Any] | None, where: str = "") -> T:
    """Build ``cls`` (a dataclass) from ``data``, recursing into nested dataclasses.

    Args:
        cls: the dataclass type.
        data: keys are field names; missing keys keep their defaults.
        where: dotted prefix used in error messages (e.g. ``local_planner``).

    Raises:
        ConfigError: unknown key, wrong type, or ``validate()`` failed.
    """
    data = {} if data is None else data
    label = where or cls.__name__
    if not isinstance(data, Mapping):
        raise ConfigError(f"{label}: expected a mapping, got {type(data).__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ConfigError(
            f"{label}: unknown key(s) {', '.join(unknown)}; valid keys: {', '.join(sorted(fields))}"
        )
    hints = typing.get_type_hints(cls)
    kwargs = {
        name: _convert(hints[name], value, f"{label}.{name}") for name, value in data.items()
    }
    try:
        obj = cls(**kwargs)
    except (TypeError, ValueError) as err:
        raise ConfigError(f"{label}: {err}") from err
    validate = getattr(obj, "validate", None)
    if callable(validate):
        try:
            validate()
        except ValueError as err:
            raise ConfigError(f"{label}: {err}") from err
    return obj


def to_dict(obj: Any) -> dict:
    """Return a dataclass as nested plain dictionaries (for YAML or JSON)."""
    return dataclasses.asdict(obj)


def _convert(hint: Any, value: Any, label: str) -> Any:
    if dataclasses.is_dataclass(hint):
        return from_dict(hint, value, label)
    origin = typing.get_origin(hint)
    if origin is typing.Union:
        args = typing.get_args(hint)
        if value is None and type(None) in args:
            return None
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _convert(arg, value, label)
            except ConfigError:
                continue
        raise ConfigError(f"{label}: {value!r} does not fit {hint}")
    if origin in (tuple, list):
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{label}: expected a list, got {value!r}")
        args = typing.get_args(hint)
        item = args[0] if args else Any
        converted = [_convert(item, v, f"{label}[{i}]") for i, v in enumerate(value)]
        return tuple(converted) if origin is tuple else converted
    return _scalar(hint, value, label)


def _scalar(hint: Any, value: Any, label: str) -> Any:
    if hint is Any:
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{label}: expected a number, got {value!r}")
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{label}: expected an integer, got {value!r}")
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{label}: expected true or false, got {value!r}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"{label}: expected a string, got {value!r}")
        return value
    return value
