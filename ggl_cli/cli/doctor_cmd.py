"""``ggl doctor``: can this machine render, and if not, what is the fix.

Owns the environment diagnosis: each OpenGL backend (EGL, then X11/GLX) is probed in its own
subprocess, because a broken driver can crash the process that loads it. A probe creates a
context the way ggl does (:func:`ggl_cli.gpu.context.create_context`), reads the renderer,
GL version and limits (max samples, max texture size, anisotropy), checks the features ggl
needs (GL 3.3 core, float render targets, MSAA resolve) and renders a tiny scene end to end.
Every problem is printed with its fix (an apt-get or pip command, or a scene setting).

Exit 0 when the backend ggl uses (EGL, or ``$GGL_GL_BACKEND``) works, 3 when it does not
(the message says whether another backend would). Nothing here runs at import time.
"""

from __future__ import annotations

import json
import os
import sys
from typing import Any, Optional

import typer

BACKENDS = ("egl", "x11")
PROBE_TIMEOUT_S = 60.0
MESA_FIX = "apt-get install -y libegl1 libgl1 libgles2 libegl-mesa0 libgl1-mesa-dri"
XVFB_FIX = "apt-get install -y xvfb, then run ggl under xvfb-run -a (and export GGL_GL_BACKEND=x11)"

_TEST_SCENE = """\
ggl: 1
output: {width: 32, height: 24, samples: SAMPLES, background: [0, 0, 0]}
camera: {position: [0, 0, 3], fov: 40}
lights:
  - {type: point, position: [1, 1, 2]}
materials:
  m: {diffuse: [0.8, 0.4, 0.2], specular: [1, 1, 1], shininess: 32}
objects:
  - {mesh: sphere, material: m}
"""


# -- the probe (runs in a child process) -------------------------------------------------

def _check(fn) -> dict[str, Any]:
    try:
        detail = fn()
        return {"ok": True, "detail": detail or ""}
    except Exception as exc:  # noqa: BLE001 - every failure is a finding
        return {"ok": False, "detail": f"{type(exc).__name__}: {str(exc).strip().splitlines()[0] if str(exc).strip() else ''}"}


def probe(backend: str) -> dict[str, Any]:
    """Everything doctor wants to know about one backend, in this process (may crash)."""
    import time

    import numpy as np

    from ..errors import GglError
    from ..gpu.context import REQUIRED_GL, create_context, gpu_info

    out: dict[str, Any] = {"backend": backend, "ok": False}
    try:
        ctx = create_context(backend)
    except GglError as exc:
        out["error"] = exc.format()
        return out
    except Exception as exc:  # noqa: BLE001
        out["error"] = f"{type(exc).__name__}: {exc}"
        return out
    try:
        info = gpu_info(ctx, backend)
        exts = set(ctx.extensions)
        out.update(renderer=info.renderer, version=info.version, vendor=info.vendor,
                   version_code=int(ctx.version_code), max_samples=info.max_samples,
                   max_texture_size=info.max_texture_size, max_anisotropy=info.max_anisotropy,
                   anisotropy_extension=bool(exts & {"GL_ARB_texture_filter_anisotropic",
                                                     "GL_EXT_texture_filter_anisotropic"}),
                   extension_count=len(exts))
        checks: dict[str, dict[str, Any]] = {}

        def core33():
            if ctx.version_code < REQUIRED_GL:
                raise RuntimeError(f"GL {ctx.version_code / 100:.1f} < 3.3")
            return f"GL {ctx.version_code // 100}.{ctx.version_code % 100 // 10}"

        def float_target():
            tex = ctx.texture((4, 4), 4, dtype="f4")
            fbo = ctx.framebuffer(color_attachments=[tex])
            try:
                fbo.use()
                fbo.clear(2.5, -1.0, 0.25, 1.0)
                px = np.frombuffer(fbo.read(components=4, dtype="f4"), np.float32)
                if not np.allclose(px[:4], [2.5, -1.0, 0.25, 1.0]):
                    raise RuntimeError(f"values are clamped: read {px[:4].tolist()}")
            finally:
                fbo.release()
                tex.release()
            return "RGBA32F keeps values outside 0..1"

        def msaa():
            n = min(4, int(ctx.max_samples))
            if n < 2:
                raise RuntimeError(f"max samples is {ctx.max_samples}")
            rb = ctx.renderbuffer((4, 4), 4, samples=n, dtype="f4")
            depth = ctx.depth_renderbuffer((4, 4), samples=n)
            src = ctx.framebuffer(color_attachments=[rb], depth_attachment=depth)
            tex = ctx.texture((4, 4), 4, dtype="f4")
            dst = ctx.framebuffer(color_attachments=[tex])
            try:
                src.use()
                src.clear(0.5, 0.25, 0.125, 1.0)
                ctx.copy_framebuffer(dst, src)
                px = np.frombuffer(dst.read(components=4, dtype="f4"), np.float32)
                if not np.allclose(px[:4], [0.5, 0.25, 0.125, 1.0]):
                    raise RuntimeError(f"resolve read {px[:4].tolist()}")
            finally:
                for o in (dst, tex, src, depth, rb):
                    o.release()
            return f"{n}x float target resolves"

        checks["gl33_core"] = _check(core33)
        checks["float_targets"] = _check(float_target)
        checks["msaa"] = _check(msaa)
        ctx.release()
        ctx = None

        def render():
            import tempfile
            from pathlib import Path

            from ..pipeline import Renderer
            samples = 4 if info.max_samples >= 4 else 1
            with tempfile.TemporaryDirectory(prefix="ggl-doctor-") as tmp:
                scene = Path(tmp) / "doctor.yaml"
                scene.write_text(_TEST_SCENE.replace("SAMPLES", str(samples)), encoding="utf-8")
                t0 = time.perf_counter()
                with Renderer(backend=backend, use_cache=False) as r:
                    px = r.render(scene).pixels
                ms = (time.perf_counter() - t0) * 1000
            if px.shape != (24, 32, 3) or int(px.max()) == 0 or int(px[0, 0].max()) != 0:
                raise RuntimeError("the test image is wrong (blank or not cleared)")
            return f"32x24, {samples} samples, {ms:.0f} ms"

        checks["render"] = _check(render)
        out["checks"] = checks
        out["ok"] = all(c["ok"] for c in checks.values())
    finally:
        if ctx is not None:
            ctx.release()
    return out


def _probe_main(backend: str) -> None:
    """Entry of the child process: print the probe as one JSON line."""
    try:
        result = probe(backend)
    except Exception as exc:  # noqa: BLE001
        result = {"backend": backend, "ok": False, "error": f"{type(exc).__name__}: {exc}"}
    sys.stdout.write("GGL-DOCTOR " + json.dumps(result) + "\n")
    sys.stdout.flush()


# -- the parent side -----------------------------------------------------------------------

def run_probe(backend: str, timeout: float = PROBE_TIMEOUT_S) -> dict[str, Any]:
    """Probe ``backend`` in a child process; a crash or hang becomes a finding."""
    import subprocess
    if backend == "x11" and not os.environ.get("DISPLAY"):
        return {"backend": backend, "ok": False, "skipped": True,
                "error": "DISPLAY is not set (X11/GLX needs an X server)"}
    code = f"from ggl_cli.cli.doctor_cmd import _probe_main; _probe_main({backend!r})"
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


def _short_error(text: str) -> str:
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

    from .. import __version__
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
            err = _short_error(p["error"])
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


def _print_report(d: dict[str, Any]) -> None:
    v = d["versions"]
    typer.echo("ggl doctor: " + ", ".join(f"{k} {val}" for k, val in v.items() if val))
    typer.echo("libraries: " + ", ".join(f"{n} {'found' if ok else 'MISSING'}"
                                          for n, ok in d["libraries"].items()))
    for b, p in d["backends"].items():
        tag = " (used by ggl)" if b == d["selected"] else ""
        if "error" in p:
            state = "not tried" if p.get("skipped") else "FAILED"
            typer.echo(f"\nbackend {b.upper()}{tag}: {state}: {_short_error(p['error'])}")
            continue
        typer.echo(f"\nbackend {b.upper()}{tag}: {'ok' if p['ok'] else 'PROBLEMS'}")
        rows = [("renderer", p["renderer"]), ("GL version", p["version"]), ("vendor", p["vendor"]),
                ("max samples", p["max_samples"]), ("max texture size", p["max_texture_size"]),
                ("anisotropy", f"{p['max_anisotropy']:g}x" if p.get("anisotropy_extension")
                 else "unavailable")]
        for k, val in rows:
            typer.echo(f"  {k:<17} {val}")
        names = {"gl33_core": "GL 3.3 core", "float_targets": "float targets",
                 "msaa": "MSAA", "render": "test render"}
        for name, c in p.get("checks", {}).items():
            typer.echo(f"  {names[name]:<17} {'ok' if c['ok'] else 'FAILED'}"
                       + (f" ({c['detail']})" if c["detail"] else ""))
    if d["problems"]:
        typer.echo("\nproblems:")
        for pr in d["problems"]:
            typer.echo(f"  [{pr['severity']}] {pr['problem']}")
            typer.echo(f"      fix: {pr['fix']}")
    typer.echo("\n" + (f"ggl can render through {d['selected'].upper()}." if d["ok"] else
                       f"ggl cannot render: {d['selected'].upper()} does not work (exit 3)."))


def doctor(
    as_json: bool = typer.Option(False, "--json", help="print the findings as JSON"),
    backend: Optional[str] = typer.Option(None, "--backend", help="probe only this backend (egl or x11)"),
    timeout: float = typer.Option(PROBE_TIMEOUT_S, "--timeout", min=1.0,
                                  help="seconds one backend probe may take"),
) -> None:
    """Check which OpenGL backends work and what to install when none does (exit 3)."""
    from ..errors import OptionError
    from .main import fail
    if backend is not None and backend.lower() not in BACKENDS:
        raise fail(OptionError(f"--backend must be one of {', '.join(BACKENDS)} (got {backend!r})"))
    try:
        d = diagnose((backend.lower(),) if backend else BACKENDS, timeout,
                     backend.lower() if backend else None)
    except Exception as exc:  # noqa: BLE001
        raise fail(exc)
    if as_json:
        typer.echo(json.dumps(d, indent=2))
    else:
        _print_report(d)
    raise typer.Exit(d["exit_code"])
