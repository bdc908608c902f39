"""Errors a user can act on: each names the file, the line and the field at fault."""

from __future__ import annotations


class InputError(Exception):
    """Bad user input (a YAML file, a CLI option, an override).

    Rendered by the CLI as one line ``file:line: field: message`` and exit code 2.
    """

    def __init__(self, message: str, *, file: str | None = None, line: int | None = None,
                 field: str | None = None):
        super().__init__(message)
        self.message = message
        self.file = file
        self.line = line
        self.field = field

    def __str__(self) -> str:
        where = ""
        if self.file:
            where = str(self.file)
            if self.line:
                where += f":{self.line}"
            where += ": "
        what = f"{self.field}: " if self.field else ""
        return f"{where}{what}{self.message}"


class ToolError(Exception):
    """Something failed that is not the user's input (compiler, FMU, I/O). Exit code 2."""
