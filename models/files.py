"""Reading the files people write and writing outputs atomically (docs/design.md, "Errors and exit statuses").

Every reader of a user file starts with `read_text`: unreadable files, files above `MAX_FILE_BYTES`
and text that is not UTF-8 are a `LiftplanError` naming the file. `json_text` is the one JSON writer of
command output: strict JSON, a non-finite number becomes null.
"""
from __future__ import annotations

import json
import math
import os
import re
import tempfile
import time
import tomllib
from contextlib import contextmanager
from pathlib import Path

from .errors import LiftplanError

MAX_FILE_BYTES = 64 * 2 ** 20    # the largest user file read (the demo's plan.json is 0.3 MB)
MAX_NESTING = 64                 # the deepest JSON nesting accepted (plan.json needs 3)


def read_text(path: str | Path, what: str) -> str:
    """The text of a file people write (UTF-8, a BOM allowed); OSError, size, decoding and NUL characters are a
    `LiftplanError` naming the file."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise LiftplanError(f"the {what} is {size / 2 ** 20:.0f} MiB", file=str(path),
                                valid=f"at most {MAX_FILE_BYTES // 2 ** 20} MiB")
        data = path.read_bytes()
    except OSError as err:
        raise LiftplanError(f"cannot read the {what}: {err.strerror or err}", file=str(path)) from None
    except ValueError:           # a NUL in the path
        raise LiftplanError(f"cannot read the {what}: the file name contains a NUL character",
                            file=repr(str(path))) from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = data[:err.start].count(b"\n") + 1
        raise LiftplanError(f"the {what} is not UTF-8 text (byte 0x{data[err.start]:02x} at offset {err.start})",
                            file=str(path), line=line, valid="a UTF-8 encoded text file") from None
    if "\x00" in text:
        line = text[:text.index("\x00")].count("\n") + 1
        raise LiftplanError(f"the {what} contains a NUL character: not a text file", file=str(path), line=line)
    return text


def parse_toml(text: str, source: str) -> dict:
    """Parsed TOML text; malformed text is a `LiftplanError` naming the source (and line)."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        message = str(err).splitlines()[0] if str(err) else "syntax error"
        raise LiftplanError(f"not valid TOML: {message}", file=source, line=getattr(err, "lineno", None)) from None
    except RecursionError:
        raise LiftplanError("not valid TOML: nested too deeply", file=source) from None


def read_toml(path: str | Path, what: str) -> dict:
    """The parsed TOML file; unreadable or malformed files are a `LiftplanError` naming the file (and line)."""
    return parse_toml(read_text(path, what), str(path))


_JSON_STRING = re.compile(r'"(?:[^"\\]|\\.)*"')


def _depth_ok(text: str, limit: int = MAX_NESTING) -> bool:
    """Whether the brackets of a JSON text nest at most `limit` deep (counted outside strings)."""
    import numpy as np

    code = np.frombuffer(_JSON_STRING.sub('""', text).encode(), dtype=np.uint8)
    step = np.isin(code, (ord("["), ord("{"))).astype(np.int32) - np.isin(code, (ord("]"), ord("}")))
    return code.size == 0 or int(np.cumsum(step).max()) <= limit


def read_json(path: str | Path, what: str):
    """The parsed JSON file; errors name the file and line. NaN and Infinity (which Python's json writes) are
    read, so that the reader's checks name the key holding them."""
    path = Path(path)
    text = read_text(path, what)
    if not _depth_ok(text):
        raise LiftplanError(f"not JSON that a {what} can be: nested deeper than {MAX_NESTING} levels", file=str(path),
                            valid="the format of docs/formats.md")
    try:
        return json.loads(text)
    except json.JSONDecodeError as err:
        raise LiftplanError(f"not JSON: {err.msg}", file=str(path), line=err.lineno) from None
    except ValueError as err:      # an integer too long to convert
        raise LiftplanError(f"not JSON: {str(err).splitlines()[0]}", file=str(path),
                            valid="numbers of at most 4300 digits") from None
    except RecursionError:
        raise LiftplanError(f"not JSON that a {what} can be: nested too deeply", file=str(path)) from None


def number_array(value, file: str | None, key: str):
    """A JSON array of numbers (nested lists of one shape) as a finite float numpy array; anything else,
    strings, nulls, booleans and ragged rows included, is a LiftplanError naming the key."""
    import numpy as np

    invalid = LiftplanError("must be an array of numbers (an array of arrays for a table, rows of one length)",
                            file=file, key=key, valid="numbers in SI units, no strings, nulls or booleans")
    if not isinstance(value, list):
        raise invalid
    try:
        cells = np.asarray(value, dtype=object)
    except ValueError:        # ragged nesting numpy cannot even hold as objects
        raise invalid from None
    if not set(map(type, cells.flat)) <= {int, float}:     # lists here: ragged rows; bool is not int here
        raise invalid
    try:
        arr = cells.astype(float)
    except OverflowError:
        raise LiftplanError("holds an integer too large for a float", file=file, key=key,
                            valid="finite numbers") from None
    if not np.all(np.isfinite(arr)):
        row = int(np.argwhere(~np.isfinite(arr))[0][0]) if arr.ndim else 0
        raise LiftplanError(f"contains NaN or infinite values (first in row {row})", file=file, key=key,
                            valid="finite numbers")
    return arr


def finite_or_none(obj):
    """`obj` with every non-finite float (NaN, +-inf) replaced by None, recursively (strict JSON output)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: finite_or_none(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [finite_or_none(v) for v in obj]
    if hasattr(obj, "dtype") and hasattr(obj, "tolist"):     # numpy scalars and arrays
        return finite_or_none(obj.tolist())
    return obj


def json_text(obj, indent: int | None = 2) -> str:
    """Strict JSON text of command output: a non-finite number (NaN, an infinite capacity) is written null."""
    return json.dumps(finite_or_none(obj), indent=indent, allow_nan=False)


STALE_AFTER_S = 3600.0   # a temporary file of ours with no live owner we can name is stale after this


def _remove_stale_temporaries(path: Path) -> None:
    """Remove `.NAME.<pid>.<random>.tmp` files beside `path` left by a killed writer: those whose process is
    gone (same host), and any of our pattern older than STALE_AFTER_S."""
    folder = path.parent if str(path.parent) else Path(".")
    prefix = f".{path.name}."
    try:
        entries = [e for e in os.scandir(folder) if e.name.startswith(prefix) and e.name.endswith(".tmp")]
    except OSError:
        return
    now = time.time()
    for entry in entries:
        middle = entry.name[len(prefix):-len(".tmp")]
        pid_text = middle.split(".", 1)[0]
        alive = True
        if pid_text.isdigit():
            try:
                os.kill(int(pid_text), 0)
            except ProcessLookupError:
                alive = False
            except (PermissionError, OverflowError, OSError):
                pass
        try:
            old = now - entry.stat(follow_symlinks=False).st_mtime > STALE_AFTER_S
            if (not alive or old) and entry.is_file(follow_symlinks=False):
                os.unlink(entry.path)
        except OSError:
            pass


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextmanager
def atomic_path(path: str | Path):
    """A temporary path beside `path` to write to; renamed onto `path` when the block ends without error,
    removed otherwise: no half-written file. The file gets the permissions of an ordinary new file under
    the user's umask (mkstemp alone would leave it 0600). The temporary is named `.NAME.<pid>.<random>.tmp`;
    those left beside `path` by a killed earlier writer are removed first (`_remove_stale_temporaries`)."""
    path = Path(path)
    _remove_stale_temporaries(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent if str(path.parent) else ".", prefix=f".{path.name}.{os.getpid()}.",
                               suffix=".tmp")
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
