"""SIGINT/SIGTERM for the node processes: a flag, never an exception, at every moment of their life.

`install()` runs first thing in every node's entry point (ros/entry.py), before rclpy or the scenario
code is imported: Python's own SIGINT handler would raise KeyboardInterrupt wherever the signal lands
(inside an import, inside rclpy's teardown) and an uncaught KeyboardInterrupt ends the process by the
signal. The node's loop polls STOP; a second signal, or SIGTERM, sets HURRY (shorter waits at exit).
`leave()` ignores both signals for the interpreter's own finalization: it restores the default
handlers (death by the signal) for every signal that had a Python handler, but leaves SIG_IGN alone.

What no Python code can cover is the interpreter's own start-up before the entry point runs (tens of
ms; with the PyPI wheels' bootstrapper, which re-executes the interpreter, more). A parent that starts
a node with both signals blocked (`blocked()`: the launcher does) closes that window too: a signal
sent then stays pending, and `install()` unblocks it into our handler.
A process that `gaas launch` started (LAUNCHER in its environment) gets SIGTERM when the launcher dies,
even by SIGKILL (`follow_launcher`, Linux's parent-death signal): the loop nodes would otherwise run the
run to its end, and the recorder record until someone signals it.
Nothing imported here but the standard library.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager

STOP = threading.Event()    # SIGINT or SIGTERM: leave the spin loop (or abandon start-up)
HURRY = threading.Event()   # SIGTERM, or a second signal: do not wait long for readers at exit
SIGNALS = (signal.SIGINT, signal.SIGTERM)
LAUNCHER = "GAAS_LAUNCHER_PID"     # the PID of the launcher that started this process
PR_SET_PDEATHSIG = 1               # linux/prctl.h


def _on_signal(signum: int, frame: object) -> None:  # noqa: ARG001
    if signum == signal.SIGTERM or STOP.is_set():
        HURRY.set()
    STOP.set()


def install() -> None:
    for s in SIGNALS:
        signal.signal(s, _on_signal)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, SIGNALS)     # a signal held back since exec arrives now


def follow_launcher() -> None:
    """SIGTERM to this process when the launcher that started it dies (at once if it has died already)."""
    pid = os.environ.get(LAUNCHER, "")
    if not pid.isdigit() or not sys.platform.startswith("linux"):
        return
    import ctypes

    ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
    if os.getppid() != int(pid):                   # gone before the prctl: no signal would come
        os.kill(os.getpid(), signal.SIGTERM)


@contextmanager
def blocked() -> Iterator[None]:
    """Around starting a child process: it begins life with SIGINT and SIGTERM blocked (the mask is
    inherited across exec), until its install(). Ours are delivered when the block ends."""
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def leave(code: int) -> int:
    """The process is done (exit report printed, rclpy shut down): ignore further signals until exit."""
    for s in SIGNALS:
        signal.signal(s, signal.SIG_IGN)
    return code
