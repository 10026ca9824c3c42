"""Rendering on a Dask cluster (``ggl render ... --scheduler``, CONTRACT.md "Scale-out").

Every check compares a cluster run with a local run of the same small scene, byte for byte:
a LocalCluster started in this process (two worker processes) renders a sequence folder, a
GIF, a batch (a failing scene included: same messages, same exit code), ``--aov`` and
``--resume``; each file reaches each worker once; files a dead worker took are sent again;
a scheduler and two workers started as separate processes (``dask scheduler``, ``dask
worker``) finish every frame when one worker is killed mid-run; ``local:2`` works. Hostile:
an unreachable or silent scheduler, a worker's address, bad ``--scheduler`` values and
options that do not go together: exit 2, one line naming the address, nothing written.
"""

from __future__ import annotations

import json
import logging
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

distributed = pytest.importorskip("distributed")

pytestmark = pytest.mark.gpu

BIN = Path(sys.executable).parent
GGL = BIN / "ggl"
DASK = BIN / "dask"
FRAMES = 6


def ggl(*args, cwd=None, timeout=180) -> subprocess.CompletedProcess:
    cmd = [str(GGL)] if GGL.exists() else [sys.executable, "-m", "ggl_cli.cli.main"]
    return subprocess.run(cmd + [str(a) for a in args], capture_output=True, text=True, timeout=timeout, cwd=cwd)


def _png(path: Path, rgb: np.ndarray) -> None:
    from ggl_cli.writers.image import encode_png
    path.write_bytes(encode_png(rgb.astype(np.uint8)))


def anim_scene(frames: int = FRAMES, width: int = 64, height: int = 48, samples: int = 4) -> dict:
    return {
        "ggl": 1,
        "output": {"width": width, "height": height, "samples": samples},
        "camera": {"position": [0, 1.2, 3.5], "target": [0, 0.5, 0]},
        "lights": [{"type": "point", "position": [1, 2, 2]}, {"type": "ambient", "color": [0.2, 0.2, 0.2]}],
        "materials": {"floor": {"diffuse": [0.8, 0.8, 0.8], "texture": "../assets/checker.png"}},
        "ground": {"size": 6, "material": "floor"},
        "objects": [{"name": "tri", "mesh": "../assets/tri.obj", "position": [0, 0, 0]}],
        "animation": {"fps": 24, "frames": frames, "tracks": [
            {"target": "objects.tri.rotation", "keys": [[0, [0, 0, 0]], [frames / 24, [0, 90, 0]]]}]},
    }


@pytest.fixture(scope="module")
def project(tmp_path_factory) -> Path:
    """scenes/anim.yaml reading ../assets/: a texture, an OBJ with its MTL and the MTL's texture."""
    root = tmp_path_factory.mktemp("project")
    (root / "scenes").mkdir()
    (root / "assets").mkdir()
    y, x = np.mgrid[0:16, 0:16]
    checker = np.where(((x // 4 + y // 4) % 2)[..., None] == 0, 230, 40) * np.ones(3)
    _png(root / "assets" / "checker.png", checker)
    _png(root / "assets" / "stripes.png", np.stack([x * 16, 255 - y * 16, np.full_like(x, 128)], -1))
    (root / "assets" / "tri.obj").write_text(
        "mtllib tri.mtl\nv -1 0 0\nv 1 0 0\nv 0 1.5 0\nvt 0 0\nvt 1 0\nvt 0.5 1\nvn 0 0 1\n"
        "usemtl skin\nf 1/1/1 2/2/1 3/3/1\n", encoding="utf-8")
    (root / "assets" / "tri.mtl").write_text("newmtl skin\nKd 1 1 1\nmap_Kd stripes.png\n", encoding="utf-8")
    (root / "scenes" / "anim.yaml").write_text(yaml.safe_dump(anim_scene()), encoding="utf-8")
    for i in range(3):
        still = anim_scene()
        del still["animation"]
        still["camera"]["position"] = [0.4 * i, 1.2, 3.5]
        (root / "scenes" / f"still{i}.yaml").write_text(yaml.safe_dump(still), encoding="utf-8")
    bad = anim_scene()
    del bad["animation"]
    bad["materials"]["floor"]["texture"] = "../assets/broken.png"
    (root / "assets" / "broken.png").write_bytes(b"\x89PNG\r\n\x1a\nnot really")
    (root / "scenes" / "broken.yaml").write_text(yaml.safe_dump(bad), encoding="utf-8")
    return root


@pytest.fixture(scope="module")
def cluster():
    """Two worker processes, one thread each, in this process's LocalCluster; its address."""
    from distributed import LocalCluster
    c = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                     host="127.0.0.1", silence_logs=logging.CRITICAL, env={"LP_NUM_THREADS": "1"})
    try:
        yield c
    finally:
        c.close()


@pytest.fixture(scope="module")
def local_frames(project, tmp_path_factory) -> dict[str, bytes]:
    """The reference: a local run's frames of scenes/anim.yaml."""
    out = tmp_path_factory.mktemp("local") / "frames"
    r = ggl("render", "scenes/anim.yaml", "-o", f"{out}/", "-q", cwd=project)
    assert r.returncode == 0, r.stderr
    return {p.name: p.read_bytes() for p in sorted(out.iterdir())}


def folder_bytes(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def infos(cluster) -> dict:
    from distributed import Client

    from ggl_cli.cluster.worker import worker_info
    with Client(cluster, set_as_default=False) as c:
        return c.run(worker_info)


# -- byte identity ------------------------------------------------------------------------

def test_sequence_folder_byte_identical_and_each_file_reaches_each_worker_once(project, cluster, local_frames,
                                                                               tmp_path):
    out = tmp_path / "frames"
    r = ggl("render", "scenes/anim.yaml", "-o", f"{out}/", "--scheduler", cluster.scheduler_address, cwd=project)
    assert r.returncode == 0, r.stderr
    assert f"rendering on 2 Dask workers at {cluster.scheduler_address}" in r.stderr
    assert f"wrote {FRAMES} frames to {out}/" in r.stderr
    got = folder_bytes(out)
    assert list(got) == [f"frame_{i:04d}.png" for i in range(FRAMES)]
    assert got == local_frames
    # a second run of the same scene: each worker gets each file at most once in the run (from
    # the client's scatter or from the other worker), and stores none of them twice
    before = infos(cluster)
    r = ggl("render", "scenes/anim.yaml", "-o", f"{tmp_path / 'again'}/", "--scheduler", cluster.scheduler_address,
            "-q", cwd=project)
    assert r.returncode == 0, r.stderr
    assert folder_bytes(tmp_path / "again") == local_frames
    from ggl_cli.cluster.bundle import file_sha
    shas = {file_sha(project / "assets" / n)[0] for n in ("checker.png", "stripes.png", "tri.obj", "tri.mtl")}
    shas.add(file_sha(project / "scenes" / "anim.yaml")[0])
    after = infos(cluster)
    assert len(after) == 2
    for worker, info in after.items():
        assert before[worker]["renders"] > 0               # both workers rendered
        assert shas <= set(info["stored"])                 # every file there, each written once
        assert all(info["stored"][s] == 1 for s in shas)
        for s in shas:                                     # Dask moved it at most once this run
            assert info["fetched"].get(s, 0) - before[worker]["fetched"].get(s, 0) <= 1


def test_gif_and_still_byte_identical(project, cluster, tmp_path):
    for args in (["-o", tmp_path / "{}.gif"], ["--frame", "3", "-o", tmp_path / "{}.png"]):
        local = [str(a).format("local") for a in args]
        remote = [str(a).format("remote") for a in args]
        r = ggl("render", "scenes/anim.yaml", *local, "-q", cwd=project)
        assert r.returncode == 0, r.stderr
        r = ggl("render", "scenes/anim.yaml", *remote, "-q", "--scheduler", cluster.scheduler_address, cwd=project)
        assert r.returncode == 0, r.stderr
        assert Path(remote[-1]).read_bytes() == Path(local[-1]).read_bytes()


def test_batch_byte_identical_with_the_same_failure(project, cluster, tmp_path):
    scenes = ["scenes/still0.yaml", "scenes/broken.yaml", "scenes/anim.yaml", "scenes/still1.yaml"]
    a = ggl("render", *scenes, "--out-dir", tmp_path / "local", cwd=project)
    b = ggl("render", *scenes, "--out-dir", tmp_path / "remote", "--scheduler", cluster.scheduler_address,
            cwd=project)
    assert a.returncode == b.returncode == 2
    error = [ln for ln in a.stderr.splitlines() if "broken.png" in ln]
    assert len(error) == 1 and error[0].startswith(str(project / "assets" / "broken.png"))
    assert error == [ln for ln in b.stderr.splitlines() if "broken.png" in ln]     # the same line
    assert "rendered 3 of 4 scenes" in b.stderr and "1 failed" in b.stderr and "2 workers" in b.stderr
    names = sorted(p.name for p in (tmp_path / "local").iterdir())
    assert names == ["anim", "still0.png", "still1.png"]
    assert sorted(p.name for p in (tmp_path / "remote").iterdir()) == names
    for n in ("still0.png", "still1.png"):
        assert (tmp_path / "remote" / n).read_bytes() == (tmp_path / "local" / n).read_bytes(), n
    assert folder_bytes(tmp_path / "remote" / "anim") == folder_bytes(tmp_path / "local" / "anim")


def test_warnings_and_errors_read_as_locally(project, cluster, tmp_path):
    """A worker's messages name the client's paths, as the scene spells them."""
    (project / "scenes" / "nomtl.obj").write_text("mtllib gone.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
                                                  encoding="utf-8")
    scene = anim_scene()
    del scene["animation"]
    scene["objects"] = [{"mesh": "nomtl.obj"}]
    (project / "scenes" / "warn.yaml").write_text(yaml.safe_dump(scene), encoding="utf-8")
    scene["output"]["samples"] = 16               # beyond llvmpipe's 4: an error only a GL context finds
    (project / "scenes" / "samples.yaml").write_text(yaml.safe_dump(scene), encoding="utf-8")
    for name in ("warn.yaml", "broken.yaml", "samples.yaml"):
        a = ggl("render", name, "-o", tmp_path / f"a_{name}.png", "-q", cwd=project / "scenes")
        b = ggl("render", name, "-o", tmp_path / f"b_{name}.png", "-q", "--scheduler", cluster.scheduler_address,
                cwd=project / "scenes")
        assert a.returncode == b.returncode, (a.stderr, b.stderr)
        assert a.stderr == b.stderr and a.stderr.strip()
        assert "/tmp" not in b.stderr.replace(str(project), "")      # no worker path leaks
    assert not (tmp_path / "b_broken.yaml.png").exists()


def test_aov_and_resume_on_the_cluster(project, cluster, local_frames, tmp_path):
    a = ggl("render", "scenes/anim.yaml", "-o", f"{tmp_path / 'la'}/", "--aov", "depth,id", "--frames", "1:3", "-q",
            cwd=project)
    assert a.returncode == 0, a.stderr
    b = ggl("render", "scenes/anim.yaml", "-o", f"{tmp_path / 'ra'}/", "--aov", "depth,id", "--frames", "1:3", "-q",
            "--scheduler", cluster.scheduler_address, cwd=project)
    assert b.returncode == 0, b.stderr
    assert folder_bytes(tmp_path / "ra") == folder_bytes(tmp_path / "la")
    assert len(folder_bytes(tmp_path / "ra")) == 2 * 4          # frame, depth, id PNG and id JSON
    out = tmp_path / "resumed"
    r = ggl("render", "scenes/anim.yaml", "-o", f"{out}/", "--frames", "0:2", "-q", "--scheduler",
            cluster.scheduler_address, cwd=project)
    assert r.returncode == 0, r.stderr
    r = ggl("render", "scenes/anim.yaml", "-o", f"{out}/", "--resume", "--scheduler", cluster.scheduler_address,
            cwd=project)
    assert r.returncode == 0, r.stderr
    assert f"resume: 2 of {FRAMES} frames already complete" in r.stderr
    assert folder_bytes(out) == local_frames


def test_shared_folders_and_symlinks(project, cluster, tmp_path):
    """Assets reached through a symlinked folder (an OBJ's MTL is found beside its real path)
    travel and render as locally; in a --shared folder they are read in place, never stored by
    a worker; with the scene shared too, nothing travels."""
    from ggl_cli.cluster.bundle import file_sha
    real = tmp_path / "library"
    real.mkdir()
    for name in ("checker.png", "stripes.png", "tri.obj"):
        (real / name).write_bytes((project / "assets" / name).read_bytes())
    shot = tmp_path / "shot"
    (shot / "scenes").mkdir(parents=True)
    (shot / "assets").symlink_to(real)
    (shot / "scenes" / "anim.yaml").write_text((project / "scenes" / "anim.yaml").read_text(), encoding="utf-8")

    def run(name: str, mtl_red: float, *extra) -> tuple[dict, dict]:
        (real / "tri.mtl").write_text(f"newmtl skin\nKd {mtl_red} 1 1\nmap_Kd stripes.png\n", encoding="utf-8")
        a = ggl("render", "scenes/anim.yaml", "-o", f"{tmp_path / ('local_' + name)}/", "--frames", "0:3", "-q",
                cwd=shot)
        b = ggl("render", "scenes/anim.yaml", "-o", f"{tmp_path / name}/", "--frames", "0:3", "-q",
                "--scheduler", cluster.scheduler_address, *extra, cwd=shot)
        assert a.returncode == b.returncode == 0, (a.stderr, b.stderr)
        assert a.stderr == b.stderr == ""                       # no missing-MTL warning
        assert folder_bytes(tmp_path / name) == folder_bytes(tmp_path / ("local_" + name))
        mtl = file_sha(real / "tri.mtl")[0]
        return folder_bytes(tmp_path / name), {w: mtl in i["stored"] for w, i in infos(cluster).items()}

    _, stored = run("linked", 0.3)
    assert any(stored.values())                                 # the MTL travelled (through the link)
    _, stored = run("shared", 0.6, "--shared", real)
    assert not any(stored.values())                             # read in place
    frames, stored = run("in_place", 0.9, "--shared", tmp_path)
    assert not any(stored.values()) and len(frames) == 3


# -- workers dying ------------------------------------------------------------------------

@pytest.mark.slow
def test_files_a_dead_worker_took_are_sent_again(project, cluster, local_frames):
    """Both workers busy; the worker holding the scattered files dies before the frame runs:
    Dask cancels the frame (lost dependencies), the client sends the files again and resubmits."""
    from ggl_cli.cluster.bundle import make_bundle
    from ggl_cli.cluster.client import Session, Task, parse_address
    from ggl_cli.cluster.worker import TaskSpec
    from ggl_cli.pipeline import load_scene
    parsed = load_scene(project / "scenes" / "anim.yaml")
    sources: dict = {}
    bundle = make_bundle(parsed, sources=sources)
    with Session(parse_address(cluster.scheduler_address), quiet=True) as session:
        c = session.client
        session.sources.update(sources)
        blockers = [c.submit(time.sleep, 2, workers=[w], pure=False) for w in c.scheduler_info()["workers"]]
        files = session.send(bundle)
        holders = {w for ws in c.who_has(list(files.values())).values() for w in ws}
        task = Task(session, TaskSpec(bundle), 4)
        victim = sorted(holders)[0]
        os.kill(c.run(os.getpid, workers=[victim])[victim], signal.SIGKILL)
        got = task.result()
        del blockers
    assert got["ok"], got
    assert got["data"] == local_frames["frame_0004.png"]
    assert task.attempts >= 2


def _wait_for(predicate, timeout: float, what: str):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        got = predicate()
        if got:
            return got
        time.sleep(0.01)
    raise AssertionError(f"timed out waiting for {what}")


@pytest.mark.slow
def test_separate_scheduler_and_workers_survive_a_killed_worker(project, tmp_path):
    frames = 48
    scene = project / "scenes" / "long.yaml"
    scene.write_text(yaml.safe_dump(anim_scene(frames, 240, 180, 4)), encoding="utf-8")
    local = tmp_path / "local"
    r = ggl("render", scene, "-o", f"{local}/", "-q")
    assert r.returncode == 0, r.stderr
    env = {**os.environ, "LP_NUM_THREADS": "1"}
    info = tmp_path / "scheduler.json"
    procs = []
    try:
        procs.append(subprocess.Popen([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                       "--scheduler-file", info], stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL, env=env))
        address = _wait_for(lambda: info.exists() and json.loads(info.read_text() or "{}").get("address"), 60,
                            "the scheduler")
        workers = [subprocess.Popen([DASK, "worker", address, "--nthreads", "1", "--no-nanny", "--no-dashboard",
                                     "--name", f"w{i}"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                    env=env) for i in range(2)]
        procs += workers
        from distributed import Client
        with Client(address, set_as_default=False, timeout=30) as c:
            c.wait_for_workers(2, timeout=60)
        out = tmp_path / "remote"
        run = subprocess.Popen([GGL, "render", scene, "-o", f"{out}/", "-q", "--scheduler", address],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        procs.append(run)
        _wait_for(lambda: out.is_dir() and len(list(out.glob("frame_*.png"))) >= 3, 120, "the first frames")
        assert run.poll() is None, "the run ended before a worker could be killed"
        workers[0].kill()                                   # SIGKILL, mid-run
        written_at_kill = len(list(out.glob("frame_*.png")))
        _, err = run.communicate(timeout=180)
        assert run.returncode == 0, err
        assert written_at_kill < frames
        assert folder_bytes(out) == folder_bytes(local)
        assert not list(out.glob(".*.tmp"))
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
            p.wait(30)


@pytest.mark.slow
def test_local_2_starts_and_closes_its_own_cluster(project, local_frames, tmp_path):
    out = tmp_path / "frames"
    r = ggl("render", "scenes/anim.yaml", "-o", f"{out}/", "--scheduler", "local:2", cwd=project)
    assert r.returncode == 0, r.stderr
    assert "rendering on 2 Dask workers at tcp://127.0.0.1:" in r.stderr
    assert folder_bytes(out) == local_frames
    assert "Traceback" not in r.stderr and "distributed." not in r.stderr and "warn" not in r.stderr
    import psutil
    left = [p.pid for p in psutil.process_iter(["cmdline"])
            if "ggl-local-cluster-" in " ".join(p.info["cmdline"] or ())]
    assert not left, "local workers left running"


@pytest.mark.slow
def test_ctrl_c_keeps_complete_frames_only(project, cluster, tmp_path):
    from ggl_cli.sequence.folder import is_complete
    scene = project / "scenes" / "many.yaml"
    scene.write_text(yaml.safe_dump(anim_scene(2000, 160, 120)), encoding="utf-8")
    out = tmp_path / "frames"
    run = subprocess.Popen([GGL, "render", scene, "-o", f"{out}/", "-q", "--scheduler", cluster.scheduler_address],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _wait_for(lambda: out.is_dir() and len(list(out.glob("frame_*.png"))) >= 3, 120, "the first frames")
        run.send_signal(signal.SIGINT)
        _, err = run.communicate(timeout=60)
    finally:
        if run.poll() is None:
            run.kill()
    assert run.returncode == 130, err
    frames = sorted(out.glob("frame_*.png"))
    assert err.strip() == (f"ggl: interrupted by SIGINT: {len(frames)} of 2000 frames complete in {out}/ "
                           f"(--resume renders the rest)")
    assert 3 <= len(frames) < 2000
    assert all(is_complete(f, 160, 120) for f in frames)
    assert not list(out.glob(".*.tmp"))


# -- hostile ------------------------------------------------------------------------------

def _assert_refused(r: subprocess.CompletedProcess, address: str, out: Path) -> None:
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and address in lines[0], r.stderr
    assert "Traceback" not in r.stderr
    assert not out.exists()


def test_unreachable_scheduler_is_exit_2_at_once(project, tmp_path):
    out = tmp_path / "never"
    t = time.monotonic()
    r = ggl("render", "scenes/anim.yaml", "-o", f"{out}/", "--scheduler", "tcp://127.0.0.1:1", cwd=project)
    assert time.monotonic() - t < 20
    _assert_refused(r, "tcp://127.0.0.1:1", out)
    assert "connection refused" in r.stderr
    r = ggl("render", "scenes/still0.yaml", "scenes/anim.yaml", "--out-dir", out, "--scheduler",
            "tcp://no-such-host.invalid:8786", cwd=project)
    _assert_refused(r, "tcp://no-such-host.invalid:8786", out)


@pytest.mark.slow
def test_silent_scheduler_is_exit_2_within_20_seconds(project, tmp_path):
    """A port that accepts connections and never answers (or answers garbage)."""
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(8)
    port = srv.getsockname()[1]
    held = []

    def accept():
        while True:
            try:
                conn, _ = srv.accept()
            except OSError:
                return
            held.append(conn)
    threading.Thread(target=accept, daemon=True).start()
    try:
        out = tmp_path / "never"
        t = time.monotonic()
        r = ggl("render", "scenes/anim.yaml", "-o", f"{out}/", "--scheduler", f"tcp://127.0.0.1:{port}", cwd=project)
        assert time.monotonic() - t < 20
        _assert_refused(r, f"tcp://127.0.0.1:{port}", out)
    finally:
        srv.close()
        for c in held:
            c.close()


def test_a_workers_address_is_not_the_scheduler(project, cluster, tmp_path):
    worker = sorted(cluster.workers.values(), key=lambda w: w.name)[0].worker_address
    out = tmp_path / "never"
    r = ggl("render", "scenes/anim.yaml", "-o", f"{out}/", "--scheduler", worker, cwd=project)
    _assert_refused(r, worker, out)
    assert "not the scheduler" in r.stderr


@pytest.mark.parametrize("args, message", [
    (["--scheduler", "local:0"], "local:N starts N local workers"),
    (["--scheduler", "http://example.com:8786"], "expected tcp://HOST:PORT"),
    (["--scheduler", "tcp://127.0.0.1:99999"], "expected tcp://HOST:PORT"),
    (["--shared", "."], "it needs --scheduler"),
    (["--scheduler", "local:2", "--jobs", "2"], "--jobs starts local processes"),
    (["--scheduler", "local:2", "--shared", "no-such-folder"], "--shared no-such-folder: not a folder"),
])
def test_bad_cluster_options(project, tmp_path, args, message):
    out = tmp_path / "never"
    r = ggl("render", "scenes/anim.yaml", "-o", f"{out}/", *args, cwd=project)
    assert r.returncode == 2, r.stderr
    assert r.stderr.startswith("ggl: ") and message in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not out.exists()


# -- what travels -------------------------------------------------------------------------

def test_bundle_lists_every_file_and_leaves_shared_ones(project):
    from ggl_cli.cluster.bundle import make_bundle
    from ggl_cli.pipeline import load_scene
    parsed = load_scene(project / "scenes" / "anim.yaml")
    b = make_bundle(parsed)
    assert b.root == str(project) and b.scene_rel == "scenes/anim.yaml"
    assert [f.rel for f in b.files] == ["assets/checker.png", "assets/stripes.png", "assets/tri.mtl",
                                        "assets/tri.obj", "scenes/anim.yaml"]
    assert all(f.size == (project / f.rel).stat().st_size for f in b.files)
    shared = make_bundle(parsed, [project / "assets"])
    assert [f.rel for f in shared.files] == ["scenes/anim.yaml"]
    assert shared.links == (("assets", str(project / "assets")),)
    assert make_bundle(parsed, [project]).in_place
    assert make_bundle(parsed).key == b.key != shared.key
