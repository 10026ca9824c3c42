"""ggl's version: one place, read by ``ggl --version``, the PNG metadata and ``ggl doctor``."""

__version__ = "0.1.0"
