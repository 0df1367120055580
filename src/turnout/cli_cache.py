"""``turnout cache info`` and ``turnout cache clear``: what the disk cache holds; emptying it."""

from __future__ import annotations

from typing import Annotated, Any

import typer

from turnout import cache
from turnout import cli_support as cs

JsonOption = Annotated[
    bool, typer.Option("--json", help="Print key figures as one JSON object on stdout, only.")
]

cache_app = typer.Typer(
    no_args_is_help=True,
    rich_markup_mode=None,
    help="The disk cache: eigenmodes, complex modes, co-running tunings, contact tables.",
)


def _size(n_bytes: int) -> str:
    for unit, scale in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n_bytes >= scale:
            return f"{n_bytes / scale:.2f} {unit}"
    return f"{n_bytes} B"


@cache_app.command("info")
def cache_info(json_: JsonOption = False) -> None:
    """Entries and size of each kind, the cache's folder and its size limit."""
    kinds = cache.cache_info()
    limit = cache.max_bytes()
    total = sum(k.bytes for k in kinds)
    if json_:
        cs.emit_json(
            {
                "folder": cache.format_root(),
                "max_bytes": limit,
                "entries": sum(k.entries for k in kinds),
                "bytes": total,
                "kinds": [
                    {"kind": k.kind, "entries": k.entries, "bytes": k.bytes, "folder": k.folder}
                    for k in kinds
                ],
            }
        )
        return
    rows: list[tuple[str, Any]] = [("folder", cache.format_root())]
    rows += [(k.kind, f"{k.entries} entries, {_size(k.bytes)}") for k in kinds]
    rows.append(("total", f"{_size(total)} of {_size(limit)} (least recently used evicted)"))
    cs.print_table("Cache", rows)


@cache_app.command("clear")
def cache_clear(
    kind: Annotated[
        str | None,
        typer.Option(
            "--kind", help="modes, complex-modes, corunning or contact (default: every kind)."
        ),
    ] = None,
    json_: JsonOption = False,
) -> None:
    """Remove the cached entries of one kind or of all (computed again when next needed)."""
    cleared = cache.clear_cache(kind)
    if json_:
        cs.emit_json({"kind": kind, "entries": cleared.entries, "bytes": cleared.bytes})
        return
    what = kind or "every kind"
    cs.print_table("Cache cleared", [(what, f"{cleared.entries} entries, {_size(cleared.bytes)}")])


def register(app: typer.Typer) -> None:
    """Add the ``cache`` sub-commands to ``app``."""
    app.add_typer(cache_app, name="cache")
