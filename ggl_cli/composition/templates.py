"""Overlay text templates: the ``{frame}``, ``{time}`` and ``{shot}`` placeholders, checked when
a scene is validated (``schema/models.py``) and filled per frame (``overlay.composite``).
Standard library only, so the schema can import it."""

from __future__ import annotations

import difflib
import string
from collections.abc import Mapping
from typing import Any

PLACEHOLDERS = ("frame", "time", "shot")
#: How ``{time}`` reads without a format spec: seconds with two decimals.
TIME_FORMAT = ".2f"
_SAMPLE: dict[str, Any] = {"frame": 0, "time": 0.0, "shot": "shot"}
_FORMATTER = string.Formatter()


# -- placeholders ------------------------------------------------------------------------------

def _format_field(value: Any, name: str, spec: str, conversion: str | None) -> str:
    if conversion is not None:
        value = _FORMATTER.convert_field(value, conversion)
    elif name == "time" and not spec:
        spec = TIME_FORMAT
        value = float(value)
    return format(value, spec)


def template_problem(template: str) -> str | None:
    """Why an overlay text's template cannot be filled (a message), or None."""
    try:
        parts = list(_FORMATTER.parse(template))
    except ValueError as e:
        return f"{e} (write {{{{ and }}}} for literal braces)"
    known = ", ".join("{" + p + "}" for p in PLACEHOLDERS)
    for _, name, spec, conversion in parts:
        if name is None:
            continue
        if name not in PLACEHOLDERS:
            close = difflib.get_close_matches(name, PLACEHOLDERS, n=1, cutoff=0.6)
            hint = f" (did you mean {{{close[0]}}}?)" if close else ""
            return f"unknown placeholder {{{name}}}{hint}: use {known} ({{{{ and }}}} for literal braces)"
        if spec and "{" in spec:
            return f"placeholder {{{name}:{spec}}}: nested fields in a format spec are not supported"
        if conversion is not None and conversion not in "rsa":
            return f"placeholder {{{name}!{conversion}}}: unknown conversion (use !r, !s or !a)"
        try:
            _format_field(_SAMPLE[name], name, spec or "", conversion)
        except (ValueError, TypeError) as e:
            what = {"frame": "an integer", "time": "a number of seconds", "shot": "a string"}[name]
            return f"placeholder {{{name}:{spec}}}: {name} is {what}: {e}"
    return None


def fill(template: str, values: Mapping[str, object]) -> str:
    """``template`` with its placeholders filled from ``values`` (frame, time, shot)."""
    out: list[str] = []
    for literal, name, spec, conversion in _FORMATTER.parse(template):
        out.append(literal)
        if name is not None:
            out.append(_format_field(values[name], name, spec or "", conversion))
    return "".join(out)
