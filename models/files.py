"""Reading the files people write and writing outputs atomically (DESIGN.md, "Errors and bad input")."""
from __future__ import annotations

import os
import tempfile
import tomllib
from contextlib import contextmanager
from pathlib import Path

from .errors import LiftplanError


def read_text(path: str | Path, what: str) -> str:
    """The text of a file people write (UTF-8); unreadable or undecodable files are a `LiftplanError`."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as err:
        raise LiftplanError(f"cannot read the {what}: {err.strerror}", file=str(path)) from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        line = data[:err.start].count(b"\n") + 1
        raise LiftplanError(f"the {what} is not UTF-8 text (byte 0x{data[err.start]:02x} at offset {err.start})",
                            file=str(path), line=line, valid="a UTF-8 encoded text file") from None


def parse_toml(text: str, source: str) -> dict:
    """Parsed TOML text; malformed text is a `LiftplanError` naming the source (and line)."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise LiftplanError(f"not valid TOML: {err}", file=source, line=getattr(err, "lineno", None)) from None


def read_toml(path: str | Path, what: str) -> dict:
    """The parsed TOML file; unreadable or malformed files are a `LiftplanError` naming the file (and line)."""
    return parse_toml(read_text(path, what), str(path))


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextmanager
def atomic_path(path: str | Path):
    """A temporary path beside `path` to write to; renamed onto `path` when the block ends without error,
    removed otherwise: no half-written file. The file gets the permissions of an ordinary new file under
    the user's umask (mkstemp alone would leave it 0600)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent if str(path.parent) else ".", prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_atomic(path: str | Path, text: str, newline: str | None = None) -> None:
    """Write text to path through a temporary file and a rename: no half-written file."""
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8", newline=newline) as fh:
        fh.write(text)
