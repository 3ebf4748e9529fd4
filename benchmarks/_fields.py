"""``--set FIELD=VALUE`` for the benchmark scripts: configuration changes from the command line."""

from __future__ import annotations

import ast


def parse_set(items: list[str]) -> dict:
    """``["max_points=800", "jumps=False"]`` -> ``{"max_points": 800, "jumps": False}``.

    Values are Python literals; anything else is kept as a string.
    """
    out = {}
    for item in items:
        key, _, value = item.partition("=")
        try:
            out[key] = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            out[key] = value
    return out
