"""Render docs/tone_mapping.png: one scene through the four tone-mapping operators, side by side.

A bright studio (the asset script's ``assets/hdr/studio.hdr`` at intensity 2.5, so the highlights
go far past 1.0) lights a row of spheres: a gold metal, a red plastic, a white matte one, and
an emissive one at strength 2.5. Each panel is ``ggl render`` of that scene with one
``output.tone_mapping``, labelled below. Run: ``.venv/bin/python docs/make_tone_mapping.py``.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml
from PIL import Image, ImageDraw, ImageFont

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ggl_cli.pipeline import Renderer  # noqa: E402

MODES = ("none", "pbr_neutral", "aces", "agx")


def scene(mode: str) -> dict:
    mats = {"gold": {"base_color": [1.0, 0.71, 0.29], "metallic": 1, "roughness": 0.25},
            "red": {"base_color": [0.8, 0.05, 0.03], "roughness": 0.35},
            "white": {"base_color": [0.9, 0.9, 0.9], "roughness": 0.9},
            "glow": {"base_color": [0.1, 0.1, 0.1], "emissive": [0.2, 0.6, 1.0], "emissive_strength": 2.5}}
    objs = [{"name": n, "mesh": "sphere", "material": n, "shading": "pbr", "position": [(i - 1.5) * 1.15, 0, 0]}
            for i, n in enumerate(mats)]
    return {"ggl": 1, "output": {"width": 480, "height": 128, "samples": 4, "tone_mapping": mode},
            "camera": {"type": "orthographic", "position": [0, 0.4, 6], "target": [0, 0, 0], "ortho_height": 1.35},
            "environment": {"source": str(ROOT / "assets" / "hdr" / "studio.hdr"), "intensity": 2.5,
                            "background": True},
            "materials": mats, "objects": objs}


def main() -> None:
    panels = []
    with tempfile.TemporaryDirectory() as tmp, Renderer() as r:
        for mode in MODES:
            path = Path(tmp) / f"{mode}.yaml"
            path.write_text(yaml.safe_dump(scene(mode)), encoding="utf-8")
            panels.append(r.render(path).pixels)
    label = 22
    out = Image.new("RGB", (panels[0].shape[1], (panels[0].shape[0] + label) * len(panels)), (24, 24, 24))
    draw = ImageDraw.Draw(out)
    font = ImageFont.load_default(size=14)
    for i, (mode, px) in enumerate(zip(MODES, panels)):
        y = i * (px.shape[0] + label)
        out.paste(Image.fromarray(np.ascontiguousarray(px)), (0, y))
        draw.text((6, y + px.shape[0] + 3), f"tone_mapping: {mode}", fill=(230, 230, 230), font=font)
    out.save(ROOT / "docs" / "tone_mapping.png", optimize=True)
    print("wrote docs/tone_mapping.png")


if __name__ == "__main__":
    main()
