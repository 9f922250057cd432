"""Parameter dataclasses: paper defaults, YAML loading, validation that names the bad key.

Every component has one frozen dataclass of parameters deriving from :class:`Params`. Every
instance is validated when it is built (``__post_init__`` runs the class's ``validate()``), so no
object exists with bad values, whether it comes from the constructor, :meth:`Params.replace` or
``dataclasses.replace``. Loading from a mapping or a YAML file also checks, for each key, that it
exists and that its value has the declared type; every problem is raised as a
:class:`ParameterError` whose message starts with the dotted key, e.g. ``mpc.horizon_samples``.
A class whose file keys differ from its field names (``mass`` for ``mass_kg``) lists them in
:attr:`Params.KEYS`; errors then name the file key.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
import re
import types
import typing
from collections.abc import Mapping
from typing import Any, ClassVar, Self

import yaml


class ParameterError(ValueError):
    """A parameter file or mapping holds an unknown key, a wrong type or a bad value."""

    def __init__(self, key: str, message: str):
        super().__init__(f'{key}: {message}' if key else message)
        self.key = key
        self.message = message


def read_yaml(path: str | pathlib.Path, error: type[ParameterError] = ParameterError) -> Any:
    """The parsed content of a YAML file; a missing or malformed file raises ``error`` naming the path."""
    path = pathlib.Path(path)
    try:
        return yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise error('', f'{path}: no such file') from None
    except yaml.YAMLError as exc:
        raise error('', f'{path}: not valid YAML ({exc})') from None


def _coerce(value: Any, annotation: Any, key: str, keys: Mapping[str, str] | None = None) -> Any:
    """Check ``value`` against a dataclass field annotation; convert lists to tuples and ints to floats.

    ``keys`` (file key -> field name) applies to a nested :class:`Params` in place of its own :attr:`Params.KEYS`.
    """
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
        if value is None and len(args) == 2 and args[1] is Ellipsis:
            return ()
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
        return annotation.from_dict(value, prefix=key, keys=keys)
    return value


@dataclasses.dataclass(frozen=True)
class Params:
    """Base of every parameter dataclass. Subclasses override :meth:`validate`.

    ``KEYS`` maps each file key to its field (None: the field names); fields it leaves out are not read from
    files. ``REQUIRED`` lists file keys a mapping must hold although their fields have defaults. A field's
    ``metadata['keys']`` is the ``KEYS`` of the nested :class:`Params` it holds.
    """

    KEYS: ClassVar[Mapping[str, str] | None] = None
    REQUIRED: ClassVar[tuple[str, ...]] = ()

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        """Raise :class:`ParameterError` (naming the field) when a value is out of range."""

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | None, prefix: str = '',
                  keys: Mapping[str, str] | None = None) -> Self:
        """Build from a mapping; keys not given keep the defaults. ``keys`` replaces :attr:`KEYS`."""
        if data is None:
            data = {}
        if not isinstance(data, Mapping):
            raise ParameterError(prefix, f'expected a mapping, got {type(data).__name__}')
        hints = typing.get_type_hints(cls)
        fields = {f.name: f for f in dataclasses.fields(cls)}
        keys = keys if keys is not None else cls.KEYS if cls.KEYS is not None else {name: name for name in fields}

        def dotted(key: str) -> str:
            return f'{prefix}.{key}' if prefix and key else prefix or str(key)

        for key in (*cls.REQUIRED, *(k for k, name in keys.items() if _required(fields[name]))):
            if key not in data:
                raise ParameterError(dotted(key), 'required key is missing')
        kwargs = {}
        for key, value in data.items():
            if key not in keys:
                raise ParameterError(dotted(key), f'unknown key (known keys: {", ".join(sorted(keys))})')
            name = keys[key]
            kwargs[name] = _coerce(value, hints[name], dotted(key), fields[name].metadata.get('keys'))
        try:
            return cls(**kwargs)
        except ParameterError as exc:
            if prefix and exc.key.startswith(prefix):
                raise
            field_key = {name: key for key, name in keys.items()}
            head = re.match(r'[^.[]*', exc.key).group(0)
            raise ParameterError(dotted(field_key.get(head, head) + exc.key[len(head):]), exc.message) from None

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

    def to_yaml(self, path: str | pathlib.Path) -> None:
        """Write the fields to a YAML file that :meth:`from_yaml` reads back (for classes without ``KEYS``)."""
        pathlib.Path(path).write_text(yaml.safe_dump(self.to_dict(), sort_keys=False))


def _required(field: dataclasses.Field) -> bool:
    return field.default is dataclasses.MISSING and field.default_factory is dataclasses.MISSING


def require_positive(params: Params, *names: str) -> None:
    """Raise a :class:`ParameterError` naming the first field that is not > 0 (elementwise for tuples)."""
    for name in names:
        value = getattr(params, name)
        values = value if isinstance(value, tuple) else (value,)
        if any(v <= 0 for v in values):
            raise ParameterError(name, f'must be positive, got {value!r}')


def require_choice(params: Params, name: str, choices: typing.Iterable[str]) -> None:
    """Raise a :class:`ParameterError` naming field ``name`` (each element for tuples) when not one of ``choices``."""
    value = getattr(params, name)
    choices = tuple(choices)
    items = enumerate(value) if isinstance(value, tuple) else [(None, value)]
    for i, v in items:
        if v not in choices:
            raise ParameterError(name if i is None else f'{name}[{i}]',
                                 f'expected one of {", ".join(choices)}, got {v!r}')


def require_non_negative(params: Params, *names: str) -> None:
    """Raise a :class:`ParameterError` naming the first field that is < 0 (elementwise for tuples)."""
    for name in names:
        value = getattr(params, name)
        values = value if isinstance(value, tuple) else (value,)
        if any(v < 0 for v in values):
            raise ParameterError(name, f'must not be negative, got {value!r}')
