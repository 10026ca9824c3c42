"""Motion (CONTRACT.md, "Animation and sequences"): keyframe tracks (``tracks.py``), camera
rigs (``rigs.py``) and auto-framing and fit (``framing.py``). Pure functions of the scene and
the time; ``compile/evaluate.py`` and ``compile/frame.py`` call them."""
