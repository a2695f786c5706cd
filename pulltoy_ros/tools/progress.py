"""A dependency-free progress bar for anything that takes more than a second or two."""

from __future__ import annotations

import sys
import time


class Progress:
    """
    Print ``label [#####.....] done/total  elapsed  extra`` on stderr, at most 10x a second.

    Use as a context manager and call :meth:`update`; on a non-terminal stderr (CI logs)
    it prints a line every 10 % instead of redrawing.
    """

    def __init__(self, total: int, label: str, stream=None):
        self.total = max(int(total), 1)
        self.label = label
        self.stream = stream or sys.stderr
        self.done = 0
        self.start = time.perf_counter()
        self._last_draw = 0.0
        self._last_decile = -1
        self._tty = self.stream.isatty()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        self._draw('', force=True)
        if self._tty:
            self.stream.write('\n')
        self.stream.flush()

    def update(self, count: int = 1, extra: str = '') -> None:
        self.done = min(self.done + count, self.total)
        self._draw(extra)

    def _draw(self, extra: str, force: bool = False) -> None:
        now = time.perf_counter()
        decile = 10 * self.done // self.total
        if self._tty:
            if not force and now - self._last_draw < 0.1:
                return
            filled = 30 * self.done // self.total
            bar = '#' * filled + '.' * (30 - filled)
            self.stream.write(f'\r{self.label} [{bar}] {self.done}/{self.total} '
                              f'{now - self.start:6.1f}s {extra}\x1b[K')
        else:
            if not force and decile == self._last_decile:
                return
            self.stream.write(f'{self.label}: {self.done}/{self.total} '
                              f'({now - self.start:.1f}s) {extra}\n')
        self._last_draw = now
        self._last_decile = decile
        self.stream.flush()
