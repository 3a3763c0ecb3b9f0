"""Exceptions of the Python layer."""

from __future__ import annotations

from pathlib import Path


class ScenarioError(ValueError):
    """Bad input: the message is one line naming the file, the table and the key."""

    def __init__(self, message: str, path: Path | None = None, table: str = "", key: str | None = None):
        super().__init__(message)
        self.path = path
        self.table = table
        self.key = key


class OutputError(RuntimeError):
    """An output folder that cannot be written. bad_input: OUT cannot be a folder (exit 2); otherwise the
    write failed midway (exit 1). The message is one line."""

    def __init__(self, message: str, bad_input: bool = False):
        super().__init__(message)
        self.bad_input = bad_input
