"""Progress of a study on stderr: a bar with rate and ETA on a terminal, else a plain line
every N points (and one at the end), so logs and CI output stay readable.

    p = Progress(total=200, label="beta-w grid")
    p.skip(40)                 # rows found in the result folder (resume)
    p.step(best="I1 2.913")    # one more run finished
    p.close()
"""

from __future__ import annotations

import sys
import time


def fmt_duration(s: float) -> str:
    if s != s or s == float("inf"):
        return "?"
    s = int(round(s))
    h, rem = divmod(s, 3600)
    m, sec = divmod(rem, 60)
    return f"{h}:{m:02d}:{sec:02d}" if h else f"{m}:{sec:02d}"


class Progress:
    def __init__(self, total: int, label: str = "study", stream=None, tty: bool | None = None,
                 every: int | None = None, width: int = 24, enabled: bool = True):
        self.total = max(0, int(total))
        self.label = label
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty() if tty is None else tty
        self.every = every or max(1, min(50, self.total // 10 or 1))
        self.width = width
        self.enabled = enabled
        self.done = 0        # finished here
        self.skipped = 0     # already stored
        self.best = ""
        self.t0 = time.monotonic()
        self._drawn = 0.0
        self._closed = False

    def line(self) -> str:
        n = self.done + self.skipped
        frac = n / self.total if self.total else 1.0
        dt = time.monotonic() - self.t0
        rate = self.done / dt if dt > 0 else 0.0
        eta = (self.total - n) / rate if rate > 0 else float("inf")
        parts = [f"{self.label}: {n}/{self.total} ({100 * frac:.0f} %)"]
        if self.skipped:
            parts.append(f"{self.skipped} stored")
        parts.append(f"{rate:.2f} runs/s")
        parts.append(f"ETA {fmt_duration(eta) if n < self.total else '0:00'}")
        if self.best:
            parts.append(f"best {self.best}")
        text = ", ".join(parts)
        if self.tty:
            fill = int(round(self.width * frac))
            text = f"[{'#' * fill}{'.' * (self.width - fill)}] " + text
        return text

    def _emit(self, final=False):
        """A plain line, or the bar redrawn in place (at most every 0.1 s but the last)."""
        now = time.monotonic()
        if not self.enabled or (self.tty and not final and now - self._drawn < 0.1):
            return
        self._drawn = now
        end = "\n" if final or not self.tty else ""
        self.stream.write(("\r\x1b[K" if self.tty else "") + self.line() + end)
        self.stream.flush()

    def skip(self, n: int) -> None:
        self.skipped += n
        if n and self.tty:
            self._emit()

    def step(self, n: int = 1, best: str | None = None) -> None:
        self.done += n
        if best is not None:
            self.best = best
        if self.tty or (self.done + self.skipped) % self.every == 0:
            self._emit()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        if self.tty or (self.done + self.skipped) % self.every or not self.done:
            self._emit(final=True)   # a plain line the last step has not written
