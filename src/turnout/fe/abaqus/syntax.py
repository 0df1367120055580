"""Abaqus input syntax: keyword lines, parameters, data lines, comments and ``*INCLUDE``.

The rules implemented are those of the Abaqus Analysis User's Guide, "Input syntax rules":

* a line starting with ``**`` is a comment; a line starting with one ``*`` is a keyword line;
  every other non-blank line is a data line of the last keyword;
* keywords and parameter names are case-insensitive and may contain blanks
  (``*Beam General Section``); a keyword line ending with a comma continues on the next line;
* parameters are ``KEY=VALUE`` or flags, separated by commas; a value in double quotes may
  contain commas and blanks;
* data fields are separated by commas; a trailing comma ends a line without adding a field
  (Abaqus/CAE writes ``Bushing,`` and ``1e6,``); whether a data line *continues* on the next
  one is decided by the keyword that reads it (only element definitions do);
* ``*INCLUDE, INPUT=file`` inserts a file, relative to the including file, at that place, so
  its lines may be data lines of a keyword opened before it.

Every keyword and data line keeps its file and line number, so that each problem found later
is reported as :class:`~turnout.errors.DeckError` naming both.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from turnout.errors import DeckError

_FORTRAN_EXPONENT = re.compile(r"^([+-]?(?:\d+\.?\d*|\.\d+))[dD]([+-]?\d+)$")


@dataclass(frozen=True)
class Where:
    """A line of a deck file (1-based; 0 for the file as a whole)."""

    path: Path
    line: int

    def error(self, problem: str) -> DeckError:
        return DeckError(self.path, self.line, problem)


@dataclass(frozen=True)
class DataLine:
    """The comma-separated fields of one data line (stripped; quotes kept off names)."""

    fields: tuple[str, ...]
    where: Where
    trailing_comma: bool = False
    text: str = ""


@dataclass
class Keyword:
    """One keyword line with its parameters and the data lines that follow it."""

    name: str
    params: dict[str, str]
    where: Where
    data: list[DataLine] = field(default_factory=list)

    def get(self, key: str, default: str | None = None) -> str | None:
        return self.params.get(key, default)

    def require(self, key: str) -> str:
        value = self.params.get(key)
        if not value:
            raise self.where.error(f"*{self.name} needs the parameter {key}=")
        return value

    def flag(self, key: str) -> bool:
        """True for a flag parameter or KEY=YES/ON/TRUE."""
        if key not in self.params:
            return False
        return self.params[key].upper() in ("", "YES", "ON", "TRUE")

    def numbers(self) -> list[tuple[float, Where]]:
        """All data fields of all data lines as numbers (blank fields are skipped)."""
        return [
            (number(text, line.where, f"*{self.name} data"), line.where)
            for line in self.data
            for text in line.fields
            if text
        ]


@dataclass(frozen=True)
class Comment:
    """A ``**`` comment line, kept because turnout writes metadata in comments."""

    text: str
    where: Where


def split_fields(text: str) -> tuple[list[str], bool]:
    """Comma-separated fields, stripped, with double-quoted fields unquoted.

    Returns the fields and whether the line ended with a comma (that empty last field is
    dropped).
    """
    fields: list[str] = []
    current: list[str] = []
    quoted = False
    for char in text:
        if char == '"':
            quoted = not quoted
        elif char == "," and not quoted:
            fields.append("".join(current).strip())
            current = []
        else:
            current.append(char)
    fields.append("".join(current).strip())
    trailing = len(fields) > 1 and fields[-1] == ""
    if trailing:
        fields.pop()
    return fields, trailing


def normalise_name(text: str) -> str:
    """Upper case with single blanks: how keywords, parameters and labels compare."""
    return " ".join(text.upper().split())


def number(text: str, where: Where, what: str) -> float:
    """A finite real number; Fortran ``1.5D3`` exponents are accepted as Abaqus does."""
    match = _FORTRAN_EXPONENT.match(text)
    candidate = f"{match.group(1)}e{match.group(2)}" if match else text
    try:
        value = float(candidate)
    except ValueError:
        raise where.error(f"bad number {text!r} in {what}") from None
    if not math.isfinite(value):
        raise where.error(f"bad number {text!r} in {what} (not finite)")
    return value


def integer(text: str, where: Where, what: str) -> int:
    """An integer label or count."""
    try:
        return int(text)
    except ValueError:
        raise where.error(f"bad integer {text!r} in {what}") from None


_INTEGER = re.compile(r"[+-]?[0-9]+")


def is_label(text: str) -> bool:
    """Whether ``text`` is written as an integer (a label, not a set name): ASCII digits with
    one optional sign (``str.isdigit`` would take ``--1`` after stripping, and ``²``)."""
    return _INTEGER.fullmatch(text) is not None


MAX_LABEL = 2**63 - 1
"""The largest node or element number read: the model's ids are 64-bit integers. (Abaqus itself
stops at 999,999,999; turnout's sleeper ids, body code 1001 and up × 10⁶, go beyond it.)"""


def label_number(text: str, where: Where, what: str) -> int:
    """A node or element number, 1 … :data:`MAX_LABEL`: positive, as Abaqus requires, and
    within the model's 64-bit ids (a 25-digit label is an error at its line, not an
    ``OverflowError``)."""
    value = integer(text, where, what)
    if not 1 <= value <= MAX_LABEL:
        shown = text if len(text) <= 30 else text[:27] + "..."
        raise where.error(f"{what} {shown} outside 1 … {MAX_LABEL} (a 64-bit integer)")
    return value


def parse_keyword_line(text: str, where: Where) -> tuple[str, dict[str, str]]:
    """Keyword name and parameters (names upper case, values as written, unquoted)."""
    parts, _ = split_fields(text[1:])
    name = normalise_name(parts[0])
    if not name:
        raise where.error("a keyword line needs a keyword after '*'")
    params: dict[str, str] = {}
    for part in parts[1:]:
        if not part:
            continue
        key, _, value = part.partition("=")
        params[normalise_name(key)] = value.strip()
    return name, params


def read_keywords(path: Path) -> tuple[list[Keyword], list[Comment]]:
    """Every keyword of ``path`` and of the files it includes, in input order, and comments."""
    keywords: list[Keyword] = []
    comments: list[Comment] = []
    if not path.is_file():
        raise DeckError(path, 0, "the input deck does not exist or is not a file")
    _read_file(path, keywords, comments, stack=())
    return keywords, comments


def _lines(path: Path) -> Iterator[tuple[str, Where]]:
    # Abaqus decks are ASCII; stray bytes in comments must not stop the reading
    text = path.read_text(encoding="utf-8", errors="replace")
    for number_, line in enumerate(text.splitlines(), start=1):
        yield line.rstrip(), Where(path, number_)


def _read_file(
    path: Path, keywords: list[Keyword], comments: list[Comment], stack: tuple[Path, ...]
) -> None:
    lines = _lines(path)
    for text, where in lines:
        stripped = text.strip()
        if not stripped:
            continue
        if stripped.startswith("**"):
            comments.append(Comment(stripped[2:].strip(), where))
            continue
        if stripped.startswith("*"):
            full = stripped
            # a keyword line ending with a comma continues on the next non-comment line
            while full.endswith(","):
                following = _next_non_comment(lines, comments)
                if following is None:
                    break
                full += following
            name, params = parse_keyword_line(full, where)
            if name == "INCLUDE":
                _include(params, where, keywords, comments, (*stack, path.resolve()))
            else:
                keywords.append(Keyword(name, params, where))
            continue
        if not keywords:
            raise where.error("data line before the first keyword")
        fields, trailing = split_fields(stripped)
        keywords[-1].data.append(DataLine(tuple(fields), where, trailing, stripped))


def _next_non_comment(lines: Iterator[tuple[str, Where]], comments: list[Comment]) -> str | None:
    for text, where in lines:
        stripped = text.strip()
        if stripped.startswith("**"):
            comments.append(Comment(stripped[2:].strip(), where))
        elif stripped:
            return stripped
    return None


def _include(
    params: dict[str, str],
    where: Where,
    keywords: list[Keyword],
    comments: list[Comment],
    stack: tuple[Path, ...],
) -> None:
    name = params.get("INPUT")
    if not name:
        raise where.error("*INCLUDE needs the parameter INPUT=")
    target = Path(name)
    if not target.is_absolute():
        target = where.path.parent / target
    if not target.is_file():
        raise where.error(f"included file {name!r} not found (looked for {target})")
    if target.resolve() in stack:
        raise where.error(f"*INCLUDE of {name!r} includes itself")
    _read_file(target, keywords, comments, stack)
