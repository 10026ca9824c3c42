"""``python -m ggl_cli``: the ``ggl`` command (same entry point as the executable)."""

from ggl_cli.cli.entry import main

main()
