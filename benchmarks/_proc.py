"""Helpers of the benchmarks that time whole ``ggl`` processes: a scene copy in a temp folder
whose relative asset paths still resolve, and one timed ``ggl`` run."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]


def write_scene(tmp: Path, name: str, data: dict) -> Path:
    """``data`` written to ``tmp/scenes/<name>``, with ``tmp/assets`` linking the repository's
    ``assets/`` (so ``../assets/...`` resolves as it does from ``scenes/``)."""
    (tmp / "scenes").mkdir(exist_ok=True)
    if not (tmp / "assets").exists():
        (tmp / "assets").symlink_to(ROOT / "assets")
    path = tmp / "scenes" / name
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def ggl(*args, cwd: Path) -> float:
    """Run ``ggl ARGS`` (the installed executable beside this Python, else its entry module) in
    ``cwd``; the wall time in seconds. A failure stops the benchmark with ggl's message."""
    exe = Path(sys.executable).with_name("ggl")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "ggl_cli.cli.entry"]
    t = time.perf_counter()
    r = subprocess.run(cmd + [str(a) for a in args], cwd=cwd, capture_output=True, text=True)
    seconds = time.perf_counter() - t
    if r.returncode != 0:
        raise SystemExit(f"ggl {' '.join(map(str, args))} failed ({r.returncode}): {r.stderr}")
    return seconds
