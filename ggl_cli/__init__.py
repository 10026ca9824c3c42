"""ggl: a declarative scene renderer. YAML scene -> RenderList -> headless moderngl -> image."""

__version__ = "0.1.0"
