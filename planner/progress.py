"""Progress on stderr for steps that take longer than a moment, drawn by tqdm.

    from liftplan.planner.progress import progress, step
    for frame in progress(range(n), "scene frames"):
        ...
    with step("OCP: building the problem"):
        ...

Nothing is shown for work that ends within `delay` seconds (1 s for counted work, 2 s for a single
step), nothing when the environment variable LIFTPLAN_PROGRESS is "0" (`liftplan -q`). On a terminal
the bar is redrawn in place; into a log (stderr not a terminal) at most a line every 30 s and a final
line, so logs stay short. Output goes to stderr so that stdout (tables, ``--json``) stays
machine-readable.
"""
from __future__ import annotations

import os
import sys
import threading
import time
from contextlib import contextmanager
from typing import Iterable, Iterator, TypeVar

T = TypeVar("T")


def enabled() -> bool:
    """Progress is shown unless LIFTPLAN_PROGRESS is "0"."""
    return os.environ.get("LIFTPLAN_PROGRESS", "1") != "0"


class Progress:
    """Progress of `total` steps of one task (0: open-ended, such as solver iterations), under `label`."""

    def __init__(self, total: int, label: str, *, stream=None, delay: float = 1.0, interval: float = 0.1):
        from tqdm import tqdm

        stream = stream if stream is not None else sys.stderr
        tty = bool(getattr(stream, "isatty", lambda: False)())
        self.label = label
        self._bar = tqdm(total=max(int(total), 0) or None, desc=label, file=stream, delay=delay,
                         mininterval=interval if tty else 30.0, disable=not enabled(), leave=True,
                         dynamic_ncols=tty, ascii=not tty, unit="it" if not total else " steps")

    @property
    def done(self) -> int:
        return int(self._bar.n)

    def update(self, steps: int = 1) -> None:
        """Count `steps` more steps as done (redrawn when due)."""
        self._bar.update(steps)

    def close(self) -> None:
        self._bar.close()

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


class Step:
    """One step of unknown length: "label ..." once it has run `delay` seconds, "label done (x s)" when
    `finish` is called after that; nothing for a step that finishes sooner."""

    def __init__(self, label: str, *, stream=None, delay: float = 2.0):
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.start = time.monotonic()
        self._announced = threading.Event()
        self._timer = threading.Timer(delay, self._announce)
        self._timer.daemon = True
        self._timer.start()

    def _announce(self) -> None:
        if enabled():
            self.stream.write(f"{self.label} ...\n")
            self.stream.flush()
            self._announced.set()

    def finish(self) -> None:
        self._timer.cancel()
        if self._announced.is_set():
            self._announced.clear()
            self.stream.write(f"{self.label} done ({time.monotonic() - self.start:.1f} s)\n")
            self.stream.flush()


@contextmanager
def step(label: str, **options):
    """`Step` as a `with` block."""
    announcer = Step(label, **options)
    try:
        yield announcer
    finally:
        announcer.finish()
