"""One scene's golden-test outcome (:class:`SceneResult`), its statuses, and their order.

Shared by everything that reports a run (``results.json`` and the report folder in
:mod:`ggl_cli.golden.report`, the page in :mod:`ggl_cli.golden.report_html`, JUnit in
:mod:`ggl_cli.golden.junit`) and by :mod:`ggl_cli.golden.runner`, which makes the results.
:mod:`ggl_cli.golden.report` re-exports all of it. Nothing here renders, prints or writes.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ggl_cli.golden.compare import CompareResult, flip_mean

#: Every status a scene can end in.
STATUSES: tuple[str, ...] = ("pass", "fail", "missing", "updated", "error")
#: Report order: failures first, then the rest.
STATUS_ORDER: dict[str, int] = {"fail": 0, "error": 1, "missing": 2, "updated": 3, "pass": 4}
#: Statuses that make ``ggl test`` fail (exit 1 for fail/missing, error is an error).
FAILING_STATUSES: frozenset[str] = frozenset({"fail", "missing", "error"})

@dataclass
class SceneResult:
    """The outcome of testing one scene against its golden.

    ``status``: ``pass`` (matches), ``fail`` (differs beyond tolerance), ``missing`` (no
    golden and not updating), ``updated`` (golden written or rewritten), ``error`` (the
    scene could not be rendered; ``message`` says why).
    ``flip_mean``/``flip_map`` are filled by :func:`write_report` for failures when absent.
    ``frame``: for one chosen frame of an animated scene, its index (``name`` then reads
    ``turntable [frame 12]``); None for a still. ``key``: the golden's name when it is not
    ``name`` (``turntable.frame_0012``, see :func:`ggl_cli.golden.check.sequence_frame_name`);
    the report names the images it saves after it.
    """

    scene: Path
    name: str
    status: str
    compare: CompareResult | None = None
    actual: np.ndarray | None = None
    expected: np.ndarray | None = None
    message: str = ""
    renderer_warning: str | None = None
    golden_path: Path | None = None
    actual_path: Path | None = None
    duration_s: float | None = None
    flip_mean: float | None = None
    flip_map: np.ndarray | None = None
    frame: int | None = None
    key: str | None = None

    @property
    def golden_key(self) -> str:
        """The golden's name (``turntable.frame_0012``), for file names."""
        return self.key or self.name

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {', '.join(STATUSES)}; got {self.status!r}")
        self.scene = Path(self.scene)
        if self.golden_path is not None:
            self.golden_path = Path(self.golden_path)
        if self.actual_path is not None:
            self.actual_path = Path(self.actual_path)
        if self.actual is None and self.compare is not None:
            self.actual = self.compare.actual
        if self.expected is None and self.compare is not None:
            self.expected = self.compare.expected

    @property
    def failed(self) -> bool:
        """True for ``fail``, ``missing`` and ``error``."""
        return self.status in FAILING_STATUSES

    def summary(self) -> str:
        """A one-line reason: the message, or the comparison's reason."""
        if self.message:
            return self.message
        if self.compare is not None:
            return self.compare.reason
        return {"missing": "no golden image", "updated": "golden updated",
                "pass": "matches golden"}.get(self.status, self.status)

    def ensure_flip(self) -> float | None:
        """Compute FLIP for a failing comparison if not done yet; returns the mean or None."""
        if (self.flip_mean is None and self.status == "fail" and self.actual is not None
                and self.expected is not None):
            got = flip_mean(self.actual, self.expected)
            if got is not None:
                self.flip_mean, self.flip_map = got
        return self.flip_mean


def sort_results(results: Iterable[SceneResult]) -> list[SceneResult]:
    """Failures first (fail, error, missing), then updated, then passes; stable otherwise."""
    return sorted(results, key=lambda r: STATUS_ORDER[r.status])


def percent(x: float) -> str:
    """A fraction as the report writes it: ``0 %``, ``<0.01 %`` or two decimals."""
    if x == 0:
        return "0 %"
    if x < 0.0001:
        return "<0.01 %"
    return f"{x * 100:.2f} %"


def count_statuses(results: Iterable[SceneResult]) -> dict[str, int]:
    """``{"total": n, "pass": .., "fail": .., "missing": .., "updated": .., "error": ..}``."""
    counts = {"total": 0, **{s: 0 for s in STATUSES}}
    for r in results:
        counts["total"] += 1
        counts[r.status] += 1
    return counts


__all__ = ["FAILING_STATUSES", "STATUSES", "STATUS_ORDER", "SceneResult", "count_statuses",
           "sort_results"]
