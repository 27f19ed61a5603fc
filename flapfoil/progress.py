"""Progress display: a tqdm bar on a terminal, plain lines every few percent on a file or a pipe.

A tqdm bar redraws itself with ``\\r``: written to a log file or a pipe that is one endless line.  When
the stream is not a terminal, :class:`PlainProgress` prints a line at the first update, then every
5 % of the total or every minute of wall time, whichever comes first.
"""

from __future__ import annotations

import sys
import time


def progress_bar(total, desc, unit, stream=None):
    """A tqdm bar (terminal) or a :class:`PlainProgress` (file, pipe): ``update(n)``,
    ``set_postfix_str(text)``, ``close()``."""
    stream = stream or sys.stderr
    try:
        terminal = stream.isatty()
    except (AttributeError, ValueError):
        terminal = False
    if terminal:
        from tqdm import tqdm

        return tqdm(total=total, desc=desc, unit=unit, leave=False, file=stream)
    return PlainProgress(total, desc, unit, stream)


class PlainProgress:
    EVERY = 0.05  # of the total
    WALL = 60.0  # seconds

    def __init__(self, total, desc, unit, stream):
        self.total, self.desc, self.unit, self.stream = total, desc, unit, stream
        self.n = 0
        self.postfix = ""
        self.t0 = self.last_wall = time.perf_counter()
        self.next_fraction = None  # None: nothing printed yet

    def set_postfix_str(self, text, refresh=False):
        self.postfix = text

    def update(self, n=1):
        self.n += n
        now = time.perf_counter()
        fraction = self.n / self.total if self.total else 1.0
        if self.next_fraction is None or fraction >= self.next_fraction or now - self.last_wall >= self.WALL:
            tail = f", {self.postfix}" if self.postfix else ""
            print(f"{self.desc}: {100 * fraction:.0f} % ({self.n:g} of {self.total:g} {self.unit}, "
                  f"{now - self.t0:.1f} s wall{tail})", file=self.stream, flush=True)
            self.last_wall = now
            self.next_fraction = (int(fraction / self.EVERY + 1e-9) + 1) * self.EVERY

    def close(self):
        pass
