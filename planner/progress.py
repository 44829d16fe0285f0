"""A small progress indication on stderr for steps that take more than a second.

    from liftplan.planner.progress import progress
    for frame in progress(range(n), "scene frames"):
        ...

On a terminal the line is redrawn in place ("scene frames  42 % (99/235)"); when stderr is not a
terminal (a log, CI) it prints at most one line per quarter and a final line, so logs stay short.
Nothing at all is printed for work that ends within `delay` seconds, and nothing when the
environment variable LIFTPLAN_PROGRESS is "0". Output goes to stderr so that stdout (tables,
``--json``) stays machine-readable.
"""
from __future__ import annotations

import os
import sys
import time
from typing import Iterable, Iterator, TypeVar

T = TypeVar("T")


def _enabled() -> bool:
    return os.environ.get("LIFTPLAN_PROGRESS", "1") != "0"


class Progress:
    """Progress of `total` steps of one task, reported to `stream` (default stderr).

    ``delay`` (s): nothing is shown before the task has run that long, so fast work stays silent;
    ``interval`` (s): the shortest time between two redraws on a terminal."""

    def __init__(self, total: int, label: str, *, stream=None, delay: float = 1.0, interval: float = 0.1):
        self.total = max(int(total), 0)
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.delay, self.interval = delay, interval
        self.done = 0
        self.start = time.monotonic()
        self._last_draw = -1.0
        self._last_quarter = -1
        self._shown = False
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._enabled = _enabled()

    def _text(self) -> str:
        if not self.total:      # open-ended work (solver iterations): the count and the time
            return f"{self.label} {self.done} ({time.monotonic() - self.start:.1f} s)"
        share = self.done / self.total if self.total else 1.0
        return f"{self.label} {100 * share:3.0f} % ({self.done}/{self.total}, {time.monotonic() - self.start:.1f} s)"

    def update(self, steps: int = 1) -> None:
        """Count `steps` more steps as done and redraw when due."""
        self.done = min(self.done + steps, self.total) if self.total else self.done + steps
        if not self._enabled:
            return
        now = time.monotonic()
        if now - self.start < self.delay:
            return
        if self._tty:
            if now - self._last_draw >= self.interval:
                self.stream.write("\r" + self._text())
                self.stream.flush()
                self._last_draw = now
                self._shown = True
        else:
            quarter = int(4 * self.done / self.total) if self.total else 0
            if quarter != self._last_quarter and quarter < 4:
                self.stream.write(self._text() + "\n")
                self.stream.flush()
                self._last_quarter = quarter
                self._shown = True

    def close(self) -> None:
        """The final line, shown only when the task took longer than `delay`."""
        if not self._enabled or not self._shown and time.monotonic() - self.start < self.delay:
            return
        self.stream.write(("\r" if self._tty else "") + self._text() + " done\n")
        self.stream.flush()

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def progress(items: Iterable[T], label: str, total: int | None = None, **options) -> Iterator[T]:
    """Iterate over `items`, reporting progress under `label` (see `Progress`)."""
    if total is None:
        try:
            total = len(items)  # type: ignore[arg-type]
        except TypeError:
            total = 0
    with Progress(total, label, **options) as bar:
        for item in items:
            yield item
            bar.update()
