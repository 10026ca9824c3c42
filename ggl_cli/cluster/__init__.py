"""Rendering on a Dask cluster (``ggl render ... --scheduler tcp://HOST:PORT`` or ``local:N``;
CONTRACT.md "Scale-out", docs/cluster.md), an optional extra: ``pip install 'ggl[cluster]'``.

* :mod:`.bundle` (client): the files a scene reads, content-hashed, laid out relative to their
  common folder; files under a ``--shared`` folder stay where they are.
* :mod:`.worker` (workers): the task functions, one warm renderer per worker process, a
  per-worker content-addressed file store and the scene trees rebuilt from it.
* :mod:`.client` (client): connecting (a timeout, ``local:N``), sending each file once (Dask
  data keyed by its hash) and submitting tasks, resubmitting those whose data a dead worker took.
* :mod:`.pool` (client): :class:`~.pool.ClusterFramePool`, the frames of a sequence on the
  cluster behind :class:`~ggl_cli.sequence.pool.FramePool`'s interface.
* :mod:`.run` (client): what ``ggl render`` calls: a still, a sequence, a batch.

Nothing here is imported unless ``--scheduler`` is given; ``distributed`` only then.
"""
