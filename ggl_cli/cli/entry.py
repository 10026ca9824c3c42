"""The ``ggl`` executable's entry point, with a fast path for the command CI runs most.

``ggl render SCENE [-o OUT] [--stats] [--strict] [--no-cache] [--debug]`` is recognised here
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


def parse_fast_render(argv: list[str]) -> dict | None:
    """The options of a plain one-scene ``ggl render``, or None when typer should parse ``argv``."""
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
        if a in _FLAGS:
            opts[_FLAGS[a]] = True
        elif a in ("-o", "--output") or a.startswith("--output="):
            value = a.split("=", 1)[1] if "=" in a else (args[i + 1] if i + 1 < len(args) else None)
            if "=" not in a:
                i += 1
            if value is None or value == "" or value.startswith("-") or opts["output"] is not None:
                return None
            opts["output"] = value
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
        output = Path(opts["output"]) if opts["output"] is not None else None
        return run_render([Path(opts["scene"])], output, None, 1, opts["stats"], opts["strict"],
                          not opts["no_cache"])
    except (KeyboardInterrupt, SystemExit):
        raise
    except Exception as exc:
        return report(exc)


def main() -> None:
    from .common import echo, exit_on_sigterm, quiet_blas
    quiet_blas()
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
