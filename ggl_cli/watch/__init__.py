"""``ggl watch``: live preview of scenes in a browser (over SSH too) or a native window.

The package owns everything behind the ``watch`` command:

* :mod:`.state`   - the thread-safe preview state (one slot per scene: newest good PNG, errors,
  warnings, timings) and the change counter that server-sent events wait on;
* :mod:`.worker`  - the single render thread that owns the :class:`~ggl_cli.pipeline.Renderer`
  (and so the GL context) and turns render requests into state updates;
* :mod:`.watcher` - the file watcher (``watchfiles``) over the scene files and every asset they
  read, debounced, following delete+recreate saves;
* :mod:`.server`  - the loopback HTTP server: the page, ``/frame/<id>.png`` (``?f=K``: frame K
  of an animated scene, rendered on request), ``/events``, ``/state.json`` and nothing else;
* :mod:`.page`    - the HTML/JS of the preview page (with play/pause and a frame scrubber for
  animated scenes);
* :mod:`.window`  - the optional native window (``--window``);
* :mod:`.session` - wiring the pieces together and the CLI entry point :func:`cli_entry`.

Only :mod:`.session` is imported by the CLI, lazily, so ``ggl render`` never pays for this.
"""

from __future__ import annotations


def cli_entry(*args, **kwargs) -> int:
    """Run ``ggl watch`` (see :func:`ggl_cli.watch.session.cli_entry`); returns the exit code."""
    from .session import cli_entry as _entry
    return _entry(*args, **kwargs)


__all__ = ["cli_entry"]
