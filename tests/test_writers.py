"""Atomic writes: a failed or terminated write leaves neither a partial file nor a temp file."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from ggl_cli.writers.atomic import atomic_file, write_bytes_atomic
from ggl_cli.writers.image import write_image


def test_failure_inside_the_write_keeps_the_old_file(tmp_path):
    target = tmp_path / "out.png"
    target.write_bytes(b"old")
    with pytest.raises(RuntimeError), atomic_file(target) as fh:
        fh.write(b"half")
        raise RuntimeError("boom")
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.png"]


def test_sigterm_during_a_write_leaves_nothing(tmp_path):
    target = tmp_path / "frame.png"
    code = (
        "import os, signal, sys\n"
        "from ggl_cli.cli.main import exit_on_sigterm\n"
        "from ggl_cli.writers.atomic import atomic_file\n"
        "exit_on_sigterm()\n"
        "with atomic_file(sys.argv[1]) as fh:\n"
        "    fh.write(b'x' * 1000)\n"
        "    os.kill(os.getpid(), signal.SIGTERM)\n"
        "    fh.write(b'never')\n")
    proc = subprocess.run([sys.executable, "-c", code, str(target)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 143, proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_written_images_get_normal_permissions(tmp_path):
    p = write_image(tmp_path / "a.png", np.zeros((4, 4, 3), np.uint8))
    umask = os.umask(0)
    os.umask(umask)
    assert p.stat().st_mode & 0o777 == 0o666 & ~umask
    assert write_bytes_atomic(tmp_path / "b.bin", b"abc").read_bytes() == b"abc"
