"""``ggl test``: golden-image tests of scenes. Only options, printing and exit codes live here;
the work is :mod:`ggl_cli.golden.runner`'s.

Exit codes: 0 every scene passed (or its golden was updated), 1 a scene differs or has no
golden, 2 bad input (a scene or golden that cannot be read, a bad option, a ``test.frames``
entry outside the clip), 3 no usable OpenGL. Scene errors do not stop the run; the highest
code wins at the end. An animated scene is one line per chosen frame
(``scenes/spin.yaml [frame 12]``), its goldens ``DIR/<stem>.frame_0012.png``.
"""

from __future__ import annotations

from pathlib import Path

import typer

_LABEL = {"pass": "pass", "fail": "FAIL", "missing": "MISSING", "updated": "updated", "error": "ERROR"}


def _print_run(run) -> None:
    for r in run.results:
        label = _LABEL[r.status]
        what = f"{r.scene}" if r.frame is None else f"{r.scene} [frame {r.frame}]"
        if r.status == "error":
            typer.echo(f"{label:<8} {what}")
            for line in r.summary().splitlines():
                typer.echo(f"  {line}")
            continue
        typer.echo(f"{label:<8} {what}: {r.summary()}")
    mism = run.renderer_warnings()
    if mism:
        typer.echo(f"warning: {len(mism)} golden(s) were made with a different GL implementation "
                   f"than this one ({run.renderer}); small differences may be legitimate "
                   f"(see --renderer-goldens):", err=True)
        for name, text in mism[:10]:
            typer.echo(f"  {name}: {text}", err=True)
        if len(mism) > 10:
            typer.echo(f"  ... and {len(mism) - 10} more", err=True)
    c = run.counts()
    parts = [f"{c[s]} {s}" for s in ("pass", "fail", "missing", "updated", "error") if c[s]]
    scenes = len({r.scene for r in run.results})
    what = (f"{c['total']} scene(s)" if all(r.frame is None for r in run.results)
            else f"{c['total']} image(s) of {scenes} scene(s)")      # frames of animated scenes
    typer.echo(f"{what}: {', '.join(parts)} ({run.renderer}, {run.seconds:.1f} s)")


def test(
    scenes: list[Path] = typer.Argument(..., help="scene files, or directories of *.yaml scenes"),
    goldens: Path = typer.Option(..., "--goldens", "-g", help="folder of golden PNGs (DIR/<scene-stem>.png; "
                                 "DIR/<scene-stem>.frame_0012.png for frame 12 of an animated scene)"),
    update: bool = typer.Option(False, "--update",
                                help="write missing and failing goldens (passing ones are left alone)"),
    threshold: int | None = typer.Option(None, "--threshold", min=0, max=255,
                                            help="a pixel fails when a channel differs by more than N/255 "
                                                 "(default: the scene's test: block, else 5)"),
    max_failed: float | None = typer.Option(None, "--max-failed", min=0.0, max=1.0,
                                               help="a scene fails when more than this fraction of pixels fail "
                                                    "(default: the scene's test: block, else 0.001)"),
    blob_threshold: int | None = typer.Option(None, "--blob-threshold", min=0, max=255,
                                              help="compactness test: pixels differing by more than N/255 "
                                                   "must not hold a whole erosion square; 0: off "
                                                   "(default: the scene's test: block, else 32)"),
    blob_erode: int | None = typer.Option(None, "--blob-erode", min=0, max=64,
                                          help="compactness test: edge of the erosion square in pixels; "
                                               "0: off (default: the scene's test: block, else 3)"),
    report: Path | None = typer.Option(None, "--report", help="write DIR/report.html and DIR/results.json "
                                          "(default: ggl-report/, only when a scene did not pass)"),
    no_report: bool = typer.Option(False, "--no-report", help="never write the HTML/JSON report"),
    junit: Path | None = typer.Option(None, "--junit", help="write JUnit XML to FILE"),
    renderer_goldens: bool = typer.Option(False, "--renderer-goldens",
                                          help="look in DIR/<renderer-slug>/ first, then DIR/; --update "
                                               "writes into DIR/<renderer-slug>/"),
    no_flip: bool = typer.Option(False, "--no-flip", help="skip the FLIP metric in reports"),
    strict: bool = typer.Option(False, "--strict", help="treat asset warnings as errors"),
    no_cache: bool = typer.Option(False, "--no-cache", help="bypass the on-disk mesh cache"),
    views: int = typer.Option(1, "--views", min=1, max=360, help="model files: golden-test N turntable "
                              "views each (DIR/<model-stem>.frame_0000.png ...) instead of one"),
    size: str | None = typer.Option(None, "--size", metavar="WxH", help="model files: the image size "
                                    "[default: 640x480]"),
) -> None:
    """Render scenes (or model files, each in its default scene) and compare them with golden
    images (exit 1 on any mismatch)."""
    from ..errors import GglError, OptionError
    from .common import fail

    if report is not None and no_report:
        raise fail(OptionError("use either --report DIR or --no-report, not both"))
    try:
        from ..golden.runner import DEFAULT_REPORT_DIR, GoldenRunner, TestOptions, expand_scenes, write_outputs
        options = TestOptions(goldens=goldens, update=update, threshold=threshold,
                              max_failed=max_failed, renderer_goldens=renderer_goldens,
                              strict=strict, use_cache=not no_cache,
                              blob_threshold=blob_threshold, blob_erode=blob_erode)
        files = expand_scenes(scenes)
        from ..io.model_scene import is_model_file, set_model_options
        if any(is_model_file(f) for f in files):       # model files: their scene's size and views
            set_model_options(size, False, views)
        with GoldenRunner(options) as runner:
            run = runner.run(files)
        for w in run.warnings:
            typer.echo(f"warning: {w}", err=True)
        _print_run(run)
        report_dir = report
        if report_dir is None and not no_report and any(r.failed for r in run.results):
            report_dir = DEFAULT_REPORT_DIR
        written = write_outputs(run, None if no_report else report_dir, junit,
                                compute_flip=not no_flip)
    except typer.Exit:
        raise
    except GglError as exc:
        exit_ = fail(exc)
        if exc.exit_code == 3:
            typer.echo("(run `ggl doctor` to see what this machine's OpenGL lacks)", err=True)
        raise exit_ from None
    except Exception as exc:
        raise fail(exc) from None
    if written.report is not None:
        typer.echo(f"report: {written.report}", err=True)
    if written.junit is not None:
        typer.echo(f"junit: {written.junit}", err=True)
    raise typer.Exit(run.exit_code)
