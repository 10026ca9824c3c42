"""The ``ggl`` entry point's fast path for a plain ``ggl render``: it recognises only what it
can run exactly as the typer command does, never loads typer, and gives the same exit code,
messages and output bytes as the full command line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from ggl_cli.cli.entry import parse_fast_render

SCENE = """ggl: 1
output: {width: 48, height: 32, samples: 1}
camera: {position: [0, 1, 4]}
lights: [{type: directional, direction: [-1, -1, -1]}]
objects: [{mesh: cube}]
"""


@pytest.mark.parametrize("argv, expected", [
    (["render", "s.yaml"], {"scene": "s.yaml", "output": None}),
    (["render", "s.yaml", "-o", "o.png"], {"scene": "s.yaml", "output": "o.png"}),
    (["render", "-o", "o.png", "s.yaml", "--stats", "--strict", "--no-cache"],
     {"scene": "s.yaml", "output": "o.png", "stats": True, "strict": True, "no_cache": True}),
    (["render", "s.yaml", "--output=o.png", "--debug"], {"scene": "s.yaml", "output": "o.png", "debug": True}),
    (["--debug", "render", "s.yaml"], {"scene": "s.yaml", "debug": True}),
])
def test_plain_renders_take_the_fast_path(argv, expected):
    opts = parse_fast_render(argv)
    assert opts is not None
    defaults = {"stats": False, "strict": False, "no_cache": False, "debug": False, "output": None}
    assert opts == {**defaults, **expected}


@pytest.mark.parametrize("argv", [
    [], ["check", "s.yaml"], ["render"], ["render", "--help"], ["render", "a.yaml", "b.yaml", "--out-dir", "d"],
    ["render", "a.yaml", "b.yaml"], ["render", "s.yaml", "-o"], ["render", "s.yaml", "-o", "--stats"],
    ["render", "s.yaml", "-o", "a.png", "-o", "b.png"], ["render", "s.yaml", "-j", "2"],
    ["render", "s.yaml", "--", "x"], ["render", "-"], ["render", "s.yaml", "--output="],
    ["render", "s.yaml", "-oa.png"],
    ["--version"], ["render", "s.yaml", "--stat"],
])
def test_everything_else_goes_to_typer(argv):
    assert parse_fast_render(argv) is None


def _run(module: str, args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", module, *args], capture_output=True, text=True, cwd=cwd,
                          timeout=120)


@pytest.mark.parametrize("case", ["good", "stats", "bad_scene", "missing", "bad_output", "output_eq"])
def test_fast_path_matches_the_typer_command(tmp_path, case):
    (tmp_path / "s.yaml").write_text(SCENE)
    (tmp_path / "bad.yaml").write_text(SCENE.replace("mesh: cube", "mesh: cub"))
    args = {"good": ["render", "s.yaml", "-o", "OUT.png"],
            "stats": ["render", "s.yaml", "-o", "OUT.png", "--stats"],
            "bad_scene": ["render", "bad.yaml", "-o", "OUT.png"],
            "missing": ["render", "nope.yaml", "-o", "OUT.png"],
            "bad_output": ["render", "s.yaml", "-o", "OUT.bmp"],
            "output_eq": ["render", "s.yaml", "--output=OUT.png"]}[case]
    assert parse_fast_render(args) is not None
    results = {}
    for module in ("ggl_cli.cli.entry", "ggl_cli.cli.main"):
        out = "OUT.bmp" if case == "bad_output" else "OUT.png"
        proc = _run(module, args, tmp_path)
        produced = tmp_path / out
        data = produced.read_bytes() if produced.exists() else None
        if produced.exists():
            produced.unlink()
        stderr = "\n".join(ln for ln in proc.stderr.splitlines() if not ln.startswith("time "))
        results[module] = (proc.returncode, stderr, proc.stdout, data)
    fast, full = results["ggl_cli.cli.entry"], results["ggl_cli.cli.main"]
    assert fast == full
    assert fast[0] == (0 if case in ("good", "stats", "output_eq") else 2)


def test_the_fast_path_never_loads_typer(tmp_path):
    (tmp_path / "s.yaml").write_text(SCENE)
    code = ("import sys\n"
            "sys.argv = ['ggl', 'render', 's.yaml', '-o', 'o.png']\n"
            "from ggl_cli.cli import entry\n"
            "try:\n    entry.main()\n"
            "except SystemExit as e:\n    print(e.code, 'typer' in sys.modules, 'click' in sys.modules)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert proc.stdout.split() == ["0", "False", "False"], proc.stderr
    assert (tmp_path / "o.png").exists()


def test_the_fast_path_writes_the_committed_golden_byte_for_byte(tmp_path):
    """What the Quick start promises: ``ggl render scenes/showcase.yaml`` (fast path, GL context
    started on a thread) writes exactly tests/goldens/showcase.png, metadata included."""
    root = Path(__file__).resolve().parents[1]
    out = tmp_path / "showcase.png"
    proc = _run("ggl_cli.cli.entry", ["render", str(root / "scenes" / "showcase.yaml"), "-o", str(out)], tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert out.read_bytes() == (root / "tests" / "goldens" / "showcase.png").read_bytes()
