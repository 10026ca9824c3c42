"""The environment diagnosis behind ``ggl doctor``: probe each OpenGL backend (EGL, then
X11/GLX) in its own child process (:mod:`ggl_cli.gpu.probe`), and turn the findings into
problems, each with its fix (an apt-get or pip command, or a scene setting).

:func:`diagnose` returns plain data; the CLI prints it. Exit code 0 when the backend ggl
uses (EGL, or ``$GGL_GL_BACKEND``) works, 3 when it does not.
"""

from __future__ import annotations

import json
import os
import sys
from typing import Any

BACKENDS = ("egl", "x11")
PROBE_TIMEOUT_S = 60.0
MESA_FIX = "apt-get install -y libegl1 libgl1 libgles2 libegl-mesa0 libgl1-mesa-dri"
XVFB_FIX = "apt-get install -y xvfb, then run ggl under xvfb-run -a (and export GGL_GL_BACKEND=x11)"



def run_probe(backend: str, timeout: float = PROBE_TIMEOUT_S) -> dict[str, Any]:
    """Probe ``backend`` in a child process; a crash or hang becomes a finding."""
    import subprocess
    if backend == "x11" and not os.environ.get("DISPLAY"):
        return {"backend": backend, "ok": False, "skipped": True,
                "error": "DISPLAY is not set (X11/GLX needs an X server)"}
    code = f"from ggl_cli.gpu.probe import probe_main; probe_main({backend!r})"
    env = dict(os.environ)
    env.pop("GGL_GL_BACKEND", None)
    try:
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                              timeout=timeout, env=env)
    except subprocess.TimeoutExpired:
        return {"backend": backend, "ok": False, "error": f"the probe hung for {timeout:.0f} s"}
    for line in proc.stdout.splitlines():
        if line.startswith("GGL-DOCTOR "):
            return json.loads(line[len("GGL-DOCTOR "):])
    tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
    how = (f"was killed by signal {-proc.returncode}" if proc.returncode < 0
           else f"exited with status {proc.returncode}")
    return {"backend": backend, "ok": False, "crashed": True,
            "error": f"the probe process {how}" + (": " + " | ".join(tail) if tail else "")}


def short_error(text: str) -> str:
    """The first line of an error without ggl's prefix and install hint (fixes are listed apart)."""
    line = (text.strip().splitlines() or [""])[0]
    if line.startswith("ggl: "):
        line = line[5:]
    return line.split("; install Mesa")[0]


def _libraries() -> dict[str, bool]:
    import ctypes.util
    return {f"lib{n}": ctypes.util.find_library(n) is not None for n in ("EGL", "GL", "X11")}


def _versions() -> dict[str, str]:
    from importlib import metadata

    from ._version import __version__
    out = {"python": sys.version.split()[0], "ggl": __version__}
    for dist in ("moderngl", "glcontext", "numpy", "Pillow", "flip-evaluator"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = ""
    return out


def diagnose(backends=BACKENDS, timeout: float = PROBE_TIMEOUT_S,
             selected: str | None = None) -> dict[str, Any]:
    """Probe every backend and turn findings into problems with fixes (the doctor's report).

    ``selected`` is the backend the exit code is about: by default the one ggl uses
    (``$GGL_GL_BACKEND``, else EGL)."""
    selected = (selected or os.environ.get("GGL_GL_BACKEND") or "egl").lower()
    libs = _libraries()
    probes = {b: run_probe(b, timeout) for b in backends}
    if selected not in probes:
        probes[selected] = run_probe(selected, timeout)
    problems: list[dict[str, str]] = []

    def problem(text: str, fix: str, severity: str = "error") -> None:
        problems.append({"severity": severity, "problem": text, "fix": fix})

    for b, p in probes.items():
        is_sel = b == selected
        sev = "error" if is_sel else "note"
        if p.get("skipped"):
            if is_sel:
                problem(f"{b.upper()}: {p['error']}", XVFB_FIX)
            continue
        if "error" in p:
            missing = [n for n, ok in libs.items() if not ok and (n != "libX11" or b == "x11")
                       and (n != "libEGL" or b == "egl")]
            err = short_error(p["error"])
            if missing:
                fix = MESA_FIX + (" libx11-6" if "libX11" in missing else "")
            elif "permission" in err.lower() or "/dev/dri" in err:
                fix = ("let this user open the GPU: sudo usermod -aG render,video $USER (log in again), "
                       "or use the software renderer: export LIBGL_ALWAYS_SOFTWARE=1")
            elif p.get("crashed"):
                fix = ("the GL driver crashed: update it, or use Mesa's software renderer: "
                       f"{MESA_FIX}; export LIBGL_ALWAYS_SOFTWARE=1")
            else:
                fix = MESA_FIX + "; for software rendering also export LIBGL_ALWAYS_SOFTWARE=1"
            problem(f"{b.upper()} does not work: {err}", fix, sev)
            continue
        for name, c in p.get("checks", {}).items():
            if c["ok"]:
                continue
            label = {"gl33_core": "OpenGL 3.3 core", "float_targets": "float render targets",
                     "msaa": "multisampling (MSAA)", "render": "the test render"}[name]
            fix = {"msaa": "set output.samples: 1 in scenes, or use a driver with MSAA "
                           f"(Mesa llvmpipe has it: {MESA_FIX})"}.get(
                name, f"use Mesa 20 or newer ({MESA_FIX}); export LIBGL_ALWAYS_SOFTWARE=1 "
                      "for llvmpipe")
            problem(f"{b.upper()}: {label} failed: {c['detail']}", fix,
                    sev if name != "msaa" else ("warning" if is_sel else "note"))
        ms = int(p.get("max_samples", 0) or 0)
        if is_sel and 1 < ms < 4:
            problem(f"{b.upper()}: at most {ms} MSAA samples; scenes with the default "
                    f"output.samples: 4 fail", f"set output.samples: {ms} (or 1) in scenes", "warning")
        if is_sel and not p.get("anisotropy_extension", True):
            problem(f"{b.upper()}: no anisotropic filtering; textures at grazing angles look "
                    "blurrier than on other machines", "none needed (trilinear filtering is used)",
                    "note")
    sel = probes[selected]
    others = [b for b, p in probes.items() if b != selected and p.get("ok")]
    if not sel.get("ok") and others:
        problem(f"ggl uses {selected.upper()}, which does not work, but {others[0].upper()} does",
                f"export GGL_GL_BACKEND={others[0]}", "error")
    versions = _versions()
    if not versions.get("flip-evaluator"):
        problem("flip-evaluator is not installed: reports of ggl test leave out the FLIP metric",
                "pip install flip-evaluator", "note")
    return {"selected": selected, "ok": bool(sel.get("ok")), "backends": probes,
            "libraries": libs, "versions": versions, "problems": problems,
            "exit_code": 0 if sel.get("ok") else 3}
