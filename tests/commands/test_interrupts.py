"""rins.commands.interrupts.SignalGuard where Python drops exceptions: a signal that lands in a
weakref callback none of its frame tests know (numba's type disposal did, in a cold
start's compile) must still end the run, and print nothing."""
import os
import signal
import time
import weakref

import pytest

from rins.commands.interrupts import Interrupted, SignalGuard


def test_a_signal_in_an_unknown_weakref_callback_is_delivered_again(capsys):
    class Thing:
        pass

    def callback(ref):
        os.kill(os.getpid(), signal.SIGTERM)    # handled here, inside the callback
        for _ in range(1000):                   # (bytecodes for the handler to run in)
            pass

    with SignalGuard() as guard:
        thing = Thing()
        ref = weakref.ref(thing, callback)
        with pytest.raises(Interrupted) as info:
            del thing                           # the callback runs; its Interrupted is dropped
            time.sleep(2.0)                     # ... and the signal comes again, here
        assert info.value.signum == signal.SIGTERM
        assert guard.received == signal.SIGTERM
    assert ref() is None
    assert "Exception ignored" not in capsys.readouterr().err
