"""Whether this process has been told to stop (SIGTERM, SIGINT), whoever handles the signal.

A Snakemake job step catches SIGTERM itself and only takes note of it ("finish the running
jobs"): a job signalled while it renders a deck, or between two engine runs, would start an
engine afterwards and run it to its end, long after the scheduler that sent the signal
(``scancel``, a time limit) or the stopped workflow has gone. The engines and packs started
here ask :func:`requested` first.

Python's C-level signal handler writes the number of every signal it catches to the
*wakeup fd* (``signal.set_wakeup_fd``), whichever Python handler then runs. :func:`watch`,
called once from the main thread (the Snakefile), points it at a pipe that
:func:`requested` reads; it is a record of the signals, not a handler, and changes no
handler. A signal left at its default disposition ends the process before anything here.
"""

from __future__ import annotations

import os
import signal
import threading

STOPS = frozenset({signal.SIGTERM, signal.SIGINT})

_lock = threading.Lock()
_pipe: int | None = None  # the read end, once watch() has run
_seen: int | None = None  # the first stop signal read from it


def watch() -> None:
    """Record the stop signals this process catches from now on (call from the main thread).

    Does nothing when the wakeup fd is already in use (an event loop's signal handling),
    or when called again.
    """
    global _pipe
    with _lock:
        if _pipe is not None or threading.current_thread() is not threading.main_thread():
            return
        read, write = os.pipe()
        os.set_blocking(read, False)
        os.set_blocking(write, False)
        if signal.set_wakeup_fd(write, warn_on_full_buffer=False) != -1:  # someone else's
            signal.set_wakeup_fd(-1)
            os.close(read)
            os.close(write)
            return
        _pipe = read


def requested() -> int | None:
    """The first stop signal (SIGTERM, SIGINT) this process has caught, or None.

    None also where :func:`watch` has not run (a test calling a stage directly).
    """
    global _seen
    with _lock:
        if _pipe is None or _seen is not None:
            return _seen
        while True:
            try:
                chunk = os.read(_pipe, 512)
            except BlockingIOError:
                return _seen
            if not chunk:
                return _seen
            _seen = next((number for number in chunk if number in STOPS), None)
            if _seen is not None:
                return _seen


def defer_snakemake_stop() -> None:
    """Make Snakemake's SIGTERM handler safe to run at any moment (call before it is set).

    Snakemake 9.27's ``JobScheduler.exit_gracefully`` takes the scheduler's lock, a
    non-reentrant ``threading.Lock``. Python runs a signal handler in the main thread,
    between two of its bytecodes, and the main thread holds that lock while it selects
    jobs (the ILP solver) or post-processes finished ones (the latency wait): a SIGTERM
    arriving then waits for a lock its own thread holds, and the process hangs for good.
    The handler is deferred to a thread, which takes the lock once the main thread lets
    it go and then does exactly what the handler does.
    """
    from snakemake.scheduling.job_scheduler import JobScheduler

    handler = JobScheduler.exit_gracefully
    if getattr(handler, "deferred", False):
        return

    def exit_gracefully(self, *args):
        threading.Thread(target=handler, args=(self, *args), daemon=True,
                         name="granwave-sigterm").start()

    exit_gracefully.deferred = True
    JobScheduler.exit_gracefully = exit_gracefully
