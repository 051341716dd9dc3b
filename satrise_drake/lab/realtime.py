"""What a wall-clock loop in Python needs from the interpreter."""

from __future__ import annotations

import contextlib
import gc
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
