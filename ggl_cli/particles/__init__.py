"""Particle systems (CONTRACT.md, "Particles"): presets, emitter values, and the closed-form
state of a system at a time (numpy only, no GPU). ``compile/particles.py`` turns a state into
an instanced draw item; ``shaders/particles.*`` draws it."""
