"""SIGINT and SIGTERM as a request to stop, so that a long write ends with its complete episodes.

SIGTERM is what ``timeout``, ``docker stop`` and Slurm send; it must keep what SIGINT keeps.  The
first signal sets ``received``, the loop ends after its current step and the writer finalizes;
further signals (a user pressing Ctrl-C twice) are reported and ignored until the write is done,
instead of raising inside ``finalize``.  Messages go through ``os.write``, which is safe inside a
signal handler (``print`` is not reentrant).
"""

from __future__ import annotations

import os
import signal
import threading

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopSignals:
    """A context in which SIGINT/SIGTERM set ``received`` (the first signal's name) instead of raising."""

    def __init__(self, what: str = "the complete episodes"):
        self.what = what
        self.received: str | None = None
        self._saved: dict[int, object] = {}

    def _handle(self, signum: int, frame) -> None:
        name = signal.Signals(signum).name
        if self.received is None:
            self.received = name
            msg = f"\n{name}: stopping after this step; {self.what} are kept\n"
        else:
            msg = f"\n{name} again: still writing {self.what}, please wait\n"
        os.write(2, msg.encode())

    def __enter__(self) -> StopSignals:
        if threading.current_thread() is threading.main_thread():
            for s in STOP_SIGNALS:
                self._saved[s] = signal.signal(s, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        """Restore the handlers; after a stop request keep ignoring the signals instead, so that a
        further Ctrl-C cannot land between this exit and the process's end (it raised inside
        the dataset writer's ``__del__``, seen under load)."""
        for s, handler in self._saved.items():
            signal.signal(s, signal.SIG_IGN if self.received is not None else handler)
        self._saved.clear()
