"""``ggl doctor``: print what :func:`ggl_cli.doctor.diagnose` found, as text or JSON."""

from __future__ import annotations

import json
from typing import Any

import typer

from ..doctor import BACKENDS, PROBE_TIMEOUT_S, short_error


def _print_report(d: dict[str, Any]) -> None:
    v = d["versions"]
    typer.echo("ggl doctor: " + ", ".join(f"{k} {val}" for k, val in v.items() if val))
    typer.echo("libraries: " + ", ".join(f"{n} {'found' if ok else 'MISSING'}"
                                          for n, ok in d["libraries"].items()))
    for b, p in d["backends"].items():
        tag = " (used by ggl)" if b == d["selected"] else ""
        if "error" in p:
            state = "not tried" if p.get("skipped") else "FAILED"
            typer.echo(f"\nbackend {b.upper()}{tag}: {state}: {short_error(p['error'])}")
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
    backend: str | None = typer.Option(None, "--backend", help="probe only this backend (egl or x11)"),
    timeout: float = typer.Option(PROBE_TIMEOUT_S, "--timeout", min=1.0,
                                  help="seconds one backend probe may take"),
) -> None:
    """Check which OpenGL backends work and what to install when none does (exit 3)."""
    from ..errors import OptionError
    from .common import fail
    if backend is not None and backend.lower() not in BACKENDS:
        raise fail(OptionError(f"--backend must be one of {', '.join(BACKENDS)} (got {backend!r})"))
    from ..doctor import diagnose
    try:
        d = diagnose((backend.lower(),) if backend else BACKENDS, timeout,
                     backend.lower() if backend else None)
    except Exception as exc:
        raise fail(exc) from None
    if as_json:
        typer.echo(json.dumps(d, indent=2))
    else:
        _print_report(d)
    raise typer.Exit(d["exit_code"])
