"""The ``ggl`` command: the typer app, its small commands (render's options, check, watch,
schema) and the registration of the commands living in their own modules (test, diff,
doctor). Only the cli layer turns typed errors into messages and exit codes
(:func:`.common.fail`): 0 success, 1 golden mismatch, 2 bad input, 3 no usable OpenGL or
an internal error.

The top of the cli package: it imports the command modules, which import
:mod:`.common` and never this module.
"""

from __future__ import annotations

import sys
from pathlib import Path

import typer

from ..errors import GglError
from .common import exit_on_sigterm, fail, print_warnings, quiet_blas, set_debug


def _flags_shown_as_flags() -> None:
    """``--help`` shows a boolean switch (``--stats``) as a flag: typer 0.2x prints ``<bool>``
    in the type column of every flag, as if it took a value. Its rich help asks each option
    for that text (``TyperOption.display_type_rich``); a flag answers nothing. A typer without
    that method is left alone."""
    from typer import core
    shown = getattr(core.TyperOption, "display_type_rich", None)
    if shown is None or getattr(shown, "_ggl_flags", False):
        return

    def display_type_rich(self, ctx):
        if getattr(self, "is_flag", False) and getattr(self, "metavar", None) is None:
            return None
        return shown(self, ctx)
    display_type_rich._ggl_flags = True           # type: ignore[attr-defined]
    core.TyperOption.display_type_rich = display_type_rich   # type: ignore[method-assign]


_flags_shown_as_flags()


def _version(value: bool) -> None:
    if value:
        from .._version import __version__
        typer.echo(f"ggl {__version__}")
        raise typer.Exit(0)


app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="ggl: render declarative YAML scenes on a headless OpenGL core.")


@app.callback()
def _root(debug: bool = typer.Option(False, "--debug", help="show tracebacks for errors"),
          version: bool = typer.Option(False, "--version", "-V", is_eager=True, callback=_version,
                                       help="print ggl's version and exit")) -> None:
    set_debug(debug)


@app.command()
def render(
    scenes: list[Path] = typer.Argument(..., help="scene files (several with --out-dir)"),
    output: str | None = typer.Option(
        None, "-o", "--output", help="output: a still (.png, .jpg); for an animated scene a folder of "
        "frames (DIR/), .mp4, .webm or .gif [default: <scene-stem>.png, or <scene-stem>/ when animated]"),
    out_dir: Path | None = typer.Option(None, "--out-dir", help="batch: write DIR/<scene-stem>.png "
                                        "(DIR/<scene-stem>/ for an animated scene)"),
    jobs: int = typer.Option(1, "--jobs", "-j", min=1, max=64,
                             help="worker processes: the scenes of a batch, or the frames of a sequence"),
    frame: int | None = typer.Option(None, "--frame", min=0, help="animated scene: the frame of a still "
                                     "(default 0)"),
    frames: str | None = typer.Option(None, "--frames", metavar="A:B",
                                      help="sequence: render frames A to B-1 (also A: and :B)"),
    resume: bool = typer.Option(False, "--resume", help="sequence into DIR/: skip the frames already complete"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="print only warnings and errors"),
    stats: bool = typer.Option(False, "--stats", help="print uploads, reuse, culling and draw counts"),
    strict: bool = typer.Option(False, "--strict", help="treat asset warnings as errors"),
    no_cache: bool = typer.Option(False, "--no-cache", help="bypass the on-disk mesh cache"),
    debug: bool = typer.Option(False, "--debug", help="show tracebacks for errors"),
    aov: str | None = typer.Option(None, "--aov", metavar="LIST", help="extra outputs beside each image: "
                                   "depth, normal, id (comma-separated): OUT.depth.png, OUT.normal.png, "
                                   "OUT.id.png + OUT.id.json"),
    shot: str | None = typer.Option(None, "--shot", help="a scene with shots: only this shot (its name, "
                                    "or its number from 1); with -o x.png its frame --frame (default 0)"),
    scheduler: str | None = typer.Option(None, "--scheduler", metavar="ADDRESS",
                                         help="render on a Dask cluster: tcp://HOST:PORT of a running "
                                         "scheduler, or local:N to start N local workers ('ggl[cluster]')"),
    shared: list[Path] = typer.Option([], "--shared", metavar="DIR", help="--scheduler: a folder every "
                                      "worker sees at the same path; files in it are read in place, not sent"),
    size: str | None = typer.Option(None, "--size", metavar="WxH", help="a model file (.glb .gltf .obj .ply "
                                    ".stl) as the scene: the image size [default: 640x480]"),
    print_scene: bool = typer.Option(False, "--print-scene", help="a model file as the scene: print the "
                                     "scene ggl uses for it (YAML to save and edit) and exit"),
) -> None:
    """Render SCENE.yaml to a PNG, an animated scene to frames or a video (or several scenes into --out-dir).

    A model file (.glb .gltf .obj .ply .stl) renders with no scene file: framed, PBR in a studio."""
    from .render_cmd import run_render
    if debug:                     # `ggl --debug render` or `ggl render --debug`
        set_debug(True)
    try:
        code = run_render(scenes, output, out_dir, jobs, stats, strict, not no_cache,
                          frame=frame, frames=frames, resume=resume, quiet=quiet,
                          aov=aov, shot=shot, scheduler=scheduler, shared=tuple(shared),
                          size=size, print_scene=print_scene)
    except GglError as exc:
        raise fail(exc) from None
    except typer.Exit:
        raise
    except KeyboardInterrupt:
        typer.echo("interrupted", err=True)
        raise typer.Exit(130) from None
    except Exception as exc:
        raise fail(exc) from None
    raise typer.Exit(code)


@app.command()
def check(
    scenes: list[Path] = typer.Argument(..., help="scene files to validate"),
    strict: bool = typer.Option(False, "--strict", help="treat asset warnings as errors"),
    no_cache: bool = typer.Option(False, "--no-cache", help="bypass the on-disk mesh cache"),
) -> None:
    """Validate scenes and the assets they reference, without a GPU."""
    from ..pipeline import check_scene
    code = 0
    for scene in scenes:
        try:
            _, warnings = check_scene(scene, strict=strict, use_cache=not no_cache)
            print_warnings(warnings)
            typer.echo(f"{scene}: ok")
        except GglError as exc:
            fail(exc)
            code = max(code, exc.exit_code)
        except Exception as exc:
            fail(exc)
            code = 3
    raise typer.Exit(code)


@app.command()
def watch(
    scene: Path = typer.Argument(..., help="scene file, or a folder: a gallery of its *.yaml scenes"),
    port: int = typer.Option(0, "--port", "-p", help="port (0: 8000 or the next free one)"),
    host: str = typer.Option("127.0.0.1", "--host", help="address to bind (non-loopback: see the warning)"),
    open_browser: bool = typer.Option(False, "--open", help="open the preview in a browser"),
    window: bool = typer.Option(False, "--window", help="native window (needs a display)"),
    strict: bool = typer.Option(False, "--strict", help="treat asset warnings as errors"),
    no_cache: bool = typer.Option(False, "--no-cache", help="bypass the on-disk mesh cache"),
) -> None:
    """Live preview: re-render on every save, shown at http://127.0.0.1:PORT/ (works over SSH)."""
    from ..watch import cli_entry
    raise typer.Exit(cli_entry(scene, port=port, host=host, open_browser=open_browser, window=window,
                               strict=strict, use_cache=not no_cache))


@app.command()
def schema() -> None:
    """Print the scene JSON Schema (the same as schemas/scene.schema.json)."""
    from ..schema.jsonschema import schema_text
    sys.stdout.write(schema_text())


def _register_extra_commands() -> None:
    """Commands that live in their own modules (each keeps its heavy imports inside the function)."""
    from . import cache_cmd, diff_cmd, doctor_cmd, test_cmd
    app.command("test")(test_cmd.test)
    app.command("diff")(diff_cmd.diff)
    app.command("doctor")(doctor_cmd.doctor)
    app.add_typer(cache_cmd.app, name="cache")


_register_extra_commands()


def main() -> None:
    quiet_blas()
    exit_on_sigterm()
    try:
        app()
    except KeyboardInterrupt:
        typer.echo("interrupted", err=True)
        sys.exit(130)


if __name__ == "__main__":
    main()
