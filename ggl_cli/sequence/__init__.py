"""Sequences: an animated scene rendered to a folder of frames, an MP4, a WebM or a GIF.

* :mod:`.plan`: what to write (the output kind, the frames, their names) and the checks of
  the options and the output place, before any GL context exists;
* :mod:`.folder`: complete-frame checks (``--resume``), temp-file sweeping, atomic PNG frames;
* :mod:`.encode`: the writer pipeline (PNG threads; one ordered encoder thread for a video);
* :mod:`.video` (ffmpeg from imageio-ffmpeg) and :mod:`.gif` (Pillow): whole-clip outputs;
* :mod:`.pool`: ``--jobs N`` frame workers;
* :mod:`.progress`: the progress bar or plain lines on stderr;
* :mod:`.run`: :func:`~.run.run_sequence`, tying them together with a clean stop on signals.

Only :mod:`.plan` is light to import (no numpy, no Pillow): the cli imports it first.
"""
