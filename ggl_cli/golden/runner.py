"""Running golden tests (``ggl test``) and comparing two image files (``ggl diff``).

Owns the domain side of both commands: expanding scene arguments, choosing each scene's
tolerance (CLI flag > the scene's ``test:`` block > the default rule), finding its golden
(``DIR/<stem>.png``, or ``DIR/<renderer-slug>/<stem>.png`` first with per-renderer goldens),
rendering every scene with one warm :class:`~ggl_cli.pipeline.Renderer`, turning each
render's :func:`~ggl_cli.golden.check.check_golden` verdict (the byte-equal fast path,
``--update`` writing only missing or failing goldens, the renderer mismatch warning) into
a report row, the run's exit code, and writing the run's reports (HTML + JSON,
JUnit, GitHub step summary). It returns values and raises typed errors; the CLI prints.

A scene that cannot be loaded or rendered does not stop the run: it ends as status
``error`` and the run's exit code becomes that error's code (2 for bad input, 3 for a GL
failure). Only an unusable OpenGL (:class:`~ggl_cli.errors.GpuUnavailable`) stops the run.

An animated scene is tested at the frames of its ``test: {frames: [...]}`` (default
``[0]``, :func:`golden_frames`): each chosen frame is its own golden
(``DIR/<stem>.frame_0012.png``, :func:`~ggl_cli.golden.check.sequence_frame_name`) and its
own result (``<stem> [frame 12]``); a frame outside the clip is a scene error (exit 2) at
``test.frames``. A still scene keeps ``DIR/<stem>.png``.
"""

from __future__ import annotations

import re
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from ggl_cli.errors import Diagnostic, GglError, GpuUnavailable, OptionError, SceneError
from ggl_cli.golden.compare import Tolerance

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np

    from ggl_cli.golden.compare import CompareResult
    from ggl_cli.golden.report import SceneResult
    from ggl_cli.pipeline import Renderer
    from ggl_cli.schema.validate import ParsedScene

#: File patterns a directory argument expands to (non-recursive, sorted by name).
SCENE_GLOBS: tuple[str, ...] = ("*.yaml",)
#: Where ``ggl test`` writes its report when something did not pass and --report is not given.
DEFAULT_REPORT_DIR = Path("ggl-report")


# -- inputs -------------------------------------------------------------------------------

def expand_scenes(inputs: Iterable[str | Path]) -> list[Path]:
    from ..io.model_scene import is_model_file
    """Scene files from files and directories (a directory gives its ``*.yaml``, sorted).

    A path that does not exist is kept (it ends as a per-scene ``error``); a directory
    without scenes, or two scenes with the same stem (they would share one golden), raise
    :class:`OptionError`.
    """
    out: list[Path] = []
    for raw in inputs:
        p = Path(raw)
        if p.is_dir():
            found = sorted({f for g in SCENE_GLOBS for f in p.glob(g) if f.is_file()})
            if not found:                  # a folder of model files: each with its default scene
                found = sorted(f for f in p.iterdir() if f.is_file() and is_model_file(f))
            if not found:
                raise OptionError(f"{p}: directory has no scene files ({', '.join(SCENE_GLOBS)}) "
                                  "or model files (.glb .gltf .obj .ply .stl)")
            out.extend(found)
        else:
            out.append(p)
    if not out:
        raise OptionError("no scenes given")
    seen: dict[str, Path] = {}
    unique: list[Path] = []
    for s in out:
        if s.stem in seen:
            if seen[s.stem].resolve() == s.resolve():
                continue            # the same file twice: test it once
            raise OptionError(f"{s}: same golden name as {seen[s.stem]} ({s.stem}.png); "
                              f"rename one of them")
        seen[s.stem] = s
        unique.append(s)
    return unique


def renderer_slug(renderer: str) -> str:
    """A folder name for a GL_RENDERER string: parenthesised details dropped, lower case.

    ``llvmpipe (LLVM 15.0.6, 256 bits)`` -> ``llvmpipe``;
    ``NVIDIA GeForce RTX 3080/PCIe/SSE2`` -> ``nvidia-geforce-rtx-3080-pcie-sse2``.
    """
    s = re.sub(r"\([^)]*\)", " ", renderer or "")
    s = re.sub(r"[^a-z0-9]+", "-", s.lower()).strip("-")
    return s[:80] or "unknown-renderer"


#: The rule's fields, in the order of :class:`~ggl_cli.golden.compare.Tolerance`.
TOLERANCE_FIELDS: tuple[str, ...] = ("pixel_threshold", "max_failed_fraction", "blob_threshold",
                                     "blob_erode")


def tolerance_for(settings: object | None, threshold: int | None = None,
                  max_failed: float | None = None, blob_threshold: int | None = None,
                  blob_erode: int | None = None) -> Tolerance:
    """The rule for one scene: each CLI value (when given) overrides the scene's ``test:``
    block, which overrides the default (5/255 on 0.1 %; no 3x3 blob over 32/255). Fields
    are taken one by one."""
    values = Tolerance().to_dict()
    if settings is not None:
        for name in TOLERANCE_FIELDS:
            values[name] = getattr(settings, name, values[name])
    given = dict(zip(TOLERANCE_FIELDS, (threshold, max_failed, blob_threshold, blob_erode)))
    values.update({k: v for k, v in given.items() if v is not None})
    return Tolerance(pixel_threshold=int(values["pixel_threshold"]),
                     max_failed_fraction=float(values["max_failed_fraction"]),
                     blob_threshold=int(values["blob_threshold"]),
                     blob_erode=int(values["blob_erode"]))


def golden_frames(parsed: ParsedScene, frames: Sequence[int] | None = None) -> list[int] | None:
    """The frames of a scene that golden tests compare: None for a still scene (one image,
    ``<stem>.png``); for an animated one ``frames`` (when given: the caller's choice), else
    its ``test: {frames: [...]}``, else ``[0]``, each once, in the order given.

    Raises :class:`~ggl_cli.errors.SceneError` (exit 2) at ``test.frames[i]`` for a frame
    outside the clip (``0..frame_count-1``; a still scene has frame 0 only). Loading a scene
    already checks its own ``test.frames`` so (``ggl check`` too); this repeats it for
    ``frames`` given by a caller (the ``ggl_scene_golden`` fixture's argument).
    """
    scene = parsed.scene
    settings = scene.test
    given = frames is not None
    chosen: list[int] | None = None
    if frames is not None:
        chosen = list(frames)
    elif settings is not None and settings.frames:
        chosen = list(settings.frames)
    from ..sequence.plan import clip_of
    clip = clip_of(scene)                    # a scene with shots: their sum
    count = clip.frames if clip is not None else 1
    problems = []
    for i, k in enumerate(chosen or []):
        if isinstance(k, bool) or not isinstance(k, int) or not 0 <= k < count:
            loc = ("test", "frames", i)
            line, col = (0, 0) if given else parsed.marks.find(loc)
            what = f"frame {k} is outside the clip (frames 0 to {count - 1})"   # as the validator says
            problems.append(Diagnostic(str(parsed.path), line, col,
                                       f"test.frames[{i}]" if not given else f"frames[{i}]", what))
    if problems:
        raise SceneError(problems)
    if clip is None:
        return None
    return list(dict.fromkeys(chosen or [0]))


def golden_metadata(renderer: Renderer, scene: Path) -> dict[str, str]:
    """What a golden records: ``renderer``, ``gl_version``, ``ggl_version``, ``scene`` (the
    same text chunks every image ggl writes carries: :func:`ggl_cli.pipeline.output_metadata`)."""
    from ggl_cli.pipeline import output_metadata
    return output_metadata(renderer, Path(scene))


# -- ggl test -----------------------------------------------------------------------------

@dataclass(frozen=True)
class TestOptions:
    """What ``ggl test`` was asked to do (a rule field None: not given on the command line)."""

    __test__ = False   # not a pytest test class

    goldens: Path
    update: bool = False
    threshold: int | None = None
    max_failed: float | None = None
    renderer_goldens: bool = False
    strict: bool = False
    use_cache: bool = True
    blob_threshold: int | None = None
    blob_erode: int | None = None

    def __post_init__(self) -> None:
        self.tolerance(None)                                   # validates (OptionError)
        if Path(self.goldens).exists() and not Path(self.goldens).is_dir():
            raise OptionError(f"{self.goldens}: --goldens is not a directory")

    def tolerance(self, settings: object | None) -> Tolerance:
        """The rule for a scene with the ``test:`` block ``settings`` (None: no block)."""
        return tolerance_for(settings, self.threshold, self.max_failed, self.blob_threshold,
                             self.blob_erode)


@dataclass
class TestRun:
    """The outcome of a run: one :class:`SceneResult` per scene, in the order tested."""

    __test__ = False

    results: list[SceneResult]
    codes: list[int]                 # per result: 0, 1 (fail/missing) or the error's exit code
    renderer: str
    gl_version: str
    slug: str
    warnings: list[str] = field(default_factory=list)   # asset warnings, "scene: message"
    seconds: float = 0.0

    @property
    def exit_code(self) -> int:
        """0 all passed (or updated); 1 a mismatch or missing golden; 2/3 a scene error
        (the highest code wins, so a bad scene is not hidden by a mismatch)."""
        return max(self.codes, default=0)

    def counts(self) -> dict[str, int]:
        from ggl_cli.golden.report import count_statuses
        return count_statuses(self.results)

    def renderer_warnings(self) -> list[tuple[str, str]]:
        return [(r.name, r.renderer_warning) for r in self.results if r.renderer_warning]


class GoldenRunner:
    """Tests scenes against goldens with one warm renderer (pass one in to share it)."""

    def __init__(self, options: TestOptions, renderer: Renderer | None = None):
        self.options = options
        self._own = renderer is None
        if renderer is None:
            from ggl_cli.pipeline import Renderer
            renderer = Renderer(strict=options.strict, use_cache=options.use_cache)
        self.renderer = renderer
        self._keys: dict[str, Path] = {}         # golden name -> the scene that has it, this run

    def close(self) -> None:
        if self._own:
            self.renderer.release()

    def __enter__(self) -> GoldenRunner:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- golden locations --------------------------------------------------------------

    def slug(self) -> str:
        return renderer_slug(self.renderer.gpu_info().renderer)

    def golden_candidates(self, stem: str) -> list[Path]:
        """Where the golden of ``stem`` is looked for, first match wins."""
        base = Path(self.options.goldens)
        if self.options.renderer_goldens:
            return [base / self.slug() / f"{stem}.png", base / f"{stem}.png"]
        return [base / f"{stem}.png"]

    def golden_target(self, stem: str) -> Path:
        """Where ``--update`` writes the golden of ``stem``."""
        return self.golden_candidates(stem)[0]

    # -- running -----------------------------------------------------------------------

    def run(self, scenes: Sequence[str | Path]) -> TestRun:
        """Test every scene (see the module docs); raises only for an unusable GPU."""
        t0 = time.perf_counter()
        info = self.renderer.gpu_info()          # GpuUnavailable stops the run here
        results: list[SceneResult] = []
        codes: list[int] = []
        warnings: list[str] = []
        self._keys.clear()
        for scene in scenes:
            for r, code, warns in self.test_scene_frames(Path(scene)):
                results.append(r)
                codes.append(code)
                warnings.extend(f"{w}" for w in warns)
        return TestRun(results=results, codes=codes, renderer=info.renderer,
                       gl_version=info.version, slug=renderer_slug(info.renderer),
                       warnings=warnings, seconds=time.perf_counter() - t0)

    def test_scene(self, scene: Path) -> tuple[SceneResult, int, list[str]]:
        """One scene: ``(result, exit code contribution, asset warnings)``; an animated
        scene's first chosen frame (:meth:`test_scene_frames` gives them all)."""
        return self.test_scene_frames(scene)[0]

    def test_scene_frames(self, scene: Path) -> list[tuple[SceneResult, int, list[str]]]:
        """One scene: ``(result, exit code contribution, asset warnings)`` for a still, or for
        each chosen frame of an animated scene (:func:`golden_frames`); a scene that does not
        load, or whose frames are not in its clip, is one ``error`` result."""
        from ggl_cli.golden.check import frame_label, sequence_frame_name
        from ggl_cli.golden.report import SceneResult
        from ggl_cli.pipeline import load_scene

        t0 = time.perf_counter()
        stem = scene.stem

        def error(exc: BaseException, code: int, name: str = stem, frame: int | None = None,
                  key: str | None = None) -> tuple[SceneResult, int, list[str]]:
            msg = exc.format() if isinstance(exc, GglError) else \
                f"{scene}: internal error: {type(exc).__name__}: {exc}"
            candidates = self.golden_candidates(key or stem)
            return (SceneResult(scene=scene, name=name, status="error", message=msg,
                                golden_path=_first_existing(candidates) or candidates[0],
                                duration_s=time.perf_counter() - t0, frame=frame, key=key), code, [])

        try:
            parsed = load_scene(scene)
            tol = self.options.tolerance(parsed.scene.test)
            frames = golden_frames(parsed)
        except GpuUnavailable:
            raise
        except GglError as exc:
            return [error(exc, exc.exit_code)]
        except Exception as exc:
            return [error(exc, 3)]
        meta = golden_metadata(self.renderer, scene)
        out: list[tuple[SceneResult, int, list[str]]] = []
        seen: set[str] = set()                   # a scene's warnings once, not once per frame
        for frame in (frames if frames is not None else [None]):
            t0 = time.perf_counter()
            key = stem if frame is None else sequence_frame_name(stem, frame)
            name = stem if frame is None else frame_label(stem, frame)
            owner = self._keys.setdefault(key, scene)
            if owner != scene:                   # a.yaml's frame 3 and a scene a.frame_0003.yaml
                out.append(error(OptionError(f"{scene}: golden {key}.png is also {owner}'s; rename one "
                                             f"of them"), 2, name, frame, key if frame is not None else None))
                continue
            try:
                result = self.renderer.render(parsed) if frame is None else self.renderer.render(parsed, frame=frame)
            except GpuUnavailable:
                raise
            except GglError as exc:
                out.append(error(exc, exc.exit_code, name, frame, key if frame is not None else None))
                continue
            except Exception as exc:
                out.append(error(exc, 3, name, frame, key if frame is not None else None))
                continue
            warns = [w for w in (d.format() for d in result.warnings) if w not in seen]
            seen.update(warns)
            r, code = judge_image(key, result.pixels, meta, tol, self.golden_candidates(key),
                                  self.golden_target(key), update=self.options.update, scene=scene)
            if frame is not None:
                r.name, r.frame, r.key = name, frame, key
            r.duration_s = time.perf_counter() - t0
            out.append((r, code, warns))
        return out

    def judge(self, scene: Path, pixels: np.ndarray, meta: dict[str, str], tol: Tolerance,
              candidates: list[Path]) -> tuple[SceneResult, int]:
        """Compare a render with its golden (and update it when asked)."""
        return judge_image(scene.stem, pixels, meta, tol, candidates,
                           self.golden_target(scene.stem), update=self.options.update,
                           scene=scene)


def _first_existing(paths: Iterable[Path]) -> Path | None:
    for p in paths:
        if p.is_file():
            return p
    return None


def judge_image(name: str, pixels: np.ndarray, meta: dict[str, str], tol: Tolerance,
                candidates: Sequence[Path], target: Path, *, update: bool,
                scene: Path | None = None) -> tuple[SceneResult, int]:
    """The verdict on one image against its golden (first existing of ``candidates``), as
    a report row: :func:`ggl_cli.golden.check.check_golden` does the work (byte-equal fast
    path, comparison under ``tol``; with ``update``, a missing, unreadable or failing
    golden is (re)written at ``target``, a passing one is never touched). No failure files
    are written here: the report saves them (:func:`ggl_cli.golden.report.write_report`).
    Returns ``(SceneResult, code)`` with code 0 (pass/updated), 1 (fail/missing) or 2
    (an unreadable golden without ``update``).
    """
    from ggl_cli.golden.check import check_golden
    from ggl_cli.golden.report import SceneResult

    scene = Path(scene) if scene is not None else Path(f"{name}.yaml")
    c = check_golden(pixels, candidates, tol, meta, name=name, update=update, target=target,
                     update_hint="run with --update")
    if c.status in ("pass", "fail") and not c.same_bytes:
        actual = expected = None              # the comparison carries both
    else:
        actual = pixels
        expected = pixels if c.same_bytes else None
    r = SceneResult(scene=scene, name=name, status=c.status, compare=c.compare,
                    actual=actual, expected=expected,
                    message="" if c.status == "fail" else c.message,
                    renderer_warning=c.renderer_warning, golden_path=c.golden_path)
    return r, c.exit_code


def run_golden_tests(inputs: Sequence[str | Path], options: TestOptions,
                     renderer: Renderer | None = None) -> TestRun:
    """Expand ``inputs`` and test every scene; the Python API behind ``ggl test``."""
    scenes = expand_scenes(inputs)
    with GoldenRunner(options, renderer) as runner:
        return runner.run(scenes)


@dataclass
class Written:
    """The files a run's reports went to (None: not written)."""

    report: Path | None = None
    junit: Path | None = None
    step_summary: Path | None = None


def write_outputs(run: TestRun, report_dir: Path | None, junit: Path | None, *,
                  step_summary: bool = True, compute_flip: bool = True) -> Written:
    """Write the HTML/JSON report into ``report_dir``, JUnit XML to ``junit`` and append the
    GitHub step summary (when ``$GITHUB_STEP_SUMMARY`` is set and ``step_summary``)."""
    from ggl_cli.golden.junit import write_junit
    from ggl_cli.golden.report import append_github_step_summary, write_report

    out = Written()
    if report_dir is not None:
        out.report = write_report(run.results, report_dir, compute_flip=compute_flip)
    if junit is not None:
        out.junit = write_junit(run.results, junit)
    if step_summary:
        out.step_summary = append_github_step_summary(run.results)
    return out


# -- ggl diff -----------------------------------------------------------------------------

@dataclass(eq=False)
class DiffOutcome:
    """``ggl diff``'s comparison of ``actual`` (A) with the reference ``expected`` (B)."""

    compare: CompareResult
    flip_mean: float | None
    diff_path: Path | None = None
    mask_path: Path | None = None
    blob_path: Path | None = None

    @property
    def exit_code(self) -> int:
        return 0 if self.compare.passed else 1


def _check_png_output(path: Path, what: str) -> None:
    if path.suffix.lower() != ".png":
        raise OptionError(f"{path}: {what} must be a .png file")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise OptionError(f"{path}: output folder {parent} does not exist")
    if path.is_dir():
        raise OptionError(f"{path}: is a directory")


def diff_files(a: str | Path, b: str | Path, tol: Tolerance | None = None, *,
               diff_out: str | Path | None = None, mask_out: str | Path | None = None,
               blob_out: str | Path | None = None, flip: bool = True) -> DiffOutcome:
    """Compare image ``a`` with the reference ``b`` under ``tol``; write the amplified
    difference to ``diff_out``, the failing-pixel mask to ``mask_out`` and the compactness
    test's picture (:meth:`~.compare.CompareResult.blob_image`) to ``blob_out`` when given.

    Missing or unreadable images raise :class:`~ggl_cli.errors.AssetError` (exit 2), a bad
    output path :class:`OptionError`; both are checked before anything is written."""
    from ggl_cli.golden.compare import compare_images, flip_mean, load_png, png_bytes
    from ggl_cli.golden.metadata import atomic_write_bytes

    outputs = ((diff_out, "-o/--output"), (mask_out, "--mask"), (blob_out, "--blob"))
    for out, what in outputs:
        if out is not None:
            _check_png_output(Path(out), what)
    actual = load_png(a)
    expected = load_png(b)
    cmp = compare_images(actual, expected, tol)
    fm = None
    if flip and not cmp.identical and not cmp.size_mismatch:
        got = flip_mean(actual, expected)
        fm = got[0] if got is not None else None
    elif flip and cmp.identical:
        fm = 0.0
    outcome = DiffOutcome(compare=cmp, flip_mean=fm)
    if diff_out is not None:
        outcome.diff_path = atomic_write_bytes(diff_out, png_bytes(cmp.diff_image()))
    if mask_out is not None:
        outcome.mask_path = atomic_write_bytes(mask_out, png_bytes(cmp.mask_image()))
    if blob_out is not None:
        outcome.blob_path = atomic_write_bytes(blob_out, png_bytes(cmp.blob_image()))
    return outcome


__all__ = ["DEFAULT_REPORT_DIR", "TOLERANCE_FIELDS", "DiffOutcome", "GoldenRunner", "TestOptions", "TestRun",
           "Written", "diff_files", "expand_scenes", "golden_frames", "golden_metadata", "judge_image",
           "renderer_slug", "run_golden_tests", "tolerance_for", "write_outputs"]
