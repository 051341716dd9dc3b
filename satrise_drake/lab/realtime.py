"""What a wall-clock loop in Python needs from the interpreter."""

from __future__ import annotations

import contextlib
import gc
import signal
import threading
import time


@contextlib.contextmanager
def collector_paused():
    """Python's cyclic garbage collector paused for the block.

    A collection of the oldest generation stops the interpreter for milliseconds, at moments
    set by how much was allocated: in a 1 kHz loop, a late sample. The loops here allocate
    no reference cycles per sample (their objects are freed by reference counting), so the
    collector is not needed while they run: what exists is collected and frozen first
    (``gc.freeze``), and collection resumes after.
    """
    enabled = gc.isenabled()
    gc.collect()
    gc.freeze()
    gc.disable()
    try:
        yield
    finally:
        gc.unfreeze()
        if enabled:
            gc.enable()


# The last stretch before a deadline is spun rather than slept: a sleep ends up to a tenth of
# a millisecond late on a loaded kernel [s].
SPIN_S = 2e-4


def wait_until(deadline: float) -> float:
    """Waits until ``time.perf_counter()`` reaches ``deadline``: sleeps, then spins the last
    ``SPIN_S``. Returns how late the caller came [s]: 0 when it had to wait, else how far past
    the deadline it already was. Interrupts are heard."""
    late = time.perf_counter() - deadline
    if late >= 0.0:
        return late
    while True:
        remaining = deadline - time.perf_counter()
        if remaining <= 0.0:
            return 0.0
        if remaining > SPIN_S:
            time.sleep(remaining - SPIN_S)


class StopSignals:
    """SIGINT and SIGTERM, while a wall-clock loop runs, only *noted* (``requested``); the
    loop stops at its next safe point (``check``), between ticks.

    Python's own handler raises ``KeyboardInterrupt`` at whatever bytecode runs when the
    signal comes, and in a 1 kHz loop that is often inside a call into Drake, where pybind11
    takes the exception raised while converting an argument for a failed overload and
    reports a ``TypeError`` ("incompatible function arguments"): measured, a robot stopped
    by SIGTERM at the end of a driven run exited 1 with no report. Outside the main thread
    (where handlers cannot be set) nothing changes.
    """

    def __init__(self):
        self.requested = False
        self._previous = {}

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for number in (signal.SIGINT, signal.SIGTERM):
                previous = signal.getsignal(number)
                if previous is not signal.SIG_IGN:  # a shell's background job keeps SIGINT off
                    self._previous[number] = previous
                    signal.signal(number, self._note)
        return self

    def _note(self, number, frame) -> None:
        self.requested = True

    def check(self) -> None:
        """Raises ``KeyboardInterrupt`` here if a stop was asked for."""
        if self.requested:
            raise KeyboardInterrupt

    def __exit__(self, *exc) -> None:
        for number, previous in self._previous.items():
            signal.signal(number, previous)
