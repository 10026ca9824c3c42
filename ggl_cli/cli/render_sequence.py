"""``ggl render`` of a sequence: the run (:func:`ggl_cli.sequence.run.run_sequence`) and its
``--stats`` and summary lines; shared by a local run (:mod:`.render_cmd`) and a cluster run
(:mod:`ggl_cli.cluster.run`)."""

from __future__ import annotations

from .common import echo
from .render_one import print_stats


def run_sequence_cmd(parsed, plan, jobs: int, stats: bool, strict: bool, use_cache: bool, quiet: bool,
                     aovs: tuple[str, ...] = (), pool=None) -> int:
    """Render ``plan``'s sequence (frames in this process, ``jobs`` processes or ``pool``, a
    cluster's frame pool) and print its ``--stats`` and summary lines."""
    from ..sequence.run import Options, run_sequence
    outcome = run_sequence(parsed, plan, Options(jobs=jobs, strict=strict, use_cache=use_cache, quiet=quiet,
                                                 aovs=aovs, pool=pool))
    if stats:
        if outcome.first is not None:
            echo("first frame rendered:")
            print_stats(outcome.first)
        if outcome.shot_stats is not None:
            from ..composition.shots import shot_stats_lines
            for ln in shot_stats_lines(outcome.shot_stats):
                echo(ln)
        n = max(outcome.written, 1)
        line = (f"sequence   {outcome.written} frames in {outcome.seconds:.2f} s "
                f"({outcome.written / max(outcome.seconds, 1e-9):.1f} fps)")
        if outcome.render_seconds:
            line += (f"; render {outcome.render_seconds:.2f} s ({outcome.render_seconds / n * 1000:.0f} ms a frame), "
                     f"encode+write {outcome.encode_seconds:.2f} s in writer threads (overlapped)")
        echo(line)
    if not quiet:
        echo(outcome.summary)
    return 0


__all__ = ["run_sequence_cmd"]
