"""Golden tests of animated scenes: ``ggl test`` and the ``ggl_scene_golden`` fixture compare
the frames chosen by ``test: {frames: [...]}`` (default ``[0]``), each against its own golden
``<stem>.frame_0012.png`` with its own result row; a still scene keeps ``<stem>.png``.

Covers: ``--update`` writing one golden per frame, an unchanged rerun passing by equal bytes,
one changed frame failing alone, a changed seed failing both, the report (HTML, results.json,
JUnit) listing each frame as its own entry (``spin [frame 5]``), a frame outside the clip
(exit 2 at ``test.frames``), and the pytest plugin doing the same.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from test_ggl_test_cmd import ggl, out_of

from ggl_cli.golden.check import frame_label, sequence_frame_name


@pytest.fixture(autouse=True)
def _isolated(tmp_path, monkeypatch, renderer):
    """Run in tmp_path (the default report folder is relative), no GitHub job summary."""
    monkeypatch.delenv("GITHUB_STEP_SUMMARY", raising=False)
    monkeypatch.chdir(tmp_path)
    yield


def spin_text(seed: int = 1, frames: str | None = "[0, 5]", clip: int = 12) -> str:
    """A small animated scene (a particle vortex moves with time); ``frames``: the test
    block's list (None: no test block)."""
    text = (
        "ggl: 1\n"
        "output: {width: 48, height: 36, samples: 1}\n"
        "camera: {position: [0, 2, 6], target: [0, 1.5, 0]}\n"
        f"particles: [{{preset: vortex, count: 500, seed: {seed}}}]\n"
        f"animation: {{fps: 24, frames: {clip}}}\n"
    )
    if frames is not None:
        text += "test:\n" f"  frames: {frames}\n"
    return text


def write(folder: Path, name: str, text: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    p = folder / f"{name}.yaml"
    p.write_text(text, encoding="utf-8")
    return p


def test_names():
    assert sequence_frame_name("spin", 5) == "spin.frame_0005"
    assert sequence_frame_name("spin", 12345) == "spin.frame_12345"
    assert frame_label("spin", 12) == "spin [frame 12]"


def test_update_pass_and_fail_per_frame(tmp_path, renderer):
    scenes, goldens = tmp_path / "scenes", tmp_path / "goldens"
    spin = write(scenes, "spin", spin_text())
    write(scenes, "still", spin_text(frames=None).split("particles:")[0]
                  + "objects: [{mesh: cube}]\nlights: [{type: directional, direction: [-1, -1, -1]}]\n")

    # --update writes one golden per chosen frame; a still keeps <stem>.png
    res = ggl("test", scenes, "--goldens", goldens, "--update")
    assert res.exit_code == 0, out_of(res)
    assert sorted(p.name for p in goldens.iterdir()) == ["spin.frame_0000.png", "spin.frame_0005.png",
                                                        "still.png"]
    text = out_of(res)
    assert "spin.yaml [frame 0]: golden was missing" in text and "spin.yaml [frame 5]: golden was missing" in text
    assert "3 image(s) of 2 scene(s): 3 updated" in text
    import numpy as np

    from ggl_cli.golden.compare import load_png
    for k in (0, 5):
        np.testing.assert_array_equal(load_png(goldens / f"spin.frame_{k:04d}.png")[..., :3],
                                      renderer.render(spin, frame=k).pixels)
    before = {p.name: p.read_bytes() for p in goldens.iterdir()}

    # unchanged: every frame passes by equal bytes, nothing is rewritten (with --update too)
    for extra in ((), ("--update",)):
        res = ggl("test", scenes, "--goldens", goldens, *extra)
        assert res.exit_code == 0, out_of(res)
        assert out_of(res).count("(same bytes)") == 3
        assert {p.name: p.read_bytes() for p in goldens.iterdir()} == before
    assert not (tmp_path / "ggl-report").exists()

    # one frame's golden differs (it is frame 6's image): that frame alone fails
    (goldens / "spin.frame_0005.png").write_bytes(_golden_of(renderer, spin, 6))
    res = ggl("test", spin, "--goldens", goldens, "--report", tmp_path / "rep1", "--junit", tmp_path / "j1.xml")
    assert res.exit_code == 1, out_of(res)
    text = out_of(res)
    assert f"pass     {spin} [frame 0]" in text
    assert f"FAIL     {spin} [frame 5]" in text
    doc = json.loads((tmp_path / "rep1" / "results.json").read_text())
    assert [(s["name"], s["frame"], s["status"]) for s in doc["scenes"]] == [
        ("spin [frame 0]", 0, "pass"), ("spin [frame 5]", 5, "fail")]
    assert doc["scenes"][1]["paths"]["golden"].endswith("goldens/spin.frame_0005.png")
    assert doc["scenes"][1]["paths"]["report_new"] == "images/spin.frame_0005.new.png"
    assert (tmp_path / "rep1" / "images" / "spin.frame_0005.diff.png").is_file()
    (goldens / "spin.frame_0005.png").write_bytes(before["spin.frame_0005.png"])

    # a changed seed changes both frames: two failing entries in the report and JUnit
    write(scenes, "spin", spin_text(seed=2))
    res = ggl("test", spin, "--goldens", goldens, "--junit", tmp_path / "j.xml")
    assert res.exit_code == 1, out_of(res)
    assert "2 image(s) of 1 scene(s): 2 fail" in out_of(res)
    report = tmp_path / "ggl-report"                      # the default report, on failure
    html = (report / "report.html").read_text()
    for k in (0, 5):
        assert f'data-name="spin [frame {k}]"' in html
    doc = json.loads((report / "results.json").read_text())
    assert {s["name"]: s["status"] for s in doc["scenes"]} == {"spin [frame 0]": "fail", "spin [frame 5]": "fail"}
    cases = ET.parse(tmp_path / "j.xml").getroot().findall(".//testcase")
    assert [(c.get("name"), c.find("failure") is not None) for c in cases] == [
        ("spin [frame 0]", True), ("spin [frame 5]", True)]
    assert {p.name: p.read_bytes() for p in goldens.iterdir()} == before   # never rewritten without --update

    # --update rewrites exactly the failing frames
    res = ggl("test", spin, "--goldens", goldens, "--update")
    assert res.exit_code == 0, out_of(res)
    after = {p.name: p.read_bytes() for p in goldens.iterdir()}
    assert after["still.png"] == before["still.png"]
    assert all(after[n] != before[n] for n in ("spin.frame_0000.png", "spin.frame_0005.png"))


def _golden_of(renderer, scene: Path, frame: int) -> bytes:
    from ggl_cli.golden.metadata import encode_png_with_metadata
    from ggl_cli.golden.runner import golden_metadata
    return encode_png_with_metadata(renderer.render(scene, frame=frame).pixels, golden_metadata(renderer, scene))


def test_default_frame_is_0(tmp_path):
    spin = write(tmp_path, "spin", spin_text(frames=None))
    res = ggl("test", spin, "--goldens", tmp_path / "g", "--update")
    assert res.exit_code == 0, out_of(res)
    assert [p.name for p in (tmp_path / "g").iterdir()] == ["spin.frame_0000.png"]


def test_frame_outside_the_clip_is_exit_2_at_its_line(tmp_path):
    spin = write(tmp_path, "spin", spin_text(frames="[0, 5, 47]"))          # the clip has 12 frames
    other = write(tmp_path, "other", spin_text(frames="[3]"))
    res = ggl("test", spin, other, "--goldens", tmp_path / "g", "--update")
    assert res.exit_code == 2, out_of(res)
    text = out_of(res)
    assert f"{spin}:7:" in text and "test.frames[2]" in text and "47" in text and "0 to 11" in text, text
    assert sorted(p.name for p in (tmp_path / "g").iterdir()) == ["other.frame_0003.png"]   # the others still run


def test_api_and_caller_frames(tmp_path, renderer):
    from ggl_cli.errors import SceneError
    from ggl_cli.golden.runner import GoldenRunner, TestOptions, golden_frames
    from ggl_cli.pipeline import load_scene
    spin = write(tmp_path, "spin", spin_text(frames="[5, 0, 5]"))
    parsed = load_scene(spin)
    assert golden_frames(parsed) == [5, 0]                                  # each once, in order
    assert golden_frames(parsed, [11]) == [11]
    with pytest.raises(SceneError, match=r"frames\[1\]: frame 12 is outside the clip \(frames 0 to 11\)"):
        golden_frames(parsed, [0, 12])
    still = write(tmp_path, "still", spin_text(frames=None).replace("animation: {fps: 24, frames: 12}\n", ""))
    assert golden_frames(load_scene(still)) is None
    with GoldenRunner(TestOptions(goldens=tmp_path / "g", update=True), renderer=renderer) as runner:
        run = runner.run([spin, still])
    assert [(r.name, r.frame, r.golden_key, r.status) for r in run.results] == [
        ("spin [frame 5]", 5, "spin.frame_0005", "updated"), ("spin [frame 0]", 0, "spin.frame_0000", "updated"),
        ("still", None, "still", "updated")]


def test_a_frame_golden_name_taken_by_another_scene(tmp_path):
    a = write(tmp_path, "a", spin_text(frames="[3]"))
    b = write(tmp_path, "a.frame_0003", spin_text(frames=None).replace("animation: {fps: 24, frames: 12}\n", ""))
    res = ggl("test", a, b, "--goldens", tmp_path / "g", "--update")
    assert res.exit_code == 2, out_of(res)
    assert "golden a.frame_0003.png is also" in out_of(res)
    assert [p.name for p in (tmp_path / "g").iterdir()] == ["a.frame_0003.png"]


# -- the pytest plugin ----------------------------------------------------------------------

pytest_plugins = ["pytester"]


@pytest.mark.slow
def test_pytest_plugin_compares_each_frame(pytester):
    scenes = pytester.mkdir("scenes")
    (scenes / "spin.yaml").write_text(spin_text(), encoding="utf-8")
    pytester.makepyfile(test_spin="""
        def test_spin(ggl_scene_golden):
            results = ggl_scene_golden("scenes/spin.yaml")
            assert [r.frame for r in results] == [0, 5]
            assert results[0].pixels.shape == (36, 48, 3)

        def test_spin_frame_3(ggl_scene_golden):
            ggl_scene_golden("scenes/spin.yaml", name="spin3", frames=[3])
        """)
    goldens = pytester.path / "goldens"
    res = pytester.runpytest_subprocess("-p", "no:cacheprovider", "-k", "test_spin and not frame_3")
    res.assert_outcomes(failed=1)
    res.stdout.fnmatch_lines(["*scene spin: 2 of 2 frame(s) failed*",
                              "*frame 0: golden*spin.frame_0000.png is missing*",
                              "*frame 5: golden*spin.frame_0005.png is missing*"])
    res = pytester.runpytest_subprocess("-p", "no:cacheprovider", "--ggl-update-goldens")
    res.assert_outcomes(passed=2)
    assert sorted(p.name for p in goldens.iterdir()) == ["spin.frame_0000.png", "spin.frame_0005.png",
                                                        "spin3.frame_0003.png"]
    before = {p.name: p.read_bytes() for p in goldens.iterdir()}
    pytester.runpytest_subprocess("-p", "no:cacheprovider").assert_outcomes(passed=2)
    assert {p.name: p.read_bytes() for p in goldens.iterdir()} == before

    # one frame's golden tampered: that frame fails, the other passes
    from ggl_cli.golden.compare import load_png
    from ggl_cli.golden.metadata import write_png_with_metadata
    img = load_png(goldens / "spin.frame_0005.png")
    img[:, :24] = 255 - img[:, :24]
    write_png_with_metadata(goldens / "spin.frame_0005.png", img, {})
    res = pytester.runpytest_subprocess("-p", "no:cacheprovider", "-k", "test_spin and not frame_3")
    res.assert_outcomes(failed=1)
    res.stdout.fnmatch_lines(["*scene spin: 1 of 2 frame(s) failed*", "*frame 5: golden*spin.frame_0005.png differs*"])
    assert "frame 0:" not in res.stdout.str()
    assert (pytester.path / "_failures" / "spin.frame_0005.diff.png").is_file()
    assert not (pytester.path / "_failures" / "spin.frame_0000.new.png").exists()

    # a changed seed: both frames fail
    (goldens / "spin.frame_0005.png").write_bytes(before["spin.frame_0005.png"])
    (scenes / "spin.yaml").write_text(spin_text(seed=2), encoding="utf-8")
    res = pytester.runpytest_subprocess("-p", "no:cacheprovider", "-k", "test_spin and not frame_3")
    res.assert_outcomes(failed=1)
    res.stdout.fnmatch_lines(["*scene spin: 2 of 2 frame(s) failed*"])

    # a frame outside the clip names the scene and the limit
    (scenes / "spin.yaml").write_text(spin_text(frames="[0, 30]"), encoding="utf-8")
    res = pytester.runpytest_subprocess("-p", "no:cacheprovider", "-k", "test_spin and not frame_3")
    res.assert_outcomes(failed=1)
    res.stdout.fnmatch_lines(["*spin.yaml:7:*test.frames[[]1[]]*frame 30 is outside the clip (frames 0 to 11)*"])
