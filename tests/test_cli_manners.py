"""The command line's own manners: ``ggl --version`` and ``--help`` that shows switches as
flags (not as options taking a ``<bool>`` value)."""

from __future__ import annotations

import os
import re
import subprocess
import sys

import pytest

import ggl_cli


def ggl(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "COLUMNS": "120", "TERM": "dumb"}
    return subprocess.run([sys.executable, "-m", "ggl_cli.cli.entry", *args], capture_output=True, text=True,
                          env=env, timeout=60)


@pytest.mark.parametrize("args", [["--version"], ["-V"], ["--debug", "--version"]])
def test_version(args):
    r = ggl(*args)
    assert (r.returncode, r.stdout, r.stderr) == (0, f"ggl {ggl_cli.__version__}\n", "")


def test_the_version_is_the_package_metadata():
    from importlib import metadata
    assert metadata.version("ggl") == ggl_cli.__version__


@pytest.mark.parametrize("command", ["", "render", "check", "watch", "test", "diff", "doctor", "cache info"])
def test_help_shows_flags_as_flags(command):
    r = ggl(*command.split(), "--help")
    assert r.returncode == 0, r.stderr
    assert "<bool>" not in r.stdout
    assert "--help" in r.stdout


def test_value_options_still_show_their_values():
    out = ggl("render", "--help").stdout
    row = next(line for line in out.splitlines() if "--stats" in line)
    assert re.search(r"--stats\s+print uploads", row), row              # no type column for a flag
    assert re.search(r"--jobs\s+-j\s+<int range>", out)
    assert "A:B" in out and "WxH" in out
