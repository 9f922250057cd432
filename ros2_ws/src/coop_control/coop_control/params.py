"""Parameter dataclasses: paper defaults, YAML loading, validation that names the bad key.

Every component has one frozen dataclass of parameters deriving from :class:`Params`. Every
instance is validated when it is built (``__post_init__`` runs the class's ``validate()``), so no
object exists with bad values, whether it comes from the constructor, :meth:`Params.replace` or
``dataclasses.replace``. Loading from a mapping or a YAML file also checks, for each key, that it
exists and that its value has the declared type; every problem is raised as a
:class:`ParameterError` whose message starts with the dotted key, e.g. ``mpc.horizon_samples``.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
import types
import typing
from collections.abc import Mapping
from typing import Any, Self

import yaml


class ParameterError(ValueError):
    """A parameter file or mapping holds an unknown key, a wrong type or a bad value."""

    def __init__(self, key: str, message: str):
        super().__init__(f'{key}: {message}' if key else message)
        self.key = key


def read_yaml(path: str | pathlib.Path, error: type[ParameterError] = ParameterError) -> Any:
    """The parsed content of a YAML file; a missing or malformed file raises ``error`` naming the path."""
    path = pathlib.Path(path)
    try:
        return yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise error('', f'{path}: no such file') from None
    except yaml.YAMLError as exc:
        raise error('', f'{path}: not valid YAML ({exc})') from None


def _coerce(value: Any, annotation: Any, key: str) -> Any:
    """Check ``value`` against a dataclass field annotation; convert lists to tuples and ints to floats."""
    origin = typing.get_origin(annotation)
    if annotation is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ParameterError(key, f'expected a number, got {value!r}')
        if not math.isfinite(value):
            raise ParameterError(key, f'expected a finite number, got {value!r}')
        return float(value)
    if annotation is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ParameterError(key, f'expected an integer, got {value!r}')
        return value
    if annotation is bool:
        if not isinstance(value, bool):
            raise ParameterError(key, f'expected true or false, got {value!r}')
        return value
    if annotation is str:
        if not isinstance(value, str):
            raise ParameterError(key, f'expected a string, got {value!r}')
        return value
    if origin is tuple:
        args = typing.get_args(annotation)
        if not isinstance(value, list | tuple):
            raise ParameterError(key, f'expected a list, got {value!r}')
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(v, args[0], f'{key}[{i}]') for i, v in enumerate(value))
        if len(value) != len(args):
            raise ParameterError(key, f'expected {len(args)} values, got {len(value)}')
        return tuple(_coerce(v, a, f'{key}[{i}]') for i, (v, a) in enumerate(zip(value, args, strict=True)))
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(annotation)
        if value is None and type(None) in args:
            return None
        errors = []
        for a in args:
            if a is type(None):
                continue
            try:
                return _coerce(value, a, key)
            except ParameterError as exc:
                errors.append(str(exc))
        raise ParameterError(key, f'no allowed type matches {value!r}')
    if isinstance(annotation, type) and issubclass(annotation, Params):
        return annotation.from_dict(value, prefix=key)
    return value


@dataclasses.dataclass(frozen=True)
class Params:
    """Base of every parameter dataclass. Subclasses override :meth:`validate`."""

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        """Raise :class:`ParameterError` (naming the field) when a value is out of range."""

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | None, prefix: str = '') -> Self:
        """Build from a mapping; keys not given keep the paper defaults."""
        if data is None:
            data = {}
        if not isinstance(data, Mapping):
            raise ParameterError(prefix, f'expected a mapping, got {type(data).__name__}')
        hints = typing.get_type_hints(cls)
        fields = {f.name for f in dataclasses.fields(cls)}
        kwargs = {}
        for key, value in data.items():
            dotted = f'{prefix}.{key}' if prefix else str(key)
            if key not in fields:
                raise ParameterError(dotted, f'unknown key (known keys: {", ".join(sorted(fields))})')
            kwargs[key] = _coerce(value, hints[key], dotted)
        try:
            return cls(**kwargs)
        except ParameterError as exc:
            if prefix and not exc.key.startswith(prefix):
                raise ParameterError(f'{prefix}.{exc.key}', str(exc).split(': ', 1)[-1]) from None
            raise

    @classmethod
    def from_yaml(cls, path: str | pathlib.Path, section: str | None = None) -> Self:
        """Load from a YAML file, optionally from one top-level ``section`` of it."""
        data = read_yaml(path)
        if section is not None:
            data = (data or {}).get(section, {})
        return cls.from_dict(data, prefix=section or '')

    def replace(self, **changes: Any) -> Self:
        """A copy with some fields changed (validated as it is built)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def require_positive(params: Params, *names: str) -> None:
    """Raise a :class:`ParameterError` naming the first field that is not > 0 (elementwise for tuples)."""
    for name in names:
        value = getattr(params, name)
        values = value if isinstance(value, tuple) else (value,)
        if any(v <= 0 for v in values):
            raise ParameterError(name, f'must be positive, got {value!r}')


def require_non_negative(params: Params, *names: str) -> None:
    """Raise a :class:`ParameterError` naming the first field that is < 0 (elementwise for tuples)."""
    for name in names:
        value = getattr(params, name)
        values = value if isinstance(value, tuple) else (value,)
        if any(v < 0 for v in values):
            raise ParameterError(name, f'must not be negative, got {value!r}')
