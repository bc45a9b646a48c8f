"""Driver parameters: each driver declares its own, and the config validates against them.

A :class:`Param` says what a key means, its type, unit, default and limits. Validation errors are
:class:`~tacframe.errors.ConfigError` naming the dotted key.
"""
from __future__ import annotations

import difflib
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Mapping, Sequence

from tacframe.errors import ConfigError

REQUIRED: Any = object()


def _type_name(kind: Any) -> str:
    if isinstance(kind, tuple):
        return " or ".join(_type_name(k) for k in kind)
    return getattr(kind, "__name__", str(kind))


@dataclass(frozen=True)
class Param:
    """One declared parameter.

    ``kind`` is a type (``float``, ``int``, ``str``, ``bool``, ``list``, ``dict``) or a tuple of
    them; an ``int`` is accepted where a ``float`` is asked for. ``shape`` checks a list's nested
    lengths, e.g. ``(3,)`` or ``(3, 3)``. ``check`` is a callable that raises ValueError with a
    readable reason.
    """

    name: str
    kind: Any = float
    default: Any = REQUIRED
    doc: str = ""
    unit: str = ""
    choices: Sequence[Any] | None = None
    min: float | None = None
    max: float | None = None
    shape: tuple[int, ...] | None = None
    check: Callable[[Any], None] | None = None

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    def validate(self, value: Any, key: str) -> Any:
        kinds = self.kind if isinstance(self.kind, tuple) else (self.kind,)
        if value is None and None in kinds:
            return None
        ok = any(_is_instance(value, k) for k in kinds if k is not None)
        if not ok:
            raise ConfigError(f"expected {_type_name(self.kind)}, got {type(value).__name__} "
                              f"{value!r}", key=key)
        if float in kinds and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if self.choices is not None and value not in self.choices:
            hint = did_you_mean(str(value), [str(c) for c in self.choices])
            raise ConfigError(f"{value!r} is not one of {list(self.choices)}{hint}", key=key)
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            if value != value:
                raise ConfigError("must be a number, not NaN", key=key)
            if self.min is not None and value < self.min:
                raise ConfigError(f"{value} is below the minimum {self.min}{self._unit()}", key=key)
            if self.max is not None and value > self.max:
                raise ConfigError(f"{value} is above the maximum {self.max}{self._unit()}", key=key)
        if self.shape is not None:
            _check_shape(value, self.shape, key)
        if self.check is not None:
            try:
                self.check(value)
            except ValueError as exc:
                raise ConfigError(str(exc), key=key) from None
        return value

    def _unit(self) -> str:
        return f" {self.unit}" if self.unit else ""


def _is_instance(value: Any, kind: type) -> bool:
    if kind is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if kind is int:
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, kind)


def _check_shape(value: Any, shape: tuple[int, ...], key: str) -> None:
    if not shape:
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            raise ConfigError(f"expected a number, got {value!r}", key=key)
        return
    if not isinstance(value, list) or len(value) != shape[0]:
        want = " x ".join(str(s) for s in shape)
        raise ConfigError(f"expected a {want} list of numbers, got {value!r}", key=key)
    for item in value:
        _check_shape(item, shape[1:], key)


def default_of(params: Sequence[Param], name: str) -> Any:
    """The declared default of parameter ``name``: the one place a default lives."""
    for p in params:
        if p.name == name:
            return p.default
    raise KeyError(name)


def did_you_mean(word: str, known: Iterable[str]) -> str:
    """' (did you mean 'x'?)' for the closest known word, or ''."""
    close = difflib.get_close_matches(word, list(known), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def validate_params(params: Sequence[Param], values: Mapping[str, Any], prefix: str,
                    extra_known: Iterable[str] = ()) -> dict[str, Any]:
    """Validate ``values`` against ``params``; fill defaults; reject unknown keys with a hint.

    ``prefix`` is the dotted path of the mapping, used in every error. ``extra_known`` are keys
    that belong to someone else at this level (e.g. ``driver``) and are skipped here.
    """
    by_name = {p.name: p for p in params}
    skip = set(extra_known)
    for key in values:
        if key not in by_name and key not in skip:
            hint = did_you_mean(str(key), list(by_name) + list(skip))
            known = ", ".join(sorted(by_name)) or "none"
            raise ConfigError(f"unknown key{hint}; known keys here: {known}",
                              key=f"{prefix}.{key}" if prefix else str(key))
    out: dict[str, Any] = {}
    for p in params:
        key = f"{prefix}.{p.name}" if prefix else p.name
        if p.name in values:
            out[p.name] = p.validate(values[p.name], key)
        elif p.required:
            raise ConfigError(f"required{(' (' + p.doc + ')') if p.doc else ''}", key=key)
        else:
            out[p.name] = p.default
    return out
