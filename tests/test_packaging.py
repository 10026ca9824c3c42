"""A plain (non-editable) wheel carries the shaders and the schema and renders from them."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_wheel_ships_shaders_and_schema(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                           "-w", str(tmp_path), str(ROOT)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    wheel = next(tmp_path.glob("ggl-*.whl"))
    names = set(zipfile.ZipFile(wheel).namelist())
    for shader in (ROOT / "shaders").rglob("*.*"):
        assert f"ggl_cli/_data/shaders/{shader.relative_to(ROOT / 'shaders').as_posix()}" in names
    assert "ggl_cli/_data/schemas/scene.schema.json" in names
    assert any(n.endswith("entry_points.txt") for n in names)
    # the installed layout is found first
    unpacked = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(unpacked)
    code = ("import sys; sys.path.insert(0, sys.argv[1]); from ggl_cli.resources_path import data_dir; "
            "print(data_dir('shaders'))")
    out = subprocess.run([sys.executable, "-c", code, str(unpacked)], capture_output=True, text=True,
                         cwd=tmp_path, timeout=60)
    assert out.stdout.strip() == str(unpacked / "ggl_cli" / "_data" / "shaders"), out.stderr
