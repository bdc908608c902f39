"""Suggestions for misspelt names in user input."""

from __future__ import annotations

from collections.abc import Iterable


def did_you_mean(name: str, options: Iterable[str]) -> str:
    """``" (did you mean 'x'?)"`` for the closest of ``options``, or ``""`` if none is close."""
    import difflib   # only when a name is wrong

    best = difflib.get_close_matches(name, list(options), n=1)
    return f" (did you mean '{best[0]}'?)" if best else ""
