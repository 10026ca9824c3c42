"""The documentation site: the generated pages (gallery, scene keys), the README front page, the build."""

from __future__ import annotations

import importlib.util
import json
import os
import re
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]
HOOKS = ROOT / "docs" / "hooks"
QUICK_START = (
    "```sh\n"
    "./install.sh && .venv/bin/ggl render scenes/showcase.yaml -o showcase.png\n"
    "./install.sh --test && .venv/bin/python -m pytest\n"
    "```\n"
)


def _hook(name: str) -> ModuleType:
    """A hook module of docs/hooks/ (docs/ is not a package), imported from its file."""
    spec = importlib.util.spec_from_file_location(f"ggl_docs_hook_{name}", HOOKS / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


gallery = _hook("gallery")
scene_keys = _hook("scene_keys")


def _scene_goldens(root: Path) -> dict[str, list[str]]:
    """Scene stem -> the names of its golden images in root/tests/goldens, found independently."""
    names = [p.name for p in (root / "tests" / "goldens").glob("*.png")]
    out = {}
    for scene in sorted((root / "scenes").glob("*.yaml")):
        stem = scene.stem
        out[stem] = [n for n in names if n == f"{stem}.png" or re.fullmatch(re.escape(stem) + r"\.frame_\d+\.png", n)]
    return out


# -- the gallery -------------------------------------------------------------------------------

def test_gallery_shows_every_scene_and_each_of_its_goldens():
    md = gallery.gallery_markdown(ROOT)
    goldens = _scene_goldens(ROOT)
    assert len(goldens) >= 20
    for stem, names in goldens.items():
        assert f"\n## {stem}\n" in md, stem
        assert f"ggl render scenes/{stem}.yaml" in md
        assert f'??? example "scenes/{stem}.yaml"' in md
        for name in names:
            assert f"](gallery/img/{name})" in md, name
    shown = set(re.findall(r"\]\(gallery/img/([^)]+)\)", md))
    assert shown == {n for names in goldens.values() for n in names}   # and no golden of another scene
    assert sum(len(n) for n in goldens.values()) >= 30                 # stills and sequence frames


def test_gallery_frames_in_order_with_their_numbers():
    md = gallery.gallery_markdown(ROOT)
    section = md.split("\n## gltf_arm\n", 1)[1].split("\n## ", 1)[0]
    frames = re.findall(r"gltf_arm\.frame_(\d+)\.png", section)
    assert frames == sorted(frames) and len(frames) >= 2
    for f in frames:
        assert f"*frame {int(f)}*" in section


def test_gallery_holds_the_whole_yaml_and_the_description(tmp_path):
    text = (ROOT / "scenes" / "showcase.yaml").read_text(encoding="utf-8")
    md = gallery.gallery_markdown(ROOT)
    block = md.split('??? example "scenes/showcase.yaml"\n\n    ```yaml\n', 1)[1].split("\n    ```\n", 1)[0]
    assert [line[4:] for line in block.split("\n")] == [line.rstrip() for line in text.rstrip("\n").split("\n")]
    assert "The showcase: every light type" in md.split("\n## showcase\n", 1)[1].split("```", 1)[0]


def test_gallery_of_a_scene_without_golden(tmp_path):
    (tmp_path / "scenes").mkdir()
    (tmp_path / "tests" / "goldens").mkdir(parents=True)
    (tmp_path / "scenes" / "a.yaml").write_text(
        "# yaml-language-server: $schema=../schemas/scene.schema.json\n"
        "# A cube, alone.\n"
        "#   ggl render a.yaml -o a.png\n"
        "ggl: 1\ncamera: {position: [0, 0, 3]}\nobjects: [{mesh: cube}]\n", encoding="utf-8")
    (tmp_path / "scenes" / "b_2.yaml").write_text("ggl: 1\ncamera: {position: [0, 0, 3]}\n", encoding="utf-8")
    (tmp_path / "tests" / "goldens" / "b_2.frame_0010.png").write_bytes(b"png")
    (tmp_path / "tests" / "goldens" / "b_2.frame_0002.png").write_bytes(b"png")
    (tmp_path / "tests" / "goldens" / "b.png").write_bytes(b"png")          # another scene's name
    md = gallery.gallery_markdown(tmp_path)
    a = md.split("\n## a\n", 1)[1].split("\n## ", 1)[0]
    assert gallery.NO_GOLDEN in a and "![" not in a
    assert "A cube, alone." in a and "yaml-language-server" not in a.split("???", 1)[0]
    assert "```sh\nggl render a.yaml -o a.png\n```" in a                    # an indented comment: a command
    b = md.split("\n## b_2\n", 1)[1]
    assert gallery.NO_GOLDEN not in b
    assert re.findall(r"\(gallery/img/([^)]+)\)", b) == ["b_2.frame_0002.png", "b_2.frame_0010.png"]
    assert "*frame 2*" in b and "*frame 10*" in b and "b.png" not in b
    assert md.index("\n## a\n") < md.index("\n## b_2\n")


def test_gallery_description_escapes_markdown():
    lines = gallery.description("# yaml-language-server: $schema=x\n# a *b* fig_4 {frame} `c_d`\nggl: 1\n")
    assert lines == ["a *b* fig_4 {frame} `c_d`"]
    md = gallery._description_md(lines)
    assert md[0] == r"a \*b\* fig\_4 \{frame\} `c_d`"


# -- the scene keys --------------------------------------------------------------------------

@pytest.fixture(scope="module")
def schema() -> dict:
    return json.loads((ROOT / "schemas" / "scene.schema.json").read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def keys_md(schema) -> str:
    return scene_keys.scene_keys_markdown(schema)


def _rows(md: str) -> dict[str, list[str]]:
    """Key path -> its table row's cells (type, default, description)."""
    rows = {}
    for line in md.splitlines():
        m = re.match(r"^\| `([^`]+)` \| (.*) \|$", line)
        if m:
            rows[m[1]] = re.split(r"(?<!\\) \| ", m[2])
    return rows


def test_scene_keys_lists_every_top_level_key(schema, keys_md):
    rows = _rows(keys_md)
    for key in schema["properties"]:
        assert key in rows, key
        assert f"\n## {key}\n" in keys_md, key
    assert rows["camera"][1] == "required" and rows["ggl"][1] == "required"


def test_scene_keys_nested_paths_types_and_defaults(keys_md):
    rows = _rows(keys_md)
    assert rows["camera.position"][0] == "[number, number, number] (or null)"
    assert rows["camera.fov"][:2] == ["number (> 0, < 180)", "`50`"]
    assert rows["camera.type"][0] == 'one of `"perspective"`, `"orthographic"`'
    assert rows["objects[].mesh"][1] == '`"cube"`'
    assert rows["materials.<name>.diffuse"][1] == "`[0.8, 0.8, 0.8]`"
    assert rows["materials.<name>.roughness"][1] == "`0.5`"
    assert rows["lights[].attenuation.quadratic"][1] == "`0`"
    assert rows["animation.tracks[].keys"][1] == "required"
    assert rows["output.width"][1] == "`640`"
    assert "camera.rig.radius" in rows and "particles[].shape.arms" in rows
    assert "### `lights[]` (type: spot)" in keys_md and "#### `camera.rig` (type: orbit)" not in keys_md
    assert "### `camera.rig` (type: orbit)" in keys_md
    assert "Same keys as [`camera`](#camera)." in keys_md.split("\n## cameras\n", 1)[1].split("\n## ", 1)[0]


def test_scene_keys_cover_every_property_of_every_definition(schema, keys_md):
    last = {path.rsplit(".", 1)[-1] for path in _rows(keys_md)}
    for name, definition in schema["$defs"].items():
        for prop in definition.get("properties", {}):
            assert prop in last, f"{name}.{prop}"


def test_scene_keys_of_a_small_schema():
    schema = {
        "type": "object", "required": ["a"],
        "properties": {
            "a": {"$ref": "#/$defs/A"},
            "bs": {"type": "array", "items": {"$ref": "#/$defs/A"}, "description": "more | of them"},
            "c": {"anyOf": [{"type": "integer", "minimum": 1}, {"type": "null"}], "default": None},
        },
        "$defs": {"A": {"type": "object", "description": "An A.",
                        "properties": {"x": {"type": "number", "default": 1.0, "description": "the x"}}}},
    }
    md = scene_keys.scene_keys_markdown(schema)
    rows = _rows(md)
    assert rows["a"][:2] == ["[A](#a)", "required"]
    assert rows["a.x"] == ["number", "`1`", "the x"]
    assert rows["bs"][2] == r"more \| of them"
    assert rows["c"][:2] == ["integer (>= 1) (or null)", "`null`"]
    assert "Same keys as [`a`](#a)." in md
    assert "bs[].x" not in rows                                                # described once, under a


# -- the README front page ---------------------------------------------------------------------

def test_readme_is_a_short_front_page_with_the_quick_start():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 400
    assert "## Quick start\n\n" + QUICK_START in text
    assert "](tests/goldens/showcase.png)" in text
    assert "import ggl_cli as ggl" in text and "ggl.Renderer()" in text
    for page in re.findall(r"\]\((docs/[^)#]+)", text):                         # links into the docs exist
        assert (ROOT / page).is_file(), page


def test_docs_pages_in_the_nav_exist_or_are_generated():
    text = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    generated = {gallery.PAGE, scene_keys.PAGE}
    pages = re.findall(r":\s+([\w-]+\.md)\s*$", text, re.M)
    assert len(pages) >= 20 and generated <= set(pages)
    for page in set(pages) - generated:
        assert (ROOT / "docs" / page).is_file(), page
    for page in generated:
        assert not (ROOT / "docs" / page).exists(), f"docs/{page} is generated: do not commit it"


# -- the site ----------------------------------------------------------------------------------

@pytest.mark.slow
def test_mkdocs_build_strict(tmp_path):
    pytest.importorskip("mkdocs")
    pytest.importorskip("material")
    pytest.importorskip("mkdocstrings")
    site = tmp_path / "site"
    out = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(site)], cwd=ROOT,
                         capture_output=True, text=True, timeout=300, env=_env())
    assert out.returncode == 0, out.stdout + out.stderr
    assert "WARNING" not in out.stderr, out.stderr
    html = (site / "gallery" / "index.html").read_text(encoding="utf-8")
    for stem, names in _scene_goldens(ROOT).items():
        assert f'id="{stem}"' in html, stem
        for name in names:
            assert (site / "gallery" / "img" / name).is_file(), name
            assert f'src="img/{name}"' in html, name
    keys = (site / "scene-keys" / "index.html").read_text(encoding="utf-8")
    assert "camera.position" in keys and "materials.&lt;name&gt;.diffuse" in keys
    assert (site / "tone_mapping.png").is_file() and (site / "golden" / "report.png").is_file()
    assert not list(site.rglob("*.py")), "the hooks and scripts under docs/ are not pages"


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["NO_MKDOCS_2_WARNING"] = "1"                    # mkdocs-material's banner about its successor
    return env
