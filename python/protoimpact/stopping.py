"""Stopping cleanly on SIGTERM and SIGINT (a batch system's end of allocation, ``kill``, Ctrl-C).

The handler raises KeyboardInterrupt, the path on which a run writes its checkpoint and status
before it stops, and it also remembers the request: Python drops an exception raised while it runs
a weakref or ``__del__`` callback, so a signal that lands there would otherwise be lost and the run
would go on.  The run loop asks :func:`stop_requested` after every step.  Signals after the first
are ignored: the stop they ask for is under way.  A command stopped so exits with the shell's
code for the signal, 128 + its number: 130 for SIGINT (Ctrl-C), 143 for SIGTERM.
"""

from __future__ import annotations

__all__ = ["stop_cleanly_on_signals", "stop_requested", "interrupt_exit_code"]

_requested = False
_signum: int | None = None  # the signal that asked for the stop


def stop_requested() -> bool:
    """Whether SIGTERM or SIGINT has arrived since :func:`stop_cleanly_on_signals`."""
    return _requested


def interrupt_exit_code() -> int:
    """The exit status of a command stopped by an interrupt: 128 + the number of the signal that
    stopped it (SIGINT when none was recorded: a KeyboardInterrupt of Python's own handler)."""
    import signal

    return 128 + (_signum or signal.SIGINT)


def _raise_interrupt(signum, frame):
    global _requested, _signum
    if _requested:
        # already stopping: a second signal (Ctrl-C reaches a sweep's workers, and then the sweep's
        # own SIGTERM) must not break off the checkpoint the first one is writing
        return
    _requested = True
    _signum = int(signum)
    raise KeyboardInterrupt(f"signal {signum}")


def stop_cleanly_on_signals() -> None:
    """SIGTERM and SIGINT (even where a background shell set it to be ignored) raise
    KeyboardInterrupt and set :func:`stop_requested`."""
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():  # (signal handlers live there only)
        signal.signal(signal.SIGTERM, _raise_interrupt)
        signal.signal(signal.SIGINT, _raise_interrupt)
