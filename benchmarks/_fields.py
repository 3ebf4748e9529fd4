"""Command-line values shared by the benchmark scripts: ``--set FIELD=VALUE`` configuration
changes, ``--body FIELD=VALUE|xml`` prototype geometry and ``--resolution WxH``."""

from __future__ import annotations

import ast


def parse_set(items: list[str]) -> dict:
    """``["max_points=800", "jumps=False", "search.iterations=12"]`` -> ``{"max_points": 800,
    "jumps": False, "search.iterations": 12}``, for ``TrackerConfig.with_``.

    Keys are a switch of :class:`rangetrack.tracker.TrackerConfig`, a stage's tuned constant as
    ``stage.name`` (``optimiser.momentum``, ``shape.min_frames``) or its flat name of earlier
    versions (``momentum``, ``shape_min_frames``: ``rangetrack.tracker.config.FLAT_NAMES``).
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


def parse_resolution(text: str) -> tuple[int, int]:
    """``"320x240"`` -> ``(320, 240)`` (width, height)."""
    w, h = (int(v) for v in text.lower().split("x"))
    return w, h


def parse_body(items: list[str]) -> dict:
    """``--body`` values: ``["xml"]`` -> ``{"xml": True}`` (the humanoid XML's body as it is, the
    prototype of earlier versions), else :func:`parse_set` of
    :class:`rangetrack.body.model.BodyGeometry` fields of ``PROTOTYPE_GEOMETRY``."""
    return {"xml": True} if items == ["xml"] else parse_set(items)


def use_prototype(body: dict) -> None:
    """Make the prototype of ``--body`` (:func:`parse_body`) the default body of this process
    (call it in each worker before tracking; an empty ``body`` changes nothing)."""
    if not body:
        return
    import dataclasses  # noqa: PLC0415

    from rangetrack.body import model  # noqa: PLC0415

    geometry = model.BodyGeometry.xml() if body.get("xml") else dataclasses.replace(model.PROTOTYPE_GEOMETRY, **body)
    model._DEFAULT = model.build_body_model(geometry=geometry)
