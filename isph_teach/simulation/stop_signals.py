"""Ending a run cleanly on Ctrl-C or SIGTERM: one place that compiled code cannot bypass.

While a run is in its time loop (and while it writes its results), SIGINT and SIGTERM do not
raise anything: the handler of :class:`StopRequest` only records the signal, and the loop
checks it between steps. So a signal that arrives inside a compiled kernel (where Python
cannot raise) or while results are being written simply ends the run after the current
step, with everything written; a second signal changes nothing. The handlers are installed
only in the main thread (Python's rule for signal handlers); elsewhere the loop keeps its
KeyboardInterrupt handling. In a notebook a kernel interrupt is a SIGINT, so it stops a run
the same way.
"""
import signal
import threading

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopRequest:
    """Context manager: within it, SIGINT/SIGTERM set :attr:`signum` instead of acting."""

    def __init__(self):
        self.signum = None
        self._old = {}
        self._outer = None

    def _handler(self, signum, frame):
        if self.signum is None:
            self.signum = signum
        if self._outer is not None:
            self._outer._handler(signum, frame)

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for s in SIGNALS:
                self._old[s] = signal.signal(s, self._handler)
            # nested in another StopRequest (the command line's, around a whole command): a
            # signal that came before this one was entered counts here too, and one that
            # comes now is passed on
            outer = getattr(self._old.get(signal.SIGINT), "__self__", None)
            if isinstance(outer, StopRequest):
                self._outer = outer
                self.signum = outer.signum
        return self

    def __exit__(self, *exc):
        for s, old in self._old.items():
            signal.signal(s, old)
        self._old = {}
        return False

    @property
    def requested(self):
        return self.signum is not None

    @property
    def name(self):
        return signal.Signals(self.signum).name if self.signum is not None else None

    @property
    def exit_code(self):
        """128 + the signal number, as a shell reports a process ended by it (130, 143)."""
        return 128 + self.signum if self.signum is not None else 0
