"""The ``ggl`` executable's entry point, with a fast path for the command CI runs most.

``ggl render SCENE [-o OUT] [--frame K] [--frames A:B] [--resume] [--quiet] [--stats] [--strict]
[--no-cache] [--debug]`` (a still or a sequence: :func:`.render_cmd.run_render` decides) is recognised here
by a small parser and run without loading typer (whose import and option coercion cost more
than a tenth of a second per process). Anything else (other commands, ``--help``, a batch,
an option this parser does not know, a spelling it is unsure of) goes to the full typer app
in :mod:`.main` unchanged, so every message and exit code there stays typer's. The fast path
does exactly what :func:`.main.render` does for those options.
"""

from __future__ import annotations

import sys
from pathlib import Path

_FLAGS = {"--stats": "stats", "--strict": "strict", "--no-cache": "no_cache", "--debug": "debug"}
#: Flags and value options of sequences: in the options only when given (see parse_fast_render).
_EXTRA_FLAGS = {"--quiet": "quiet", "-q": "quiet", "--resume": "resume"}
_VALUES = {"-o": "output", "--output": "output", "--frame": "frame", "--frames": "frames"}


def _value_ok(name: str, value: str | None) -> bool:
    """A value this parser passes on exactly as typer would; anything else goes to typer."""
    if value is None or value == "" or value.startswith("-"):
        return False
    if name == "frame":
        return value.isascii() and value.isdigit()      # typer: an int, min 0
    return True


def parse_fast_render(argv: list[str]) -> dict | None:
    """The options of a plain one-scene ``ggl render``, or None when typer should parse ``argv``.

    Always present: ``scene``, ``output`` and the four flags of :data:`_FLAGS`. The sequence
    options (``quiet``, ``resume``, ``frame``, ``frames``) are present only when given.
    ``--jobs`` always goes to typer (a run of several processes gains nothing here)."""
    args = list(argv)
    opts: dict = {"stats": False, "strict": False, "no_cache": False, "debug": False, "output": None, "scene": None}
    if args[:1] == ["--debug"]:                  # ggl --debug render ...
        opts["debug"] = True
        args = args[1:]
    if args[:1] != ["render"]:
        return None
    i = 1
    while i < len(args):
        a = args[i]
        key = a.split("=", 1)[0] if a.startswith("--") else a
        if a in _FLAGS:
            opts[_FLAGS[a]] = True
        elif a in _EXTRA_FLAGS:
            opts[_EXTRA_FLAGS[a]] = True
        elif key in _VALUES and (a == key or key.startswith("--")):
            name = _VALUES[key]
            value = a.split("=", 1)[1] if "=" in a else (args[i + 1] if i + 1 < len(args) else None)
            if "=" not in a:
                i += 1
            if not _value_ok(name, value) or opts.get(name) is not None:
                return None
            opts[name] = int(value) if name == "frame" else value  # type: ignore[arg-type]
        elif a.startswith("-") or opts["scene"] is not None:
            return None                          # --help, --out-dir, -j, --, several scenes: typer
        else:
            opts["scene"] = a
        i += 1
    return opts if opts["scene"] is not None else None


def _fast_render(opts: dict) -> int:
    from .common import report, set_debug
    if opts["debug"]:
        set_debug(True)
    try:
        from .render_cmd import run_render
        return run_render([Path(opts["scene"])], opts["output"], None, 1, opts["stats"], opts["strict"],
                          not opts["no_cache"], frame=opts.get("frame"), frames=opts.get("frames"),
                          resume=opts.get("resume", False), quiet=opts.get("quiet", False))
    except (KeyboardInterrupt, SystemExit):
        raise
    except Exception as exc:
        return report(exc)


#: Set (to anything) to let pydantic load its plugins in the ``ggl`` executable.
PLUGINS_ENV = "GGL_PYDANTIC_PLUGINS"


def skip_pydantic_plugins() -> None:
    """The ``ggl`` process loads no pydantic plugins: ggl's models need none, and finding them
    (pydantic's ``plugin._loader`` reads every installed package's entry points through
    ``importlib.metadata``) costs about 20 ms of every start. Same effect as
    ``PYDANTIC_DISABLE_PLUGINS=__all__`` without importing the loader; only for this
    executable (a library user's process, e.g. the pytest plugin's, is left alone)."""
    import os
    import types
    name = "pydantic.plugin._loader"
    if os.environ.get(PLUGINS_ENV) or name in sys.modules:
        return
    stub = types.ModuleType(name, "ggl: no pydantic plugins in the ggl executable (see ggl_cli.cli.entry)")
    stub.get_plugins = lambda: ()          # type: ignore[attr-defined]
    sys.modules[name] = stub


def main() -> None:
    skip_pydantic_plugins()
    from .common import echo, exit_on_sigterm, quiet_blas
    quiet_blas()
    if sys.argv[1:] in (["--version"], ["-V"]):      # without typer: what `typer`'s --version prints
        from .._version import __version__
        sys.stdout.write(f"ggl {__version__}\n")
        sys.exit(0)
    opts = parse_fast_render(sys.argv[1:])
    if opts is None:
        from .main import main as full
        full()
        return
    exit_on_sigterm()
    try:
        code = _fast_render(opts)
    except KeyboardInterrupt:
        echo("interrupted")
        code = 130
    sys.exit(code)


if __name__ == "__main__":
    main()
