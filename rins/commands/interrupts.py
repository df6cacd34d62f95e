"""Signals during a run: SIGINT, SIGTERM and SIGHUP end it cleanly, whenever they come.

Python delivers a signal by raising in whatever bytecode runs next. Inside h5py that may
be a weakref finalizer, where the exception is printed ("Exception ignored in ...") and
dropped: the run then goes on and replaces the output it was told to stop writing. So
the handler here raises ``Interrupted`` only outside *protected* sections; inside one
(every HDF5 call, the final rename) it records the signal, and the section raises it
when it ends, at a point where the writer's clean-up runs in order.

    with SignalGuard() as guard:          # handlers installed, old ones restored after
        ...                               # a signal raises Interrupted here
        with guard.protected():
            write_hdf5()                  # a signal is recorded, raised on exit
        guard.check()                     # last chance before the rename

Exit statuses follow the shell's convention, 128 + signal number: 130 (SIGINT), 143
(SIGTERM), 129 (SIGHUP).
"""
import os
import signal
import sys
import threading
from contextlib import contextmanager

SIGNALS = tuple(s for s in (getattr(signal, n, None) for n in ("SIGINT", "SIGTERM", "SIGHUP"))
                if s is not None)


class Interrupted(BaseException):
    """A run ended by a signal. A BaseException, like KeyboardInterrupt, so that no
    ``except Exception`` on the way swallows it."""

    def __init__(self, signum):
        super().__init__(signum)
        self.signum = int(signum)

    @property
    def name(self):
        return signal.Signals(self.signum).name

    @property
    def exit_status(self):
        return 128 + self.signum


def _in_finalizer(frame):
    """True when ``frame`` runs where Python prints and drops an exception: an object
    finalizer, a weakref callback (importlib's module locks have one), or a callback
    from C (llvmlite's, while numba loads its cached kernels)."""
    while frame is not None:
        code = frame.f_code
        if (code.co_name == "__del__" or code.co_filename.endswith("weakref.py")
                or "llvmlite" in code.co_filename
                or code.co_filename.startswith("<frozen importlib")):
            return True
        frame = frame.f_back
    return False


class SignalGuard:
    """Installs the handlers of SIGNALS for the duration of a ``with`` block.

    ``at_exit``: what the signals do after the block, 'restore' (the handlers before it) or
    'ignore' (the command line's choice: once its work is committed, a signal during the
    interpreter's shutdown, while it joins its threads, has nothing left to stop)."""

    def __init__(self, at_exit="restore"):
        self.at_exit = at_exit
        self.received = None
        self._depth = 0
        self._old = {}
        self._timers = []
        self._active = False
        self._old_hook = sys.unraisablehook

    def _redeliver(self, signum):
        if self._active:          # never after the handlers are gone: that would kill
            os.kill(os.getpid(), signum)

    def _handler(self, signum, frame):
        if self.received is None:
            self.received = signum
        if self._depth == 0:
            if _in_finalizer(frame):
                # raised in a __del__ or a weakref callback (llvmlite and h5py objects
                # going away), the exception would be printed and dropped: deliver the
                # signal again in a moment, outside the finalizer
                self._later(signum)
                return
            raise Interrupted(signum)

    def _later(self, signum):
        timer = threading.Timer(0.02, self._redeliver, (signum,))
        timer.daemon = True
        self._timers.append(timer)
        timer.start()

    def _unraisable(self, unraisable):
        # the Interrupted of a finalizer or weakref callback that _in_finalizer does not
        # know (numba's type disposal, during a compile), which Python drops: not printed,
        # and the signal delivered again in a moment, outside it
        if isinstance(unraisable.exc_value, Interrupted):
            self._later(unraisable.exc_value.signum)
            return
        self._old_hook(unraisable)

    def __enter__(self):
        self._active = True
        self._old_hook = sys.unraisablehook
        sys.unraisablehook = self._unraisable
        for s in SIGNALS:
            try:
                self._old[s] = signal.signal(s, self._handler)
            except (ValueError, OSError):     # not the main thread, or not on this OS
                pass
        return self

    def __exit__(self, *exc):
        self._active = False
        sys.unraisablehook = self._old_hook
        for t in self._timers:
            t.cancel()
        for s, old in self._old.items():
            signal.signal(s, old if self.at_exit == "restore" else signal.SIG_IGN)
        self._old.clear()
        return False

    @contextmanager
    def protected(self, final=False):
        """A section in which a signal is only recorded; it is raised when the section
        ends (unless the section is already ending by an exception). ``final``: the
        section is the point of no return (the rename of a complete output): a signal
        that arrives in it is dropped, since there is nothing left to stop."""
        self._depth += 1
        try:
            yield
        finally:
            self._depth -= 1
        if final:
            self.received = None
        self.check()

    def check(self):
        """Raise ``Interrupted`` if a signal was recorded (outside any protected section)."""
        if self.received is not None and self._depth == 0:
            raise Interrupted(self.received)

    def raise_if_received(self):
        """Raise ``Interrupted`` if a signal was recorded, even inside a protected section
        (the writer calls it just before its rename)."""
        if self.received is not None:
            raise Interrupted(self.received)

    def wrap(self, fn):
        """``fn`` run inside a protected section (for callbacks such as an IMU sink)."""
        if fn is None:
            return None

        def protected_call(*args, **kwargs):
            with self.protected():
                return fn(*args, **kwargs)
        return protected_call
