"""SIGINT/SIGTERM for the node processes: a flag, never an exception, at every moment of their life.

`install()` runs first thing in every node's entry point (entry.py), before rclpy or the scenario
code is imported: Python's own SIGINT handler would raise KeyboardInterrupt wherever the signal lands
(inside an import, inside rclpy's teardown) and an uncaught KeyboardInterrupt ends the process by the
signal. The node's loop polls STOP; a second signal, or SIGTERM, sets HURRY (shorter waits at exit); after
that a signal changes nothing.
`leave()` ignores both signals for the interpreter's own finalization: it restores the default
handlers (death by the signal) for every signal that had a Python handler, but leaves SIG_IGN alone.

What no Python code can cover is the interpreter's own start-up before the entry point runs (tens of
ms; with the PyPI wheels' bootstrapper, which re-executes the interpreter, more). A parent that starts
a node with both signals blocked (`blocked()`: the launcher does) closes that window too: a signal
sent then stays pending, and `install()` unblocks it into our handler. A spawner that cannot block them
itself (ros2 launch) starts the console script behind LAUNCH_PREFIX, which does the same.
A process that `gaas launch` started (LAUNCHER in its environment) gets SIGTERM when the launcher dies,
even by SIGKILL (`follow_launcher`, Linux's parent-death signal): the loop nodes would otherwise run the
run to its end, and the recorder record until someone signals it.
Nothing imported here but the standard library.
"""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import Iterator
from contextlib import contextmanager


class Flag:
    """Set once, read anywhere; safe to set from a signal handler at any moment. (threading.Event.set takes
    a lock: a second signal that lands inside the first handler's set() then waits on that lock forever.
    Signals can come in a burst: a dying launcher sends one parent-death SIGTERM per exiting thread.)"""

    __slots__ = ("_set",)

    def __init__(self) -> None:
        self._set = False

    def set(self) -> None:
        self._set = True

    def is_set(self) -> bool:
        return self._set


STOP = Flag()     # SIGINT or SIGTERM: leave the spin loop (or abandon start-up)
HURRY = Flag()    # SIGTERM, or a second signal: do not wait long for readers at exit
SIGNALS = (signal.SIGINT, signal.SIGTERM)
_SIGTERM = int(signal.SIGTERM)     # a plain int: the handler compares without calling into the enum
LAUNCHER = "GAAS_LAUNCHER_PID"     # the PID of the launcher that started this process
# The command prefix of gaas.launch.py's processes: coreutils env (≥ 8.31) blocks both signals, then execs the
# console script (the mask is inherited across exec, the bootstrapper's re-exec included) until install().
# Only env's own start-up, under a millisecond after exec, precedes the block: a signal then ends the process
# by the signal (exit −2) before anything began.
LAUNCH_PREFIX = "env --block-signal=SIGINT,SIGTERM"
PR_SET_PDEATHSIG = 1               # linux/prctl.h


def _on_signal(signum: int, frame: object) -> None:  # noqa: ARG001
    # No call in here: Python runs a pending signal's handler at a call (or a loop's jump), so a burst of
    # signals nests handlers inside any call a handler makes, without end (RecursionError, seen under a
    # storm of 10⁵ signals/s). Plain stores leave a nested handler nowhere to start but this entry.
    if HURRY._set:                # nothing a further signal could change
        return
    if signum == _SIGTERM or STOP._set:
        HURRY._set = True
    STOP._set = True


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

    prctl = ctypes.CDLL(None, use_errno=True).prctl
    # prctl is variadic and reads arg2 as an unsigned long: passed as a 32-bit int it could carry garbage
    # above bit 31 (EINVAL, and no signal would ever come)
    prctl.argtypes = [ctypes.c_int] + [ctypes.c_ulong] * 4
    if prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0) != 0:
        print(f"warning: cannot follow the launcher (prctl: {os.strerror(ctypes.get_errno())}); this process "
              "outlives it if it dies", file=sys.stderr, flush=True)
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
    """The process is done (run report sent, rclpy shut down): ignore further signals until exit."""
    for s in SIGNALS:
        signal.signal(s, signal.SIG_IGN)
    return code
