"""The emitter values: the plain emitter's defaults and the two presets of the thesis.

A system's value for a key is the one its scene entry gives, else its preset's, else
:data:`DEFAULTS`'s. The "Particles" table of docs/particles.md is checked against these dictionaries
(tests/test_particles.py), so they are the one place the values live.
"""

from __future__ import annotations

from typing import Any

#: The plain emitter (no ``preset``): a white fountain from a point, like a new Unity or
#: Godot particle system: one second of life, 1 unit/s up a 25 degree cone, alpha-blended,
#: starting empty at time 0 (``prewarm: 0``). ``rate`` None is ``count / lifetime``.
DEFAULTS: dict[str, Any] = {
    "rate": None,
    "lifetime": 1.0,
    "speed": 1.0,
    "spread": 25.0,
    "direction": (0.0, 1.0, 0.0),
    "gravity": 0.0,
    "shape": {"type": "point"},
    "swirl": 0.0,
    "jitter": 0.0,
    "jitter_frequency": 0.5,
    "size": 0.1,
    "size_end": None,                 # None: size
    "color": (1.0, 1.0, 1.0),
    "color_end": None,                # None: color
    "opacity": 1.0,
    "fade_in": 0.0,
    "fade_out": 0.0,
    "blend": "alpha",
    "texture": None,
    "prewarm": 0.0,
}

PRESETS: dict[str, dict[str, Any]] = {
    # Figure 4-34: particles leave three points of a small ring, rise (spreading a little: a
    # 3 degree cone) and turn about +Y as they rise: three spiral arms about the axis, pale
    # blue at the bottom to violet at the top, additive.
    "vortex": {
        "lifetime": 4.0,
        "speed": [0.8, 0.85],
        "spread": 3.0,
        "shape": {"type": "ring", "radius": 0.5, "arms": 3},
        "swirl": 80.0,
        "size": 0.06,
        "size_end": 0.12,
        "color": (0.25, 0.55, 1.0),
        "color_end": (0.55, 0.15, 0.9),
        "opacity": 0.9,
        "fade_in": 0.1,
        "fade_out": 0.3,
        "blend": "additive",
        "prewarm": "steady",
    },
    # Figure 4-35: small warm points appear anywhere in a wide, low box, drift slowly upward
    # with a sideways wobble, and fade out.
    "fireflies": {
        "lifetime": 5.0,
        "speed": [0.1, 0.3],
        "spread": 15.0,
        "shape": {"type": "box", "size": (6.0, 1.0, 6.0)},
        "jitter": 0.25,
        "jitter_frequency": 0.4,
        "size": 0.08,
        "size_end": 0.05,
        "color": (1.0, 0.75, 0.25),
        "color_end": (1.0, 0.4, 0.08),
        "opacity": 1.0,
        "fade_in": 0.25,
        "fade_out": 0.5,
        "blend": "additive",
        "prewarm": "steady",
    },
}

#: The docs table's rows (docs/particles.md), in this order.
TABLE_KEYS = ("rate", "lifetime", "speed", "spread", "direction", "gravity", "shape", "swirl", "jitter",
              "jitter_frequency", "size", "size_end", "color", "color_end", "opacity", "fade_in", "fade_out",
              "blend", "texture", "prewarm")


#: What a None default means, as the table says it.
NONE_MEANS = {"rate": "count / lifetime", "size_end": "size", "color_end": "color", "texture": "a soft round dot"}


def _cell(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_cell(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_cell(v) for v in value) + "]"
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return str(value)


def preset_table() -> str:
    """The emitter values as the markdown table of docs/particles.md (key, plain emitter, each preset);
    a preset's empty cell is the plain emitter's value."""
    names = tuple(PRESETS)
    lines = ["| key | plain emitter | " + " | ".join(f"`{n}`" for n in names) + " |",
             "|---|---|" + "---|" * len(names)]
    for key in TABLE_KEYS:
        plain = DEFAULTS[key]
        cells = [f"`{_cell(plain)}`" if plain is not None else NONE_MEANS[key]]
        cells += [f"`{_cell(PRESETS[n][key])}`" if key in PRESETS[n] else "" for n in names]
        lines.append(f"| `{key}` | " + " | ".join(cells) + " |")
    return "\n".join(lines)
