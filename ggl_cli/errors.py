"""Typed errors raised by the domain code; only the CLI turns them into messages and exit codes.

Every error carries the place it points at (file, line, column) so messages read
``file:line:col: path: message``. Lines and columns are 1-based; 0 means unknown.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path


@dataclass(frozen=True)
class Diagnostic:
    """One problem at one place in one file."""

    file: str
    line: int = 0
    col: int = 0
    path: str = ""          # dotted path inside the scene, e.g. ``lights[1].color``
    message: str = ""

    def format(self) -> str:
        """``file:line:col: path: message``; a scene given as data (a dict or a Scene built in
        code: no file) reads ``path: message``."""
        where = self.file
        if self.line:
            where += f":{self.line}"
            if self.col:
                where += f":{self.col}"
        head = f"{where}: " if where else ""
        if self.path:
            head += f"{self.path}: "
        return head + self.message


class GglError(Exception):
    """Base of every error ggl reports to users. ``exit_code`` is the contract's code."""

    exit_code = 2

    def __init__(self, diagnostics: list[Diagnostic] | Diagnostic | str):
        if isinstance(diagnostics, str):
            diagnostics = [Diagnostic(file="ggl", message=diagnostics)]
        elif isinstance(diagnostics, Diagnostic):
            diagnostics = [diagnostics]
        self.diagnostics: list[Diagnostic] = list(diagnostics)
        super().__init__(self.format())

    def format(self) -> str:
        return "\n".join(d.format() for d in self.diagnostics)


class SceneError(GglError):
    """The scene file is malformed or invalid (exit 2)."""


class AssetError(GglError):
    """A referenced asset (mesh, texture, MTL) is missing or broken (exit 2)."""

    @classmethod
    def at(cls, file: str | Path, message: str, line: int = 0, col: int = 0) -> AssetError:
        return cls(Diagnostic(file=str(file), line=line, col=col, message=message))


class OptionError(GglError):
    """A command-line option is invalid (exit 2)."""


class GpuUnavailable(GglError):
    """No usable OpenGL context could be created (exit 3)."""

    exit_code = 3


class RenderFailure(GglError):
    """A shader or GL failure during rendering (exit 3)."""

    exit_code = 3


@dataclass
class Warnings:
    """Collects non-fatal diagnostics (missing MTL, skipped ``l`` records...).

    With ``strict`` set, :meth:`warn` raises an :class:`AssetError` instead.
    """

    strict: bool = False
    items: list[Diagnostic] = field(default_factory=list)

    def warn(self, file: str | Path, message: str, line: int = 0) -> None:
        d = Diagnostic(file=str(file), line=line, message=message)
        if self.strict:
            raise AssetError(d)
        if d not in self.items:
            self.items.append(d)
