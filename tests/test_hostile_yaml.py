"""Hostile scene files (alias bombs, deep nesting, huge files) through the real CLI, and the
loader's budgets (:class:`ggl_cli.io.yamlmarks.YamlLimits`) directly.

Every case of ``HOSTILE`` runs ``python -m ggl_cli.cli.main check FILE`` in a fresh driver
process that reports the child's wall time and peak memory (``ru_maxrss`` of its only child):
exit 2, ``file:line`` in the message, no traceback, under 5 s (the real numbers are far lower;
see ``tests/hostile/README.md``) and under 100 MB. The files are generated in ``tmp_path``:
none of them is kept in the tree, where other YAML tools could trip over them.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

if sys.platform == "win32":
    pytest.skip("measures child processes with the resource module (POSIX)", allow_module_level=True)

from ggl_cli.errors import OptionError, SceneError
from ggl_cli.io import yamlmarks
from ggl_cli.io.scene_files import declared_files
from ggl_cli.io.yamlmarks import YamlLimits, load_yaml_best_effort, load_yaml_text, load_yaml_with_marks

ROOT = Path(__file__).resolve().parents[1]
HEAD = "ggl: 1\ncamera: {position: [0, 0, 5]}\n"          # lines 1-2 of every hostile scene
MAX_SECONDS = 5.0                # generous for a shared 2-core CI machine; measured: 0.4-0.8 s
MAX_PEAK_MB = 100.0


def laughs(levels: int = 9, fan: int = 9) -> str:
    """The classic "billion laughs": ``levels`` anchors, each ``fan`` aliases of the one before."""
    lines = ["a0: &a0 [" + ", ".join(['"lol"'] * fan) + "]"]
    for i in range(1, levels + 1):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * fan) + "]")
    return HEAD + "\n".join(lines) + "\n"


def object_bomb(levels: int = 9, fan: int = 9) -> str:
    """Laughs through ``objects`` and ``children``: what the watcher's file listing walks."""
    lines = ["x0: &o0 [" + ", ".join(["{mesh: m.obj}"] * fan) + "]"]
    for i in range(1, levels + 1):
        lines.append(f"x{i}: &o{i} [" + ", ".join([f"{{mesh: cube, children: *o{i - 1}}}"] * fan) + "]")
    return HEAD + "\n".join(lines) + f"\nobjects: *o{levels}\n"


def alias_chain(n: int = 2000) -> str:
    """Each anchor holds an alias of the one before: aliases nested ``n`` deep."""
    return HEAD + "c0: &c0 [x]\n" + "".join(f"c{i}: &c{i} [*c{i - 1}]\n" for i in range(1, n))


def fan_out(size: int = 1000, uses: int = 100_000) -> str:
    """One anchor of ``size`` nodes used ``uses`` times in one list."""
    return HEAD + "big: &big [" + ", ".join(["0"] * size) + "]\nfan: [" + ", ".join(["*big"] * uses) + "]\n"


def deep_flow(n: int = 10_000) -> str:
    return HEAD + "x: " + "[" * n + "]" * n + "\n"


def deep_flow_lines(n: int = 10_000) -> str:
    """Nested flow sequences one per line (libyaml's own look-ahead stops at 1,000 on one line)."""
    return HEAD + "x:\n" + " [\n" * n + " ]\n" * n


def deep_block(n: int = 200) -> str:
    return HEAD + "x:\n" + "".join(" " * i + "k:\n" for i in range(1, n)) + " " * n + "v\n"


def long_line(chars: int = 8_000_000) -> str:
    return HEAD + "name: " + "x" * chars + "\n"


def recursive_objects() -> str:
    return HEAD + "objects: &o\n  - {mesh: cube, children: *o}\n"


# name: (writer(path), expected line, substring of the message)
def _text(make):
    return lambda p: p.write_text(make(), encoding="utf-8")


def _sparse(size: int):
    def write(p: Path) -> None:
        p.write_text(HEAD, encoding="utf-8")
        os.truncate(p, size)                 # a hole: costs no disk
    return write


HOSTILE = {
    "billion_laughs": (_text(laughs), 9, "GGL_YAML_MAX_NODES"),
    "laughs_through_objects": (_text(object_bomb), 9, "GGL_YAML_MAX_NODES"),
    "alias_chain": (_text(alias_chain), 36, "GGL_YAML_MAX_ALIAS_DEPTH"),
    "alias_fan_out": (_text(fan_out), 4, "GGL_YAML_MAX_NODES"),
    "nested_flow_10000": (_text(deep_flow), 3, "nest too deep"),
    "nested_flow_10000_lines": (_text(deep_flow_lines), 67, "GGL_YAML_MAX_DEPTH"),
    "nested_block": (_text(deep_block), 67, "GGL_YAML_MAX_DEPTH"),
    "recursive_alias": (_text(recursive_objects), 4, "recursive data is not allowed"),
    "sparse_1gb_file": (_sparse(1 << 30), 1, "GGL_YAML_MAX_BYTES"),
    "long_single_line": (_text(long_line), 3, "GGL_YAML_MAX_SCALAR"),
}

# Runs argv[1:] as its only child and reports the child's peak memory (RUSAGE_CHILDREN of a
# small fresh process: the child's own RUSAGE_SELF would include the RSS of the process that
# spawned it, here pytest). RLIMIT_AS (4 GiB, some 20x what a check needs) is only a backstop,
# so that a regression fails instead of eating the machine (before this loader, the billion
# laughs grew to 6 GB); so is the time limit (DRIVER_TIMEOUT, default 120 s).
DRIVER = r"""
import json, os, resource, subprocess, sys, time
def cap():
    resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))
t = time.perf_counter()
try:
    p = subprocess.run(sys.argv[1:], capture_output=True, text=True, preexec_fn=cap,
                       timeout=float(os.environ.get("DRIVER_TIMEOUT", "120")))
    rc, out, err = p.returncode, p.stdout, p.stderr
except subprocess.TimeoutExpired:
    rc, out, err = "timeout", "", ""
wall = time.perf_counter() - t
peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
peak_mb = peak / 1048576 if sys.platform == "darwin" else peak / 1024
print(json.dumps({"rc": rc, "stdout": out[-4000:], "stderr": err[-4000:], "wall": wall, "peak_mb": peak_mb}))
"""


def run_measured(*cmd: str, env: dict[str, str] | None = None) -> dict:
    """``cmd`` in a fresh driver process: exit code, output, wall time, peak MB."""
    proc = subprocess.run([sys.executable, "-c", DRIVER, *cmd], cwd=ROOT, capture_output=True, text=True,
                          timeout=180, env=dict(os.environ, **(env or {})))
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def run_check_measured(scene: Path, *extra: str, env: dict[str, str] | None = None) -> dict:
    """``ggl check SCENE`` measured by :func:`run_measured`."""
    return run_measured(sys.executable, "-m", "ggl_cli.cli.main", *extra, "check", str(scene), env=env)


@pytest.mark.parametrize("name", sorted(HOSTILE))
def test_hostile_scene_is_refused_fast_and_small(tmp_path, name):
    write, line, needle = HOSTILE[name]
    scene = tmp_path / f"{name}.yaml"
    write(scene)
    r = run_check_measured(scene)
    err = r["stderr"]
    assert r["rc"] == 2, err
    assert "Traceback" not in err and "Traceback" not in r["stdout"]
    assert err.startswith(f"{scene}:{line}:"), err[:300]
    assert needle in err, err[:300]
    assert len(err) < 400, err[:400]                  # one short line, never the hostile text
    assert r["wall"] < MAX_SECONDS, r
    assert r["peak_mb"] < MAX_PEAK_MB, r


def test_good_scene_baseline_for_the_numbers(tmp_path):
    """The same measurement for a good scene: the interpreter's own footprint."""
    scene = tmp_path / "ok.yaml"
    scene.write_text(HEAD, encoding="utf-8")
    r = run_check_measured(scene)
    assert r["rc"] == 0, r["stderr"]
    assert r["peak_mb"] < MAX_PEAK_MB, r


def test_limits_are_raised_with_the_environment(tmp_path):
    scene = tmp_path / "deep.yaml"
    scene.write_text(HEAD + "x:\n" + "".join(" " * i + "k:\n" for i in range(1, 80)) + " " * 80 + "v\n")
    r = run_check_measured(scene)
    assert r["rc"] == 2 and "GGL_YAML_MAX_DEPTH" in r["stderr"]
    r = run_check_measured(scene, env={"GGL_YAML_MAX_DEPTH": "100"})
    assert r["rc"] == 2 and "unknown key 'x'" in r["stderr"], r["stderr"]   # parsed; now the schema speaks
    r = run_check_measured(scene, env={"GGL_YAML_MAX_DEPTH": "lots"})
    assert r["rc"] == 2 and "GGL_YAML_MAX_DEPTH must be a whole number" in r["stderr"], r["stderr"]
    assert "Traceback" not in r["stderr"]


# -- the loader directly ---------------------------------------------------------------------

def _fails(text: str, needle: str, limits: YamlLimits | None = None) -> str:
    with pytest.raises(SceneError) as e:
        load_yaml_text(text, "s.yaml", limits)
    msg = e.value.format()
    assert needle in msg, msg
    return msg


def test_node_budget_counts_alias_expansions():
    # 9 aliases of 10 nodes (+ the 2 keys, the 2 lists, the anchor's 9 scalars) ...
    text = "a: &a [1, 2, 3, 4, 5, 6, 7, 8, 9]\nb: [" + ", ".join(["*a"] * 9) + "]\n"
    total = 1 + 1 + 10 + 1 + 1 + 9 * 10
    data, _ = load_yaml_text(text, "s.yaml", YamlLimits(max_nodes=total))
    assert data["b"][8] == list(range(1, 10))
    msg = _fails(text, "more than 103 nodes", YamlLimits(max_nodes=total - 1))
    assert msg.startswith("s.yaml:2:37: b[8]: ")


def test_aliases_share_their_anchor_and_marks_point_into_it():
    text = "m: &m {diffuse: [1, 0, 0], shininess: 8}\nobjects:\n  - {material: *m}\n  - {material: *m}\n"
    data, marks = load_yaml_text(text, "s.yaml")
    a, b = data["objects"][0]["material"], data["objects"][1]["material"]
    assert a is b is data["m"]                       # no copy per use
    assert marks.find(("objects", 1, "material")) == (4, 16)           # the *m itself
    assert marks.find(("objects", 1, "material", "shininess")) == (1, 39)   # inside the anchor
    assert marks.find(("objects", 1, "material", "shininess"), prefer_key=True) == (1, 28)
    assert marks.find(("objects", 1, "material", "nope", 3)) == (4, 16)


def test_merge_keys_own_keys_win_and_duplicates_are_errors():
    text = "base: &b {x: 1, y: 2}\nother: &o {y: 3, z: 4}\nm:\n  <<: [*b, *o]\n  x: 9\n"
    data, marks = load_yaml_text(text, "s.yaml")
    assert data["m"] == {"x": 9, "y": 2, "z": 4}
    assert marks.find(("m", "z")) == (2, 21) and marks.find(("m", "x")) == (5, 6)
    _fails("a: 1\nb: 2\na: 3\n", "s.yaml:3:1: a: duplicate key 'a'")
    _fails("m: {<<: {a: 1}, <<: {b: 2}}\n", "duplicate key '<<'")
    _fails("m: {<<: 3}\n", "expected a mapping or list of mappings for merging")


@pytest.mark.parametrize("text, needle", [
    ("a: &a [*a]\n", "s.yaml:1:8: a[0]: alias '*a' is inside its own anchor"),
    ("a: *nope\n", "found undefined alias 'nope'"),
    ("a: &x 1\nb: &x 2\n", "found duplicate anchor 'x'"),
    ("a: !!int abc\n", "s.yaml:1:4: a: cannot read 'abc' as !!int"),
    ("a: !!python/object/apply:os.system [ls]\n", "could not determine a constructor"),
    ("a: !!python/name:os.system\n", "could not determine a constructor"),
    ("? [a, b]\n: 1\n", "mapping keys must be plain values"),
    ("k: &k [1]\n*k : 2\n", "mapping keys must be plain values"),
    ("a: 1\n---\nb: 2\n", "expected a single document in the stream"),
    ("a: b\x00c\n", "s.yaml:1:5: YAML syntax error: unacceptable character #x0000"),
])
def test_other_yaml_errors(text, needle):
    _fails(text, needle)


def test_every_limit_has_its_own_message():
    _fails("a: [[[1]]]\n", "s.yaml:1:6: a[0][0]: collections nest more than 3 levels deep", YamlLimits(max_depth=3))
    _fails("a: &a [[1]]\nb: [*a]\n", "collections nest more than 3 levels deep through aliases",
           YamlLimits(max_depth=3))
    _fails("a: &a [1]\nb: &b [*a]\nc: [*b]\n", "s.yaml:3:5: c[0]: aliases nest more than 1 deep",
           YamlLimits(max_alias_depth=1))
    _fails("a: 12345\n", "s.yaml:1:4: a: a single value of 5 characters; the limit is 4", YamlLimits(max_scalar=4))
    _fails("a: 1\n", "scene file is 5 bytes; the limit is 4 bytes", YamlLimits(max_bytes=4))


def test_limits_from_env():
    assert YamlLimits.from_env({}) == YamlLimits()
    lim = YamlLimits.from_env({"GGL_YAML_MAX_NODES": "10_000_000", "GGL_YAML_MAX_DEPTH": " 128 "})
    assert lim.max_nodes == 10_000_000 and lim.max_depth == 128 and lim.max_bytes == 64 * 1024 * 1024
    for bad in ("0", "-1", "1e6", "many"):
        with pytest.raises(OptionError):
            YamlLimits.from_env({"GGL_YAML_MAX_BYTES": bad})


def test_file_size_is_checked_before_reading(tmp_path, monkeypatch):
    scene = tmp_path / "huge.yaml"
    scene.write_text(HEAD)
    os.truncate(scene, 1 << 40)                       # 1 TiB, sparse
    t = time.perf_counter()
    with pytest.raises(SceneError) as e:
        load_yaml_with_marks(scene)
    assert time.perf_counter() - t < 0.5
    assert e.value.format() == (f"{scene}:1: scene file is 1,099,511,627,776 bytes; the limit is 64 MiB "
                                "(raise it with GGL_YAML_MAX_BYTES)")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_scene_file_that_is_a_fifo_or_device_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "scene.yaml"
    os.mkfifo(fifo)
    for p, what in ((fifo, "a FIFO"), (Path("/dev/zero"), "a character device")):
        if not p.exists():
            continue
        with pytest.raises(SceneError) as e:
            load_yaml_with_marks(p)
        assert what in e.value.format()
        assert load_yaml_best_effort(p) is None


def test_scene_dict_path_of_the_pytest_plugin_is_protected():
    """The plugin dumps a scene dict with ``yaml.safe_dump`` (shared objects become anchors)
    and loads it with ``load_yaml_text``: a dict built from shared lists is a bomb too."""
    bomb: list = ["lol"] * 9
    for _ in range(9):
        bomb = [bomb] * 9
    text = yaml.safe_dump({"ggl": 1, "camera": {"position": [0, 0, 5]}, "x": bomb}, sort_keys=False)
    assert len(text) < 2000
    t = time.perf_counter()
    _fails(text, "GGL_YAML_MAX_NODES")
    assert time.perf_counter() - t < 1.0
    shared = {"diffuse": [1, 0, 0]}
    ok = {"ggl": 1, "camera": {"position": [0, 0, 5]}, "materials": {"a": shared, "b": shared}}
    assert load_yaml_text(yaml.safe_dump(ok), "s.yaml")[0] == ok


def test_best_effort_load_for_the_watcher(tmp_path):
    """What the watcher lists for a broken scene: the same limits, never raising, lenient
    about duplicate keys; and a bomb through ``objects``/``children`` gives nothing to walk."""
    bomb = tmp_path / "bomb.yaml"
    bomb.write_text(object_bomb())
    t = time.perf_counter()
    assert load_yaml_best_effort(bomb) is None
    assert time.perf_counter() - t < 1.0
    dup = tmp_path / "dup.yaml"
    dup.write_text(HEAD + "objects:\n  - {mesh: a.obj}\nobjects:\n  - {mesh: b.obj}\n")
    data = load_yaml_best_effort(dup)
    assert [f.written for f in declared_files(data, tmp_path)] == ["b.obj"]
    assert load_yaml_best_effort(tmp_path / "missing.yaml") is None
    broken = tmp_path / "broken.yaml"
    broken.write_text("a: [1, 2\n")
    assert load_yaml_best_effort(broken) is None


def test_watch_referenced_files_survives_an_alias_bomb(tmp_path):
    """``watch/worker.referenced_files`` on a bomb through ``objects``: fast, small, nothing
    listed (in a child with a time and memory limit, so a regression fails instead of hanging)."""
    bomb = tmp_path / "bomb.yaml"
    bomb.write_text(object_bomb())
    code = ("import sys, time; from pathlib import Path\n"
            "from ggl_cli.watch.worker import referenced_files\n"
            "t = time.perf_counter(); files = referenced_files(Path(sys.argv[1]))\n"
            "print(len(files), time.perf_counter() - t)")
    r = run_measured(sys.executable, "-c", code, str(bomb), env={"DRIVER_TIMEOUT": "30"})
    assert r["rc"] != "timeout", "referenced_files did not finish within 30 s on an alias bomb"
    assert r["rc"] == 0, r["stderr"][-1000:]
    count, seconds = r["stdout"].split()
    assert count == "0" and float(seconds) < 1.0 and r["peak_mb"] < MAX_PEAK_MB, r


@pytest.mark.slow
def test_real_scenes_and_a_100k_object_scene_still_load(tmp_path):
    for p in sorted((ROOT / "scenes").glob("*.yaml")):
        load_yaml_with_marks(p)
    lines = [HEAD.rstrip("\n"), "objects:"]
    for i in range(100_000):
        lines.append(f"  - {{name: o{i}, mesh: cube, position: [{i % 300}, 0, {i // 300}], "
                     f"rotation: [0, {i % 360}, 0]}}")
    scene = tmp_path / "big.yaml"
    scene.write_text("\n".join(lines) + "\n")
    data, marks, _ = load_yaml_with_marks(scene)
    assert len(data["objects"]) == 100_000
    assert marks.find(("objects", 99_999, "position", 2)) == (100_003, 50)


def test_flat_marks_are_still_available():
    _, marks = load_yaml_text("a: {b: [1, 2]}\nc: &c [x]\nd: *c\n", "s.yaml")
    assert marks.values[("a", "b", 1)] == (1, 12) and marks.keys[("a", "b")] == (1, 5)
    assert marks.values[("d",)] == (3, 4) and marks.values[("d", 0)] == (2, 8)
    legacy = yamlmarks.Marks(values={("x",): (3, 4)}, keys={("x",): (3, 1)})
    assert legacy.find(("x", 0)) == (3, 4) and legacy.find(("x",), prefer_key=True) == (3, 1)


@pytest.mark.gpu
def test_batch_render_refuses_the_bomb_and_renders_the_rest(tmp_path):
    """``ggl render A B --out-dir``: the batch workers parse with the same loader."""
    (tmp_path / "bomb.yaml").write_text(laughs())
    (tmp_path / "good.yaml").write_text("ggl: 1\noutput: {width: 16, height: 12, samples: 1}\n"
                                        "camera: {position: [0, 2, 5]}\nobjects:\n  - {mesh: cube}\n")
    proc = subprocess.run([sys.executable, "-m", "ggl_cli.cli.main", "render", "bomb.yaml", "good.yaml",
                           "--out-dir", "out"], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert "bomb.yaml:9:" in proc.stderr and "GGL_YAML_MAX_NODES" in proc.stderr and "Traceback" not in proc.stderr
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["good.png"]
