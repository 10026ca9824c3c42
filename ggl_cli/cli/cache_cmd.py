"""``ggl cache info`` and ``ggl cache clear``: the on-disk cache (meshes, prefiltered
environments and sky textures), seen and emptied.

The folder, its entries and the size cap are :mod:`ggl_cli.assets.diskcache`'s; this module
only prints. Both commands exit 0, also when the folder does not exist yet.
"""

from __future__ import annotations

import json
import time

import typer

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Inspect or empty the on-disk cache (meshes, prefiltered environments, sky and image textures).")


def _size(n: int) -> str:
    for unit, div in (("GB", 1024 ** 3), ("MB", 1024 ** 2), ("kB", 1024)):
        if n >= div:
            return f"{n / div:.1f} {unit}"
    return f"{n} bytes"


def _when(t: float | None) -> str:
    if t is None:
        return "-"
    ago = max(0.0, time.time() - t)
    if ago < 120:
        rel = f"{ago:.0f} s ago"
    elif ago < 7200:
        rel = f"{ago / 60:.0f} min ago"
    elif ago < 172800:
        rel = f"{ago / 3600:.0f} h ago"
    else:
        rel = f"{ago / 86400:.0f} days ago"
    return time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(t)) + f" ({rel})"


@app.command()
def info(as_json: bool = typer.Option(False, "--json", help="print the figures as JSON")) -> None:
    """Where the cache is, what it holds (meshes, environments, skies), its size cap, its oldest and newest entry."""
    from ..assets.diskcache import ENV_MAX_MB, cache_info
    d = cache_info()
    if as_json:
        typer.echo(json.dumps(d, indent=2))
        raise typer.Exit(0)
    cap = d["max_bytes"]
    share = f", {100 * d['total_bytes'] / cap:.0f}% of the cap" if cap else ""
    if d["total_bytes"] > cap:
        share += " (pruned at the next write)"
    from_ = f"{ENV_MAX_MB}" if d["max_from"] != "default" else f"default; set {ENV_MAX_MB} to change"
    entries = f"{d['entries']}"
    if d["texture_entries"]:
        entries += (f" ({d['entries'] - d['texture_entries']} meshes, {d['texture_entries']} prefiltered "
                    "environments, sky textures, decoded image textures and BRDF tables)")
    if d["old_format_entries"]:
        entries += f" ({d['old_format_entries']} from an older ggl, pruned first)"
    rows = [
        ("location", d["location"] + ("" if d["exists"] else " (does not exist yet)")),
        ("entries", entries),
        ("entry size", _size(d["entry_bytes"])),
        ("index records", str(d["index_records"])),
        ("total size", _size(d["total_bytes"]) + share),
        ("cap", f"{_size(cap)} ({from_})"),
        ("oldest use", _when(d["oldest_use"])),
        ("newest use", _when(d["newest_use"])),
    ]
    if d["leftover_temp_files"]:
        rows.append(("leftover temp files", str(d["leftover_temp_files"])))
    for k, v in rows:
        typer.echo(f"{k:<14} {v}")
    if d["note"]:
        typer.echo(f"warning: {d['note']}", err=True)
    raise typer.Exit(0)


@app.command()
def clear() -> None:
    """Delete every cached mesh (they are parsed again on their next use)."""
    from ..assets.diskcache import clear_cache, default_cache_root
    root = default_cache_root()
    existed = root.exists()
    entries, others, freed = clear_cache(root)
    if not existed:
        typer.echo(f"nothing to clear: {root} does not exist")
    else:
        extra = f" and {others} other file{'s' if others != 1 else ''}" if others else ""
        typer.echo(f"removed {entries} entr{'ies' if entries != 1 else 'y'}{extra}, "
                   f"freed {_size(freed)} ({root})")
    raise typer.Exit(0)
