"""Seeded mutations of input files for the fuzz tests (tests/test_fuzz_*.py), not a test itself.

Each mutation takes the bytes of a valid file and a :class:`random.Random` and returns the bytes
of a broken (or, by chance, still valid) one, the way a hostile but realistic user breaks them:
lines lost, doubled or swapped by an editor, a mistyped character, a file cut short, a number
out of range, a label too long, a missing ``*END``, a keyword or key that does not exist, bytes
of another encoding, an empty file. The same seed gives the same files on every machine.
"""

from __future__ import annotations

import random
import re
from collections.abc import Callable, Sequence

Mutation = Callable[[bytes, random.Random], bytes]

WEIRD_NUMBERS = (
    b"1e308", b"-1e308", b"1e400", b"-1e400", b"nan", b"NaN", b"inf", b"-inf", b"-1", b"-0.0",
    b"0", b"0.0", b"1e-300", b"-1e-12", b"99999999999999999999", b"1.5D3", b"1e", b"--1",
    b"0x10", b"1,5",
)  # fmt: skip
"""Numbers that are huge, negative, not finite, zero, Fortran-style or no number at all."""

LONG_LABEL = b"1234567890123456789012345"
"""A 25-digit label: more than a 64-bit integer holds."""

FLIP_BYTES = b'0123456789.,-+eE*=" \tabcXYZ_/'
NON_UTF8 = (b"\xff\xfe", b"\xe9", b"\xc3(", b"\x80\x81\x82", b"\xed\xa0\x80")
_NUMBER = re.compile(rb"(?<![\w.])[-+]?(?:\d+\.?\d*|\.\d+)(?:[eEdD][-+]?\d+)?(?![\w.])")
_LABEL = re.compile(rb"^\s*(\d+)\s*,", re.MULTILINE)


def _lines(data: bytes) -> list[bytes]:
    return data.split(b"\n")


def _join(lines: Sequence[bytes]) -> bytes:
    return b"\n".join(lines)


def delete_line(data: bytes, rng: random.Random) -> bytes:
    lines = _lines(data)
    del lines[rng.randrange(len(lines))]
    return _join(lines)


def duplicate_line(data: bytes, rng: random.Random) -> bytes:
    lines = _lines(data)
    i = rng.randrange(len(lines))
    lines.insert(i, lines[i])
    return _join(lines)


def swap_lines(data: bytes, rng: random.Random) -> bytes:
    lines = _lines(data)
    i = rng.randrange(len(lines))
    j = min(len(lines) - 1, i + 1) if rng.random() < 0.5 else rng.randrange(len(lines))
    lines[i], lines[j] = lines[j], lines[i]
    return _join(lines)


def flip_character(data: bytes, rng: random.Random) -> bytes:
    if not data:
        return data
    i = rng.randrange(len(data))
    return data[:i] + bytes([rng.choice(FLIP_BYTES)]) + data[i + 1 :]


def truncate(data: bytes, rng: random.Random) -> bytes:
    return data[: rng.randrange(len(data) + 1)]


def weird_number(data: bytes, rng: random.Random) -> bytes:
    found = list(_NUMBER.finditer(data))
    if not found:
        return flip_character(data, rng)
    hit = rng.choice(found)
    return data[: hit.start()] + rng.choice(WEIRD_NUMBERS) + data[hit.end() :]


def long_label(data: bytes, rng: random.Random) -> bytes:
    """A data line's first integer (a node or element label in a deck) made 25 digits long."""
    found = list(_LABEL.finditer(data))
    if not found:
        return weird_number(data, rng)
    hit = rng.choice(found)
    return data[: hit.start(1)] + LONG_LABEL + data[hit.end(1) :]


def drop_ends(data: bytes, rng: random.Random) -> bytes:
    """Every ``*END ...`` line (or one of them) gone."""
    lines = _lines(data)
    ends = [i for i, line in enumerate(lines) if line.strip().upper().startswith(b"*END")]
    if not ends:
        return delete_line(data, rng)
    drop = set(ends) if rng.random() < 0.5 else {rng.choice(ends)}
    return _join([line for i, line in enumerate(lines) if i not in drop])


def insert_non_utf8(data: bytes, rng: random.Random) -> bytes:
    i = rng.randrange(len(data) + 1)
    return data[:i] + rng.choice(NON_UTF8) + data[i:]


def empty(data: bytes, rng: random.Random) -> bytes:
    return rng.choice((b"", b"\n", b"   \n\n", b"** only a comment\n"))


def insert_lines(*candidates: bytes) -> Mutation:
    """A mutation inserting one of ``candidates`` (lines) at a random line."""

    def insert(data: bytes, rng: random.Random) -> bytes:
        lines = _lines(data)
        lines.insert(rng.randrange(len(lines) + 1), rng.choice(candidates))
        return _join(lines)

    insert.__name__ = "insert_lines"
    return insert


def replace_lines(*candidates: bytes) -> Mutation:
    """A mutation replacing the file by one of ``candidates``."""

    def replace(data: bytes, rng: random.Random) -> bytes:
        return rng.choice(candidates)

    replace.__name__ = "replace_file"
    return replace


def combined(mutations: Sequence[Mutation]) -> Mutation:
    """Two to four of ``mutations`` one after the other."""

    def combine(data: bytes, rng: random.Random) -> bytes:
        for mutation in rng.sample(list(mutations), rng.randint(2, min(4, len(mutations)))):
            data = mutation(data, rng)
        return data

    combine.__name__ = "combined"
    return combine


GENERIC: tuple[Mutation, ...] = (
    delete_line, duplicate_line, swap_lines, flip_character, truncate, weird_number,
    insert_non_utf8, empty,
)  # fmt: skip
"""The mutations of any text file."""

DECK: tuple[Mutation, ...] = (
    *GENERIC,
    long_label,
    drop_ends,
    insert_lines(b"*FROBNICATE, SPEED=11", b"*Foo Bar\n1, 2, 3", b"*", b"*,", b"**"),
    replace_lines(b"*HEADING\n", b"*Heading\n a title and nothing else\n", b"*HEADING"),
)
"""The mutations of an Abaqus deck (each is also used in random combinations)."""


def mutants(
    bases: Sequence[bytes], mutations: Sequence[Mutation], count: int, seed: int
) -> list[tuple[str, bytes]]:
    """``count`` (name, bytes) mutants of ``bases``: each mutation in turn (and combinations of
    them every few), on a base chosen by the seeded generator."""
    rng = random.Random(seed)
    chosen = [*mutations, combined(mutations)]
    out = []
    for i in range(count):
        mutation = chosen[i % len(chosen)]
        base = rng.randrange(len(bases))
        data = mutation(bases[base], rng)
        out.append((f"{i:03d}-{mutation.__name__}-base{base}", data))
    return out


# ---------------------------------------------------------------------- TOML files (cases)

TOML_VALUES = (
    b'"0.3"', b'"35"', b'"text"', b'""', b"5", b"-1", b"0", b"1e400", b"-1e400", b"nan", b"inf",
    b"-inf", b"1e308", b"1e-300", b"true", b"[1, 2]", b"[5]", b"[]", b"{}", b"{ a = 1 }",
    b"1979-05-27", b"07:32:00", b'"{formulaton}.nc"', b"0x10", b"1_000", b"99999999999999999999",
)  # fmt: skip
"""Values of the wrong type, out of range, not finite, of every TOML kind (arrays, dates)."""

_KEY_VALUE = re.compile(rb"^(\s*[\w.\"-]+\s*=\s*)(.*)$", re.MULTILINE)
_HEADER = re.compile(rb"^\s*\[[^\n]*\]\s*$", re.MULTILINE)


def retype_value(data: bytes, rng: random.Random) -> bytes:
    """A ``key = value`` line's value replaced by one of :data:`TOML_VALUES`."""
    found = list(_KEY_VALUE.finditer(data))
    if not found:
        return flip_character(data, rng)
    hit = rng.choice(found)
    return data[: hit.start(2)] + rng.choice(TOML_VALUES) + data[hit.end(2) :]


def break_table(data: bytes, rng: random.Random) -> bytes:
    """A table header renamed, made an array of tables, doubled, nested or emptied."""
    found = list(_HEADER.finditer(data))
    if not found:
        return delete_line(data, rng)
    hit = rng.choice(found)
    header = hit.group(0).strip()
    name = header.strip(b"[]")
    choice = rng.choice(
        (b"[" + name[::-1] + b"]", b"[[" + name + b"]]", b"[" + name + b".extra]", b"[]",
         header + b"\n" + header, name + b" = 5", b"[" + name + b"]\n" + name + b" = 1",
         b"[" + name.upper() + b"]")
    )  # fmt: skip
    return data[: hit.start()] + choice + data[hit.end() :]


def toml_paths(folder: str) -> Mutation:
    """A path key (model, vehicle, profiles, output) set to a missing file, a folder, a file of
    the wrong kind or encoding, or a path below a file; ``folder`` holds the files it names."""
    bad = (
        b'"missing.toml"', b'"missing.inp"', b'"/nonexistent/deck.inp"', b'""', b'"."',
        f'"{folder}/adir.toml"'.encode(), f'"{folder}/adir.inp"'.encode(),
        f'"{folder}/latin1.toml"'.encode(), f'"{folder}/latin1.inp"'.encode(),
        f'"{folder}/wheel.prw"'.encode(), f'"{folder}/rail.prr"'.encode(),
        f'"{folder}/latin1.toml/below.nc"'.encode(), b'"/proc/x.nc"',
    )  # fmt: skip
    keys = (b"model", b"name", b"wheel_profile", b"rail_profile", b"path")
    tables = {b"wheel_profile": b"[contact]", b"rail_profile": b"[contact]", b"path": b"[output]"}

    def bad_path(data: bytes, rng: random.Random) -> bytes:
        key = rng.choice(keys)
        line = key + b" = " + rng.choice(bad)
        pattern = re.compile(rb"^\s*" + key + rb"\s*=.*$", re.MULTILINE)
        if pattern.search(data):
            return pattern.sub(lambda _: line, data, count=1)
        return data + b"\n" + tables.get(key, b"[track]") + b"\n" + line + b"\n"

    bad_path.__name__ = "bad_path"
    return bad_path


CASE_SETS = (
    b"set = { length = 1e9 }", b'set = { length = "90" }', b"set = { lenght = 90.0 }",
    b"set = { rail_pad = 5 }", b'set = { "rail_pad.stiffness_vertical" = -1.0 }',
    b"set = { length = nan }", b"set = { sleeper_spacing = 1e-9 }", b"set = 90.0",
    b"set = { rail_elements_per_span = 3.5 }", b'set = { end_treatment = "glued" }',
    b"set = { extension_front = -1.0 }", b"set = { window = [10.0] }", b"set = { length = 0.5 }",
)  # fmt: skip
"""Design overrides of a case that are wrong: huge, text, misspelt, a table's type, negative."""


def case_mutations(folder: str) -> tuple[Mutation, ...]:
    """The mutations of a case TOML file (paths under ``folder``)."""
    return (
        *GENERIC,
        retype_value,
        break_table,
        toml_paths(folder),
        insert_lines(b"colour = 3", b"[colour]\nred = 1", b"speed = 160.0", b"[run]", b"x ="),
        replace_lines(b"[track]\n", b"[run]\nspeed_kmh = 160.0\n", b"# only a comment\n"),
        _replace_set,
    )


def _replace_set(data: bytes, rng: random.Random) -> bytes:
    line = rng.choice(CASE_SETS)
    pattern = re.compile(rb"^\s*set\s*=.*$", re.MULTILINE)
    if pattern.search(data):
        return pattern.sub(lambda _: line, data, count=1)
    return data.replace(b"[track]", b"[track]\n" + line, 1)
