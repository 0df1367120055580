"""Dataclasses from TOML tables, with errors that name the file and the key."""

from __future__ import annotations

import dataclasses
import tomllib
import typing
from pathlib import Path
from typing import Any, TypeVar

from turnout.errors import DeckError, InputError

T = TypeVar("T")


def read_utf8(path: str | Path, parameter: str, what: str = "TOML file") -> str:
    """The text of ``path``, which TOML requires to be UTF-8. A file that cannot be read (missing,
    a folder) is an :class:`InputError` naming ``parameter``; bytes that are not UTF-8 (a file
    saved as Latin-1, a binary given by mistake) are a :class:`DeckError` at their line: one
    line each, never a ``UnicodeDecodeError`` or ``IsADirectoryError``."""
    try:
        raw = Path(path).read_bytes()
    except OSError as error:
        reason = error.strerror or type(error).__name__
        raise InputError(parameter, str(path), f"an existing, readable {what} ({reason})") from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as error:
        line = raw.count(b"\n", 0, error.start) + 1
        column = error.start - (raw.rfind(b"\n", 0, error.start) + 1) + 1
        raise DeckError(
            path, line, f"not UTF-8 text (byte 0x{raw[error.start]:02x} at column {column})"
        ) from None


def dataclass_from_dict(cls: type[T], data: dict[str, Any], where: str = "") -> T:
    """Build dataclass ``cls`` from a (nested) mapping; nested dataclass fields take sub-tables."""
    hints = typing.get_type_hints(cls)
    known = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        name = f"{where}{key}"
        if key not in known:
            raise InputError(name, value, "a key of " + ", ".join(sorted(known)))
        hint = hints[key]
        if dataclasses.is_dataclass(hint):
            if not isinstance(value, dict):
                raise InputError(name, value, f"a table of {getattr(hint, '__name__', key)} fields")
            base = getattr(cls(), key) if _has_defaults(cls) else None
            merged = {**(dataclasses.asdict(base) if base is not None else {}), **value}
            kwargs[key] = dataclass_from_dict(hint, merged, where=f"{name}.")  # type: ignore[arg-type]
        else:
            kwargs[key] = value
    try:
        return cls(**kwargs)
    except InputError as error:
        if not where:
            raise
        # a nested dataclass names itself by class; say which table the value came from
        field_name = error.parameter.rsplit(".", 1)[-1]
        raise InputError(f"{where}{field_name}", error.value, error.allowed) from None


def _has_defaults(cls: type) -> bool:
    return all(
        f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING
        for f in dataclasses.fields(cls)
    )


def load_dataclass(cls: type[T], path: str | Path) -> T:
    """Read TOML ``path`` into dataclass ``cls``."""
    path = Path(path)
    try:
        data = tomllib.loads(read_utf8(path, "design file"))
    except tomllib.TOMLDecodeError as error:
        raise InputError("design file", str(path), f"valid TOML ({error})") from None
    try:
        return dataclass_from_dict(cls, data)
    except InputError as error:
        raise InputError(f"{path}: {error.parameter}", error.value, error.allowed) from None
    except TypeError as error:
        raise InputError(str(path), "", f"a complete design ({error})") from None
