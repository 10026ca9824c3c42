"""The "Gallery" page: every scene in ``scenes/`` with its golden images and its YAML.

``gallery_markdown(root)`` is a pure function of the repository at ``root`` (tests call it);
the MkDocs hook below adds its output to the site as ``gallery.md`` and copies the golden
PNGs it shows to ``gallery/img/``. A new scene in ``scenes/`` (and its golden in
``tests/goldens/``) appears in the gallery by itself: nothing under ``docs/`` is written by hand.

A still's golden is ``tests/goldens/<stem>.png``; a sequence's are
``tests/goldens/<stem>.frame_NNNN.png``, one per frame its ``test: {frames: [...]}`` block lists.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

PAGE = "gallery.md"
IMG_DIR = "gallery/img"                  # where the goldens land in the site (a src_uri folder)
SCENES = Path("scenes")
GOLDENS = Path("tests") / "goldens"
NO_GOLDEN = "no golden image yet"

_FRAME = re.compile(r"^(?P<stem>.+)\.frame_(?P<frame>\d+)\.png$")


def scene_goldens(root: Path, stem: str) -> list[tuple[Path, int | None]]:
    """The golden images of scene ``stem``: ``(path, frame number or None for a still)``, in order."""
    goldens = root / GOLDENS
    found: list[tuple[Path, int | None]] = []
    still = goldens / f"{stem}.png"
    if still.is_file():
        found.append((still, None))
    frames = []
    for p in goldens.glob(f"{glob_escape(stem)}.frame_*.png"):
        m = _FRAME.match(p.name)
        if m and m["stem"] == stem and p.is_file():
            frames.append((p, int(m["frame"])))
    return found + sorted(frames, key=lambda pf: pf[1])


def glob_escape(text: str) -> str:
    """``text`` with glob's special characters escaped."""
    return re.sub(r"([*?\[])", r"[\1]", text)


def description(yaml_text: str) -> list[str]:
    """The scene's leading ``#`` comment lines (the schema line left out), without the ``#``."""
    lines = []
    for line in yaml_text.splitlines():
        if not line.startswith("#"):
            break
        body = line[1:]
        if body.strip().startswith("yaml-language-server:"):
            continue
        lines.append(body[1:] if body.startswith(" ") else body)
    while lines and not lines[-1].strip():
        lines.pop()
    return lines


def gallery_markdown(root: Path, img_prefix: str = IMG_DIR) -> str:
    """The gallery page (Markdown) for the scenes under ``root/scenes``.

    Images are linked as ``<img_prefix>/<golden file name>``: the hook puts the goldens there.
    """
    scenes = sorted((root / SCENES).glob("*.yaml"))
    out = [
        "# Gallery",
        "",
        "Every scene in `scenes/`, with the golden images the test suite compares its renders with",
        "(`tests/goldens/`; a sequence shows each frame its `test:` block checks). This page is",
        "generated when the site is built: a new scene shows up here by itself. Render one from the",
        "repository's top folder with the command under it; [Golden-image tests](golden-tests.md)",
        "explains the goldens.",
        "",
    ]
    if not scenes:
        out += ["No scenes yet.", ""]
    for scene in scenes:
        stem = scene.stem
        text = scene.read_text(encoding="utf-8")
        out += [f"## {stem}", ""]
        out += _description_md(description(text))
        goldens = scene_goldens(root, stem)
        if not goldens:
            out += [f"*{NO_GOLDEN}*", ""]
        for path, frame in goldens:
            alt = f"{stem}, frame {frame}" if frame is not None else stem
            out += [f"![{alt}]({img_prefix}/{path.name})", ""]
            if frame is not None:
                out += [f"*frame {frame}*", ""]
        out += ["```sh", f"ggl render scenes/{scene.name}", "```", ""]
        out += [f'??? example "scenes/{scene.name}"', "", "    ```yaml"]
        out += [f"    {line}".rstrip() for line in text.rstrip("\n").splitlines()]
        out += ["    ```", ""]
    return "\n".join(out).rstrip() + "\n"


def _description_md(lines: list[str]) -> list[str]:
    """Comment lines as Markdown: prose as paragraphs, indented lines (commands) as a code block."""
    out: list[str] = []
    prose: list[str] = []
    code: list[str] = []

    def flush() -> None:
        if prose:
            out.extend([_escape(" ".join(prose)), ""])
            prose.clear()
        if code:
            out.extend(["```sh", *code, "```", ""])
            code.clear()

    for line in lines:
        if line.startswith("  ") and line.strip():
            if prose:
                flush()
            code.append(line.strip())
        elif not line.strip():
            flush()
        else:
            if code:
                flush()
            prose.append(line.strip())
    flush()
    return out


def _escape(text: str) -> str:
    """Markdown-safe prose: what Markdown would act on is escaped outside code spans."""
    def plain(p: str) -> str:
        return re.sub(r"([\\*_\[\]{}#])", r"\\\1", p).replace("<", "&lt;")

    return "".join(p if p.startswith("`") else plain(p) for p in re.split(r"(`[^`]+`)", text))


# -- the MkDocs hook ---------------------------------------------------------------------------

def _root(config: Any) -> Path:
    return Path(config.config_file_path).resolve().parent


def on_files(files: Any, config: Any) -> Any:
    """Adds the generated ``gallery.md`` and, under ``gallery/img/``, every golden it shows."""
    from mkdocs.structure.files import File, InclusionLevel

    root = _root(config)
    files.append(File.generated(config, PAGE, content=gallery_markdown(root), inclusion=InclusionLevel.INCLUDED))
    for scene in sorted((root / SCENES).glob("*.yaml")):
        for path, _frame in scene_goldens(root, scene.stem):
            files.append(File.generated(config, f"{IMG_DIR}/{path.name}", abs_src_path=str(path),
                                        inclusion=InclusionLevel.INCLUDED))
    return files


def on_serve(server: Any, config: Any, builder: Any) -> Any:
    """``mkdocs serve`` rebuilds when a scene or a golden changes."""
    root = _root(config)
    server.watch(str(root / SCENES))
    server.watch(str(root / GOLDENS))
    return server
