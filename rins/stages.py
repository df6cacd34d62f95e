"""The full-rate stages of a run (``rins.simulation.simulate``): the chunks measured and
navigated in threads of their own while the caller outputs the chunk before, or one after
the other in the caller's thread.

Measured (``python -m tools.run_breakdown --baseline DIR``, the 60 h paper run, warm
cache): the error series and the HDF5 blocks of the output (0.24-0.26 s) and the
increments and sensor errors (0.2-0.3 s) are done beside the mechanization (1.3-1.5 s)
instead of before and after it; the kernels release the GIL, the caller's Python holds
it between them.
"""
import queue
import threading
import time

import numpy as np

from .core.strapdown import STATE_SIZE

SLOTS = 3           # chunks in flight in a threaded run: measured, navigated, output


class _Slot:
    """The buffers of one chunk in flight: true and measured increments (m, 3) each, the
    output rows of its navigation; k, c: its first sample and length, rows: its rows;
    extra: (out_rows, row_width) rows ``measure`` fills for the chunk's output rows (a
    run's true biases), or None; measured: what ``measure`` returned for it."""

    def __init__(self, m, out_rows, row_width=0):
        self.arrays = tuple(np.empty((m, 3)) for _ in range(4))   # th, dv, mth, mdv
        self.out = np.empty((out_rows, STATE_SIZE))
        self.extra = np.empty((out_rows, row_width)) if row_width else None
        self.k = self.c = self.rows = 0
        self.measured = None


class _Failure:
    """An exception of a stage thread, handed down the queues to the caller's thread."""

    def __init__(self, error):
        self.error = error


class FullRate:
    """The full-rate loop of a run over chunks of m samples, in two stages: ``measure``
    (true increments, sensor errors, lever-arm compensation) and ``navigate`` (the
    mechanization), then ``output`` (IMU sink, output rows) in the caller's thread.

    threaded: each stage in a thread of its own, chunk i navigated while chunk i + 1 is
    measured and chunk i - 1 is output (SLOTS buffer sets in turn): the kernels release
    the GIL, so on two cores the error series and the HDF5 blocks of the output are done
    beside the mechanization instead of after it. Else (a run of one thread: the workers
    of a sweep) the three one after the other in the caller's thread. Each stage takes
    the chunks in order, so the results are the same bits either way. An exception of a
    stage is raised in the caller's thread; one of the caller's (an interrupt, a full
    disk) stops the stages after the chunk they are on.

    row_width: with it, each slot has an (out_rows, row_width) buffer, passed to
    ``measure`` as its last argument, for rows measured beside the increments (the true
    sensor biases at the output rows): buffers made once, as the others, so that memory
    does not depend on the run."""

    JOIN = 1.0          # s: the longest wait for a stage to end after an exception

    def __init__(self, m, out_rows, threaded, row_width=0):
        self.m, self.threaded = m, threaded
        self.slots = [_Slot(m, out_rows, row_width) for _ in range(SLOTS if threaded else 1)]
        self.seconds = [0.0, 0.0]           # measure, navigate: seconds of work

    def _chunks(self, n_steps):
        k = 1
        while k <= n_steps:
            c = min(self.m, n_steps - k + 1)
            yield k, c
            k += c

    def _measure(self, slot, measure):
        t0 = time.perf_counter()
        extra = () if slot.extra is None else (slot.extra,)
        slot.measured = measure(slot.k, slot.c, *(a[:slot.c] for a in slot.arrays), *extra)
        self.seconds[0] += time.perf_counter() - t0

    def _navigate(self, slot, navigate):
        t0 = time.perf_counter()
        _, _, mth, mdv = slot.arrays
        slot.rows = navigate(mth[:slot.c], mdv[:slot.c], slot.k, slot.out)
        self.seconds[1] += time.perf_counter() - t0

    def run(self, n_steps, measure, navigate, output):
        if not self.threaded:
            slot = self.slots[0]
            for slot.k, slot.c in self._chunks(n_steps):
                self._measure(slot, measure)
                self._navigate(slot, navigate)
                output(slot)
            return
        free, measured, navigated = queue.Queue(), queue.Queue(), queue.Queue()
        for slot in self.slots:
            free.put(slot)
        stop = threading.Event()

        def measuring():
            try:
                for k, c in self._chunks(n_steps):
                    slot = free.get()
                    if slot is None or stop.is_set():
                        return
                    slot.k, slot.c = k, c
                    self._measure(slot, measure)
                    measured.put(slot)
                measured.put(None)
            except BaseException as e:      # noqa: B036 - raised in the caller's thread
                measured.put(_Failure(e))

        def navigating():
            try:
                while True:
                    slot = measured.get()
                    if slot is None or isinstance(slot, _Failure) or stop.is_set():
                        navigated.put(slot)
                        return
                    self._navigate(slot, navigate)
                    navigated.put(slot)
            except BaseException as e:      # noqa: B036 - raised in the caller's thread
                navigated.put(_Failure(e))

        stages = [threading.Thread(target=f, name=f"rins-{f.__name__}", daemon=True)
                  for f in (measuring, navigating)]
        for t in stages:
            t.start()
        done = False
        try:
            while True:
                slot = navigated.get()
                if slot is None:
                    break
                if isinstance(slot, _Failure):
                    raise slot.error
                output(slot)
                free.put(slot)
            done = True
        finally:
            stop.set()
            free.put(None)                  # wake a stage waiting for a chunk
            measured.put(None)
            for t in stages:
                t.join(None if done else self.JOIN)
