"""The example notebook ``docs/notebook.ipynb`` runs: its code cells, in order, in one
namespace (IPython's ``display`` replaced by a recorder when IPython is not installed), and
what it shows is what it says: a scene built in code, a 3x3 sweep grid whose tiles differ, and
an animated GIF of every frame of the clip."""

from __future__ import annotations

import io
import json
import sys
import types
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK = ROOT / "docs" / "notebook.ipynb"


def code_cells() -> list[str]:
    nb = json.loads(NOTEBOOK.read_text(encoding="utf-8"))
    assert nb["nbformat"] == 4
    return ["".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "code"]


def test_the_notebook_is_saved_without_outputs():
    nb = json.loads(NOTEBOOK.read_text(encoding="utf-8"))
    assert all(c.get("outputs", []) == [] for c in nb["cells"] if c["cell_type"] == "code")


@pytest.mark.gpu
def test_the_notebook_runs(monkeypatch, tmp_path):
    shown: list = []

    class FakeImage:
        def __init__(self, data: bytes):
            self.data = data

    display_mod = types.ModuleType("IPython.display")
    display_mod.display = shown.append                  # type: ignore[attr-defined]
    display_mod.Image = FakeImage                       # type: ignore[attr-defined]
    ipython = types.ModuleType("IPython")
    ipython.display = display_mod                       # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "IPython", ipython)
    monkeypatch.setitem(sys.modules, "IPython.display", display_mod)
    monkeypatch.chdir(tmp_path)                          # built-in meshes only: runs from any folder
    ns: dict = {}
    for i, cell in enumerate(code_cells()):
        exec(compile(cell, f"notebook cell {i}", "exec"), ns)

    result = ns["result"]                                # cell 1 ends with the result: shown by Jupyter
    assert result._repr_png_().startswith(b"\x89PNG")
    assert result.pixels.shape == (270, 480, 3) and result.pixels.std() > 10
    grid = ns["grid"]
    assert grid.shape == (3 * 135, 3 * 240, 3)
    tiles = [grid[r * 135:(r + 1) * 135, c * 240:(c + 1) * 240] for r in range(3) for c in range(3)]
    assert all(not np.array_equal(a, b) for i, a in enumerate(tiles) for b in tiles[i + 1:])
    assert isinstance(shown[0], Image.Image) and np.array_equal(np.asarray(shown[0]), grid)
    gif = shown[1].data
    with Image.open(io.BytesIO(gif)) as im:
        assert im.format == "GIF" and im.n_frames == 24 and im.size == (240, 135)
    assert ns["renderer"]._renderer is None              # the last cell closed it
