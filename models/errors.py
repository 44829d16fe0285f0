"""The one error type of liftplan: a user mistake, said plainly.

The CLI prints a `LiftplanError` without a traceback and exits with status 2
(docs/design.md, "Errors and exit statuses").
"""
from __future__ import annotations


class LiftplanError(Exception):
    """Bad input: what was wrong, where (file, key, line) and what would be valid."""

    def __init__(self, message: str, *, file: str | None = None, key: str | None = None,
                 line: int | None = None, valid: str | None = None):
        self.file, self.key, self.line, self.valid = file, key, line, valid
        where = ""
        if file:
            where += f"{file}"
            if line is not None:
                where += f":{line}"
        if key:
            where += f"{': ' if where else ''}key '{key}'"
        text = f"{where}: {message}" if where else message
        if valid:
            text += f" (valid: {valid})"
        super().__init__(text)
