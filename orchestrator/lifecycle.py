"""What a run needs around its step loop: progress, Ctrl-C, a watchdog on hung units, its output folder.

* :class:`Progress` -- the run's progress (:mod:`flapfoil.progress`: a bar on a terminal, plain lines
  on a file or a pipe), updated by wall clock from the first step, so a slow unit shows progress at
  once and the speed reads e.g. ``0.025x real time``, not ``0x``.
* :class:`InterruptGuard` -- during a run, Ctrl-C (SIGINT) only sets a flag; the master stops at the
  next step boundary, every unit is terminated and freed as FMI allows, and the partial results are
  kept marked ``interrupted``.  Without it the KeyboardInterrupt is raised inside whichever
  pythonfmu FMU's Python code is running, that FMU returns fmi2Fatal and the run reads as a fatal
  failure of that unit.  A second Ctrl-C raises KeyboardInterrupt at once.
* :class:`UnitWatchdog` -- ``simulation.unit_timeout``: a thread watches the wall time of each unit
  call; past the limit it raises :class:`UnitTimeout` in the master's thread (SIGALRM to the main
  thread, which also breaks a blocking sleep; an asynchronous exception in any other thread).  For
  a pythonfmu FMU the exception is raised inside the FMU's Python code, the FMU returns fmi2Error or
  fmi2Fatal, and the master reports the unit and frees it only as far as that status allows (after
  fmi2Fatal it is left as it is).  A unit hung in native code that never returns to Python cannot be
  stopped from inside the process: stop the process (a checkpointed run resumes with ``--resume``).
* :class:`OutputFolder` -- created and checked writable before the run, locked for the run
  (``.flapfoil.lock``, an flock released by the OS when the process dies), and refused when it holds
  another run's results unless overwriting was asked for.
"""

from __future__ import annotations

import ctypes
import errno
import json
import os
import signal
import tempfile
import threading
import time
from pathlib import Path


class RunInterrupted(Exception):
    """The user pressed Ctrl-C: stop at the step boundary, keep the partial results."""


class UnitTimeout(Exception):
    """A unit call took longer than ``simulation.unit_timeout`` of wall time."""


class Progress:
    """Simulated time done, with the speed in multiples of real time (see :mod:`flapfoil.progress`).

    ``update(k, t)`` returns the step at which to call it next: the stride adapts so that updates (and
    the Ctrl-C check done with them) come about every ``interval`` seconds of wall time, starting with
    the first step.
    """

    def __init__(self, duration, enabled, desc="co-simulation", interval=0.1, stream=None):
        from flapfoil.progress import progress_bar

        self.interval = interval
        self.bar = progress_bar(round(duration), desc, "s sim", stream) if enabled else None
        self.t0 = self.last_wall = time.perf_counter()
        self.last_k = 0
        self.shown = 0

    def update(self, k, t, now=None):
        now = time.perf_counter() if now is None else now
        if self.bar is not None:
            wall = now - self.t0
            if wall > 0:
                self.bar.set_postfix_str(f"{_factor(t / wall)}x real time", refresh=False)
            done = round(t)
            if done > self.shown or self.shown == 0:
                self.bar.update(done - self.shown)
                self.shown = done
        rate = (k - self.last_k) / max(now - self.last_wall, 1e-9)
        self.last_k, self.last_wall = k, now
        return k + max(1, min(2000, int(rate * self.interval)))

    def close(self):
        if self.bar is not None:
            self.bar.close()


def _factor(x):
    """Real-time factor with two significant figures below 10 (a slow run reads 0.025x, not 0x)."""
    return f"{x:.0f}" if x >= 10 else f"{x:.2g}"


class InterruptGuard:
    """Ctrl-C as a flag for the duration of a run (main thread only; elsewhere a no-op).

    A SIGINT the process was started ignoring stays ignored (a job a non-interactive shell starts with ``&``
    gets it so, for the terminal's Ctrl-C is meant for the foreground command): as Python itself does, and
    as ``flapfoil sweep`` does with its Dask client."""

    def __init__(self):
        self.interrupted = False
        self._previous = None

    def __enter__(self):
        if (threading.current_thread() is threading.main_thread()
                and signal.getsignal(signal.SIGINT) is not signal.SIG_IGN):
            self._previous = signal.signal(signal.SIGINT, self._handler)
        return self

    def _handler(self, signum, frame):
        if self.interrupted:  # the second Ctrl-C: do not wait for the step to end
            raise KeyboardInterrupt
        self.interrupted = True

    def __exit__(self, *exc):
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
        return False


class UnitWatchdog:
    """Stops a unit call that runs past ``timeout`` seconds of wall time (see the module docstring)."""

    def __init__(self, timeout):
        self.timeout = float(timeout)
        self.unit = None  # the unit whose call is running
        self.started = 0.0
        self.fired = None  # (unit, wall seconds) once it has fired
        self._thread_id = threading.get_ident()
        self._main = threading.current_thread() is threading.main_thread()
        self._stop = threading.Event()
        self._previous = None
        self._watcher = threading.Thread(target=self._watch, name="flapfoil-unit-watchdog", daemon=True)

    def __enter__(self):
        if self._main:
            self._previous = signal.signal(signal.SIGALRM, self._alarm)
        self._watcher.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._watcher.join()
        if self._previous is not None:
            signal.signal(signal.SIGALRM, self._previous)
        return False

    def wrap(self, name, call):
        """``call`` timed under the unit's name."""
        def timed(*args):
            self.unit, self.started = name, time.perf_counter()
            try:
                return call(*args)
            finally:
                self.unit = None
        return timed

    def _alarm(self, signum, frame):
        if self.fired is not None:
            raise UnitTimeout(self.fired[0])

    def _watch(self):
        poll = min(0.05, self.timeout / 4)
        while not self._stop.wait(poll):
            unit = self.unit
            if unit is None or self.fired is not None:
                continue
            elapsed = time.perf_counter() - self.started
            if elapsed > self.timeout:
                self.fired = (unit, elapsed)
                if self._main:
                    signal.pthread_kill(self._thread_id, signal.SIGALRM)
                else:
                    ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(self._thread_id),
                                                               ctypes.py_object(UnitTimeout))


RESULT_FILES = ("summary.json", "timeseries.nc", "checkpoint.npz", "scenario.json", "timeseries.png",
                "spectra.png", "thrust_histogram.png")
LOCK = ".flapfoil.lock"


class OutputFolder:
    """The run's output folder: writable, locked, and not another run's (see the module docstring).

    Another run: results whose summary names another scenario digest (or no summary), or a checkpoint
    (an unfinished run, to be resumed).  The results of the same scenario are replaced: a run of it
    gives the same numbers.  ``resume``: the folder is this run's own (``run --resume``);
    ``overwrite``: replace another run's files (its checkpoint is never deleted: only the checkpoint a
    run writes itself is removed when it completes).
    """

    def __init__(self, path, digest=None, overwrite=False, resume=False):
        self.path = Path(path)
        self.digest = digest
        self.overwrite, self.resume = overwrite, resume
        self._fh = None

    def _error(self, why):
        from .scenario import ScenarioError

        return ScenarioError(f"output folder {self.path}: {why}")

    def __enter__(self):
        # the folders made here, removed again if the run stops before writing anything (bad input found late)
        self._made = [p for p in (self.path, *self.path.parents) if not p.exists()]
        try:
            self.path.mkdir(parents=True, exist_ok=True)
            fd, probe = tempfile.mkstemp(prefix=".flapfoil-write-test.", dir=self.path)
            os.close(fd)
            os.remove(probe)
        except OSError as err:
            raise self._error(f"cannot write there ({err.strerror or err}); expected a folder this user can "
                              "write to (--out, or output.directory)") from None
        self._lock()
        try:
            if not (self.overwrite or self.resume):
                self._refuse_another_run()
        except BaseException:
            self._unlock()
            raise
        return self

    def _lock(self):
        import fcntl

        lock = self.path / LOCK
        while True:
            fh = open(lock, "a+")
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as err:
                fh.seek(0)
                holder = fh.read().strip() or "?"
                fh.close()
                if err.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                    raise
                raise self._error(f"another flapfoil run (pid {holder}) is writing there; expected one run per "
                                  "folder (wait for it to finish, or give another --out)") from None
            # the lock file may have been removed by the run that held it between our open and flock
            try:
                same = os.stat(lock).st_ino == os.fstat(fh.fileno()).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            fh.close()
        fh.seek(0)
        fh.truncate()
        fh.write(f"{os.getpid()}\n")
        fh.flush()
        self._fh = fh

    def _refuse_another_run(self):
        found = [n for n in RESULT_FILES if (self.path / n).exists()]
        if not found:
            return
        what = ""
        try:
            s = json.loads((self.path / "summary.json").read_text())
            what = f" (scenario {s.get('scenario')!r}, digest {s.get('scenario_digest')}, status {s.get('status')})"
            if s.get("scenario_digest") == self.digest and "checkpoint.npz" not in found:
                return  # the same scenario again: the same numbers
        except (OSError, ValueError):
            pass
        hint = (f"continue it with `flapfoil run --resume {self.path}`, " if "checkpoint.npz" in found else "")
        raise self._error(f"it holds another run{what}: {', '.join(found)}; {hint}give --overwrite to replace its "
                          "files, or another --out")

    def _unlock(self):
        if self._fh is not None:
            try:
                os.remove(self.path / LOCK)  # while still holding it (see _lock)
            except OSError:
                pass
            self._fh.close()
            self._fh = None

    def __exit__(self, exc_type, exc, tb):
        self._unlock()
        if exc_type is not None:
            for folder in self._made:  # innermost first; only while empty
                try:
                    folder.rmdir()
                except OSError:
                    break
        return False
