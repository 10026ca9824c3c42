"""``dask worker ... --preload ggl_cli.cluster.preload``: the worker starts ggl's renderer (its
imports and GL context, in the worker's GL thread) as soon as it starts, instead of on its
first frame. Optional (``--scheduler local:N`` uses it); the pixels do not depend on it."""

from __future__ import annotations


def dask_setup(worker) -> None:
    from .worker import warm_up
    warm_up()
