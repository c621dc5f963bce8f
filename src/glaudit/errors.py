"""Errors that name the file, column or value at fault."""
from __future__ import annotations

from pathlib import Path


class GlauditError(Exception):
    """Base class of every error glaudit raises on purpose."""


class DataError(GlauditError, ValueError):
    """Bad input data: names the file and, where known, the column, row and value."""

    def __init__(self, file: str | Path | None, problem: str, *, column: str | None = None,
                 row: int | None = None, value: object = None):
        self.file = str(file) if file is not None else None
        self.problem = problem
        self.column = column
        self.row = row
        self.value = value
        parts = [f"{self.file}:" if self.file else ""]
        if column is not None:
            parts.append(f"column {column!r}:")
        if row is not None:
            parts.append(f"row {row}:")
        parts.append(problem)
        if value is not None:
            parts.append(f"(value {value!r})")
        super().__init__(" ".join(p for p in parts if p))


class ChecksumError(DataError):
    """A file's bytes differ from the registry's sha256 (or git blob id)."""


class MissingFileError(DataError, FileNotFoundError):
    """A registered raw file is absent from the mirror or cache."""


class ConfigError(GlauditError, KeyError):
    """An unknown profile, notebook, context, crop or component name."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""
