"""Memory budgets in megabytes, from an argument or an environment variable: one parser for
the GPU cache (``GGL_GPU_CACHE_MB``, ``gpu/refcache.py``) and the CPU asset cache
(``GGL_ASSET_CACHE_MB``, ``assets/library.py``). A typo must not go unnoticed: a value that
is not a number, or is negative (or NaN), is an :class:`~ggl_cli.errors.OptionError`."""

from __future__ import annotations

import os

from .errors import OptionError


def budget_bytes(mb: float | None, env: str, default_mb: float, what: str, zero: str) -> int:
    """``mb`` if given, else ``$env`` (MB), else ``default_mb``, in bytes. ``what`` names the
    budget in the negative-value message, ``zero`` says what 0 means."""
    if mb is None:
        text = os.environ.get(env, "").strip()
        try:
            mb = float(text) if text else default_mb
        except ValueError:
            raise OptionError(f"{env}={text!r}: expected a number of megabytes (0 = {zero})") from None
    if not mb >= 0:                      # also NaN
        raise OptionError(f"{what} {mb!r} MB: must be 0 or more")
    return int(mb * 2 ** 20)
