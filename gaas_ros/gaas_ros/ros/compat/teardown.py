"""A teardown that cannot hang a process whose run is done.

Limitation: FastDDS 2.14 can busy-spin for good in DomainParticipant::set_listener(nullptr) while destroying a
    participant whose peer leaves at the same moment, holding the GIL; the process would then be killed, and a
    complete run counted as failed.
Upstream: eProsima/Fast-DDS#6513.
Remove when: the distro's FastDDS carries the fix (Jazzy's wheels ship 2.14).
Drift test: tests/test_teardown.py
"""

from __future__ import annotations

import ctypes
import faulthandler
import os
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager

from ..timeouts import EXIT_MARGIN, SHUTDOWN_GRACE, STACKS_LEAD


@contextmanager
def bounded_shutdown(name: str, code: int) -> Iterator[None]:
    """Around destroy_node / rclpy shutdown, after the run report (ros/run_report.py, which carries `code`): if
    the teardown hangs (the launcher's SIGKILL would then make a good run a failure), end the process anyway
    with `code`: everything it had to say was already said.
    A hang that releases the GIL: the timer says so and exits with `code`. A hang that holds it starves
    every Python thread. FastDDS 2.14 does that: destroying the last node destroys the participant, and
    DomainParticipant::set_listener(nullptr) busy-spins while a discovery callback of a peer that leaves
    at the same moment is in flight (eProsima/Fast-DDS#6513; it spins under rcl_node_fini → rmw
    destroy_participant, in the recorder too). Then faulthandler's own thread prints every thread's
    stack after 2 × SHUTDOWN_GRACE, and half a second later a libc timer thread calls `_exit(code)` (`watch`;
    where that timer is unavailable, SIGALRM at its default action, which the launcher reads as the code of
    the run report). The interpreter's exit comes next, with SIGINT and SIGTERM ignored (stopping.leave), so the
    watch is left armed for it: a process still there EXIT_MARGIN later is ended the same way (stacks half a
    second before). The caller exits right after this block."""
    def give_up() -> None:
        print(f"{name}: rclpy shutdown hung for {SHUTDOWN_GRACE:g} s after the run report; exiting",
              file=sys.stderr, flush=True)
        os._exit(code)

    timer = threading.Timer(SHUTDOWN_GRACE, give_up)
    timer.daemon = True
    timer.start()
    watch(2 * SHUTDOWN_GRACE, code)
    try:
        yield
    finally:
        timer.cancel()
        watch(EXIT_MARGIN - STACKS_LEAD, code)


def watch(stacks_after: float, code: int) -> None:
    """Every thread's stack on stderr after `stacks_after` s, then `_exit(code)` half a second later from a
    thread of libc's own (needs no GIL, no signal: the process ends with its announced code, which is how
    `ros2 launch` and launch_test see it too); SIGALRM at its default action where that timer is not
    available. Replaces the watch before."""
    faulthandler.dump_traceback_later(stacks_after, exit=False)
    if not _NATIVE_EXIT.arm(stacks_after + STACKS_LEAD, code):
        signal.signal(signal.SIGALRM, signal.SIG_DFL)
        signal.setitimer(signal.ITIMER_REAL, stacks_after + STACKS_LEAD)


class _NativeExit:
    """A POSIX timer (CLOCK_MONOTONIC, SIGEV_THREAD) whose notification is libc's `_exit(code)` itself: glibc
    runs it on a thread that never touches Python. x86-64 and aarch64 glibc layouts (struct sigevent: 64
    bytes, the function pointer at offset 16; union sigval passed as its int)."""

    class _Sigevent(ctypes.Structure):
        _fields_ = [("value", ctypes.c_void_p), ("signo", ctypes.c_int), ("notify", ctypes.c_int),
                    ("function", ctypes.c_void_p), ("attribute", ctypes.c_void_p), ("pad", ctypes.c_int * 8)]

    class _Itimerspec(ctypes.Structure):
        _fields_ = [("interval_s", ctypes.c_long), ("interval_ns", ctypes.c_long),
                    ("value_s", ctypes.c_long), ("value_ns", ctypes.c_long)]

    def __init__(self) -> None:
        self.timer: ctypes.c_void_p | None = None
        self.code: int | None = None

    def arm(self, after: float, code: int) -> bool:
        """Exit with `code` `after` s from now (re-armed if called again); False if it cannot be set up."""
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            if self.code != code and self.timer is not None:
                libc.timer_delete(self.timer)
                self.timer = None
            if self.timer is None:
                ev = self._Sigevent(value=code, notify=2,                        # SIGEV_THREAD
                                    function=ctypes.cast(libc._exit, ctypes.c_void_p).value)
                timer = ctypes.c_void_p()
                if libc.timer_create(1, ctypes.byref(ev), ctypes.byref(timer)) != 0:     # CLOCK_MONOTONIC
                    return False
                self.timer, self.code = timer, code
            s, ns = int(after), int((after - int(after)) * 1e9)
            return libc.timer_settime(self.timer, 0, ctypes.byref(self._Itimerspec(0, 0, s, ns)), None) == 0
        except (OSError, AttributeError):
            return False


_NATIVE_EXIT = _NativeExit()
