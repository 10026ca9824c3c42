"""Batch rendering benchmark: 20 showcase-sized scenes, ``--jobs 2`` against ``--jobs 1``.

Both are whole ``ggl render a.yaml ... --out-dir DIR --jobs N`` processes, timed in the same
run and alternated (jobs 1, jobs 2, jobs 1, jobs 2, ...) so machine drift hits both; the
median of each is reported with the ratio (jobs 2 / jobs 1; below 1 is a speed-up; on two
free cores the floor is about 0.5 plus the cost of spawning a second worker). The outputs of
both are checked byte for byte.

The scenes are copies of ``scenes/showcase.yaml`` (in a temp dir that links ``assets/``, so
its relative paths still resolve) when it renders on this checkout, else of
``scenes/fig_point_highlight.yaml`` at 640x480.

Run: .venv/bin/python benchmarks/bench_batch.py [--scenes 20] [--repeat 3] [--jobs 2] [--size WxH]
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]


def ggl_cmd() -> list[str]:
    exe = Path(sys.executable).with_name("ggl")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "ggl_cli.cli.main"]


def make_scenes(tmp: Path, count: int, size: tuple[int, int] | None = None) -> tuple[list[Path], str]:
    """``count`` scene copies under tmp/scenes (at ``size`` when given); returns them and
    what they are."""
    scenes_dir = tmp / "scenes"
    scenes_dir.mkdir()
    os.symlink(ROOT / "assets", tmp / "assets")          # ../assets/... from the copies
    showcase = ROOT / "scenes" / "showcase.yaml"
    source, what = None, ""
    if showcase.is_file():
        probe = scenes_dir / "probe.yaml"
        shutil.copyfile(showcase, probe)
        r = subprocess.run(ggl_cmd() + ["render", str(probe), "-o", str(tmp / "probe.png")],
                           capture_output=True, text=True)
        probe.unlink()
        if r.returncode == 0:
            source, what = showcase.read_text(encoding="utf-8"), "scenes/showcase.yaml"
        else:
            reason = (r.stderr.strip().splitlines() or ["?"])[-1]
            print(f"note: showcase.yaml does not render on this checkout ({reason}); "
                  f"using fig_point_highlight at 640x480", file=sys.stderr)
    if source is None:
        data = yaml.safe_load((ROOT / "scenes" / "fig_point_highlight.yaml").read_text(encoding="utf-8"))
        data.setdefault("output", {}).update(width=640, height=480)
        source, what = yaml.safe_dump(data, sort_keys=False), "fig_point_highlight.yaml at 640x480"
    if size is not None:
        data = yaml.safe_load(source)
        data.setdefault("output", {}).update(width=size[0], height=size[1])
        source = yaml.safe_dump(data, sort_keys=False)
        what = what.replace(" at 640x480", "") + f" at {size[0]}x{size[1]}"
    files = []
    for i in range(count):
        p = scenes_dir / f"scene_{i:02d}.yaml"
        p.write_text(source, encoding="utf-8")
        files.append(p)
    return files, what


def run_batch(scenes: list[Path], out: Path, jobs: int) -> float:
    if out.exists():
        shutil.rmtree(out)
    t = time.perf_counter()
    r = subprocess.run(ggl_cmd() + ["render", *map(str, scenes), "--out-dir", str(out),
                                    "--jobs", str(jobs)], capture_output=True, text=True)
    dt = time.perf_counter() - t
    if r.returncode != 0:
        raise SystemExit(f"ggl render --jobs {jobs} failed ({r.returncode}):\n{r.stderr}")
    return dt


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", type=int, default=20)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--size", default=None, help="WxH to render every scene at instead")
    args = ap.parse_args(argv)
    size: tuple[int, int] | None = None
    if args.size:
        dims = [int(v) for v in args.size.lower().split("x")]
        size = (dims[0], dims[1])
    with tempfile.TemporaryDirectory(prefix="ggl-bench-batch-") as d:
        tmp = Path(d)
        scenes, what = make_scenes(tmp, args.scenes, size)
        t1, tn = [], []
        for _ in range(args.repeat):
            t1.append(run_batch(scenes, tmp / "out1", 1))
            tn.append(run_batch(scenes, tmp / f"out{args.jobs}", args.jobs))
        same = all((tmp / "out1" / p.name).read_bytes() == (tmp / f"out{args.jobs}" / p.name).read_bytes()
                   for p in (tmp / "out1").iterdir())
        m1, mn = statistics.median(t1), statistics.median(tn)
        print(f"batch of {args.scenes} x {what}, {os.cpu_count()} CPUs, {args.repeat} runs each")
        print(f"  --jobs 1          {m1:7.2f} s  ({', '.join(f'{t:.2f}' for t in t1)})")
        print(f"  --jobs {args.jobs:<10} {mn:7.2f} s  ({', '.join(f'{t:.2f}' for t in tn)})")
        print(f"  ratio jobs {args.jobs}/1   {mn / m1:7.2f}  (speed-up {m1 / mn:.2f}x)")
        print(f"  outputs identical {same}")
        return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
