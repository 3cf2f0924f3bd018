"""Stopping cleanly on SIGTERM and SIGINT (a batch system's end of allocation, ``kill``, Ctrl-C).

The handler raises KeyboardInterrupt, the path on which a run writes its checkpoint and status
before it stops, and it also remembers the request: Python drops an exception raised while it runs
a weakref or ``__del__`` callback, so a signal that lands there would otherwise be lost and the run
would go on.  The run loop stops on it after every step (:func:`raise_if_stop_requested`).  Signals after the first
are ignored: the stop they ask for is under way.

A signal that lands inside h5py is not raised there: h5py's compiled lock cannot pass an exception
raised in its calls on ("FastRLock.__exit__ returned a result with an exception set", a SystemError
that would mark the run failed instead of interrupted, and could leave a file half written).  The
request is kept and the signal delivered again to the main thread every RETRY_S seconds until it
lands outside h5py, or until the run loop, seeing the request after a step, stops on its own
(:func:`raise_if_stop_requested`).  A command stopped so exits with the shell's
code for the signal, 128 + its number: 130 for SIGINT (Ctrl-C), 143 for SIGTERM.
"""

from __future__ import annotations

__all__ = ["stop_cleanly_on_signals", "stop_requested", "raise_if_stop_requested", "interrupt_exit_code"]

_requested = False
_raised = False  # the KeyboardInterrupt of the request has been raised
_signum: int | None = None  # the signal that asked for the stop
#: how soon a signal that landed inside h5py is delivered again [s]
RETRY_S = 0.05
#: modules an exception must not be raised inside (see the module docstring)
_UNINTERRUPTIBLE = ("h5py",)


def stop_requested() -> bool:
    """Whether SIGTERM or SIGINT has arrived since :func:`stop_cleanly_on_signals`."""
    return _requested


def raise_if_stop_requested(reason: str) -> None:
    """Raises KeyboardInterrupt(``reason``) if a stop was requested — the run loop's own check
    after every step.  The stop then counts as raised: a signal still to be
    delivered again (one that landed inside h5py) is ignored when it comes, instead of breaking
    off the checkpoint and status the stop is writing."""
    global _raised
    if _requested:
        _raised = True
        raise KeyboardInterrupt(reason)


def interrupt_exit_code() -> int:
    """The exit status of a command stopped by an interrupt: 128 + the number of the signal that
    stopped it (SIGINT when none was recorded: a KeyboardInterrupt of Python's own handler)."""
    import signal

    return 128 + (_signum or signal.SIGINT)


def _inside_uninterruptible(frame) -> bool:
    """Whether the main thread, interrupted at ``frame``, is running code of _UNINTERRUPTIBLE."""
    while frame is not None:
        name = frame.f_globals.get("__name__", "")
        if any(name == m or name.startswith(m + ".") for m in _UNINTERRUPTIBLE):
            return True
        frame = frame.f_back
    return False


def _deliver_again(signum: int) -> None:
    import signal
    import threading

    main = threading.main_thread().ident
    timer = threading.Timer(RETRY_S, signal.pthread_kill, (main, signum))
    timer.daemon = True
    timer.start()


def _raise_interrupt(signum, frame):
    global _requested, _raised, _signum
    if _raised:
        # already stopping: a second signal (Ctrl-C reaches a sweep's workers, and then the sweep's
        # own SIGTERM) must not break off the checkpoint the first one is writing
        return
    if not _requested:
        _requested = True
        _signum = int(signum)
    if _inside_uninterruptible(frame):
        _deliver_again(_signum)
        return
    _raised = True
    raise KeyboardInterrupt(f"signal {_signum}")


def stop_cleanly_on_signals() -> None:
    """SIGTERM and SIGINT (even where a background shell set it to be ignored) raise
    KeyboardInterrupt and set :func:`stop_requested`."""
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():  # (signal handlers live there only)
        signal.signal(signal.SIGTERM, _raise_interrupt)
        signal.signal(signal.SIGINT, _raise_interrupt)
