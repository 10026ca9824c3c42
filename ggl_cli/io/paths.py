"""Paths written in a scene file: relative ones resolve against the scene's folder (contract);
``~`` expands and Windows ``\\`` separators are accepted."""

from __future__ import annotations

from pathlib import Path


def resolve_relative(base_dir: Path, rel: str) -> Path:
    p = Path(rel.replace("\\", "/")).expanduser()
    return p if p.is_absolute() else base_dir / p
