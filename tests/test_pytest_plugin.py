"""The pytest plugin (entry point ``ggl``) seen from a user's test suite, through pytester.

The inner pytest runs go in subprocesses: each opens and closes its own GL context, which
must not disturb this session's renderer.
"""

from __future__ import annotations

import pytest

pytest_plugins = ["pytester"]

SCENE_DICT = """
SCENE = {
    "ggl": 1,
    "output": {"width": 40, "height": 30, "samples": 1},
    "camera": {"position": [0, 0, 3]},
    "lights": [{"type": "point", "position": [1, 1, 2]}],
    "materials": {"m": {"diffuse": COLOR}},
    "objects": [{"mesh": "sphere", "material": "m"}],
}
"""


def _scene_test(color: str) -> str:
    return (SCENE_DICT.replace("COLOR", color) +
            "\n\ndef test_ball(ggl_scene_golden):\n"
            "    result = ggl_scene_golden(SCENE)\n"
            "    assert result.pixels.shape == (30, 40, 3)\n")


@pytest.mark.slow
def test_scene_dict_golden_lifecycle(pytester):
    pytester.makepyfile(test_scene=_scene_test("[0.8, 0.2, 0.2]"))
    # no golden yet: the test fails and says how to make one
    res = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    res.assert_outcomes(failed=1)
    res.stdout.fnmatch_lines(["*golden*test_ball.png is missing*--ggl-update-goldens*"])
    # --ggl-update-goldens writes it, with where it came from
    res = pytester.runpytest_subprocess("-p", "no:cacheprovider", "--ggl-update-goldens")
    res.assert_outcomes(passed=1)
    golden = pytester.path / "goldens" / "test_ball.png"
    assert golden.is_file()
    from ggl_cli.golden.metadata import read_png_metadata
    meta = read_png_metadata(golden)
    assert meta["scene"] == "test_ball.yaml" and meta["renderer"] and meta["ggl_version"]
    before = golden.read_bytes()
    # a rerun passes (equal bytes) and leaves the golden alone, with or without the option
    pytester.runpytest_subprocess("-p", "no:cacheprovider").assert_outcomes(passed=1)
    pytester.runpytest_subprocess("-p", "no:cacheprovider", "--ggl-update-goldens").assert_outcomes(passed=1)
    assert golden.read_bytes() == before
    # a regression fails, with the images saved for a look
    pytester.makepyfile(test_scene=_scene_test("[0.2, 0.8, 0.2]"))
    res = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    res.assert_outcomes(failed=1)
    res.stdout.fnmatch_lines(["*golden*test_ball.png differs*"])
    for kind in ("new", "diff", "mask"):
        assert (pytester.path / "_failures" / f"test_ball.{kind}.png").is_file()
    assert golden.read_bytes() == before


@pytest.mark.slow
def test_scene_file_next_to_the_test_and_its_test_block(pytester):
    scenes = pytester.mkdir("scenes")
    (scenes / "lamp.yaml").write_text(
        "ggl: 1\n"
        "output: {width: 40, height: 30, samples: 1}\n"
        "camera: {position: [0, 0, 3]}\n"
        "lights: [{type: point, position: [1, 1, 2]}]\n"
        "objects: [{mesh: cube, rotation: [20, 30, 0]}]\n"
        "test: {pixel_threshold: 255}\n")
    pytester.makepyfile(test_file="""
        import numpy as np
        from ggl_cli.golden.compare import Tolerance

        def test_lamp(ggl_scene_golden):
            r = ggl_scene_golden("scenes/lamp.yaml")
            assert r.renderlist.width == 40

        def test_lamp_strict_after_tampering(ggl_scene_golden, ggl_golden):
            from ggl_cli.golden.compare import load_png
            from ggl_cli.golden.metadata import write_png_with_metadata
            g = ggl_golden.path_for("lamp")
            img = load_png(g)
            img[:, :20] = 255 - img[:, :20]
            write_png_with_metadata(g, img, {})
            ggl_scene_golden("scenes/lamp.yaml")          # the scene's test: block lets it pass
            ggl_scene_golden("scenes/lamp.yaml", tolerance=Tolerance())   # the argument wins
        """)
    res = pytester.runpytest_subprocess("-p", "no:cacheprovider", "--ggl-update-goldens",
                                        "-k", "test_lamp and not strict")
    res.assert_outcomes(passed=1)
    assert (pytester.path / "goldens" / "lamp.png").is_file()
    res = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    res.assert_outcomes(passed=1, failed=1)
    res.stdout.fnmatch_lines(["*test_lamp_strict_after_tampering*", "*lamp.png differs*"])


@pytest.mark.slow
def test_image_fixture_and_bad_scenes(pytester):
    pytester.makepyfile(test_img="""
        import numpy as np

        def test_gradient(ggl_golden):
            img = np.tile(np.arange(32, dtype=np.uint8)[None, :, None] * 8, (16, 1, 3))
            ggl_golden(img, "gradient")

        def test_bad_scene(ggl_scene_golden):
            ggl_scene_golden({"ggl": 1, "camera": {"position": [0, 0, 3]},
                              "objects": [{"mesh": "spher"}]}, name="bad")
        """)
    res = pytester.runpytest_subprocess("-p", "no:cacheprovider", "--ggl-update-goldens")
    res.assert_outcomes(passed=1, failed=1)
    res.stdout.fnmatch_lines(["*scene bad*spher*"])
    assert (pytester.path / "goldens" / "gradient.png").is_file()
    assert not (pytester.path / "goldens" / "bad.png").exists()
    res = pytester.runpytest_subprocess("-p", "no:cacheprovider", "-k", "gradient")
    res.assert_outcomes(passed=1)


def test_plugin_options_are_registered(pytester):
    res = pytester.runpytest_subprocess("--help")
    res.stdout.fnmatch_lines(["*--ggl-update-goldens*"])


@pytest.mark.slow
def test_a_model_file_golden_through_the_fixture(pytester):
    """An asset pipeline's own test suite: ``ggl_scene_golden("model.ply")`` golden-tests a
    model file in its default scene, no scene file written."""
    from pathlib import Path
    scan = Path(__file__).resolve().parents[1] / "assets" / "models" / "scan_small.ply"
    (pytester.path / "scan.ply").write_bytes(scan.read_bytes())
    pytester.makepyfile(test_model="""
        def test_scan(ggl_scene_golden):
            r = ggl_scene_golden("scan.ply")
            assert r.renderlist.width == 640
        """)
    res = pytester.runpytest_subprocess("-p", "no:cacheprovider", "--ggl-update-goldens")
    res.assert_outcomes(passed=1)
    assert (pytester.path / "goldens" / "scan.png").is_file()
    pytester.runpytest_subprocess("-p", "no:cacheprovider").assert_outcomes(passed=1)
    head, body = scan.read_text().split("end_header\n")
    rows = [ln.split() for ln in body.splitlines() if ln.strip()]
    moved = "\n".join(" ".join([r[2], r[1], r[0], *r[3:]]) for r in rows)      # a changed export: x and z swapped
    (pytester.path / "scan.ply").write_text(head + "end_header\n" + moved + "\n")
    res = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    res.assert_outcomes(failed=1)
    res.stdout.fnmatch_lines(["*scan.png differs*"])
