"""Messages a person reads: lists are capped, so 10,000 unknown names do not make a 199 KB line."""

from __future__ import annotations

from collections.abc import Iterable

MAX_NAMED = 10


def capped(items: Iterable, limit: int = MAX_NAMED, quote: bool = False) -> str:
    """``a, b, c ... and 9,990 more``: the first ``limit`` items and a count of the rest."""
    items = list(items)
    shown = [repr(x) if quote else str(x) for x in items[:limit]]
    more = len(items) - len(shown)
    return ", ".join(shown) + (f" ... and {more:,} more" if more > 0 else "")
