"""The line every process we start prints as it ends; the launcher reads it (summary, loss check, memory)."""

from __future__ import annotations

import faulthandler
import json
import os
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager

from .timeouts import ACK_TIMEOUT, DELIVER_TIMEOUT, EXIT_MARGIN, SHUTDOWN_GRACE  # noqa: F401  (ros/timeouts.py)

PREFIX = "gaas-exit "
TEARDOWN = "gaas-teardown "      # then the exit code; printed as the rclpy/DDS teardown starts (bounded_shutdown)


def rss_mb() -> float:
    """Resident memory of this process [MiB] (Linux /proc)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def exit_line(counts: dict[str, int], rss_start: float | None, unacked: list[str] | None = None,
              loop_s: float | None = None) -> str:
    """Messages per topic (published by a node, or recorded by the recorder), resident memory, the topics
    some reader had not acknowledged when the node left, and (the plant) the wall time of its loop."""
    line = {"counts": counts, "rss_start_mb": rss_start, "rss_end_mb": rss_mb(), "unacknowledged": unacked or []}
    if loop_s is not None:
        line["loop_s"] = loop_s
    return PREFIX + json.dumps(line)


@contextmanager
def bounded_shutdown(name: str, code: int) -> Iterator[None]:
    """Around destroy_node / rclpy shutdown, after the exit report: if the teardown hangs (the launcher's
    SIGKILL would then make a good run a failure), end the process anyway with `code`, announced first on
    stdout (TEARDOWN): everything it had to say was already said and flushed.
    A hang that releases the GIL: the timer says so and exits with `code`. A hang that holds it starves
    every Python thread. FastDDS 2.14 does that: destroying the last node destroys the participant, and
    DomainParticipant::set_listener(nullptr) busy-spins while a discovery callback of a peer that leaves
    at the same moment is in flight (eProsima/Fast-DDS#6513; it spins under rcl_node_fini → rmw
    destroy_participant, in the recorder too). Then faulthandler's own thread prints every thread's
    stack after 2 × SHUTDOWN_GRACE, and SIGALRM, at its
    default action, ends the process half a second later; the launcher reads a SIGALRM after TEARDOWN as
    `code`. The interpreter's exit comes next, with SIGINT and SIGTERM ignored (stopping.leave), so the alarm is
    left armed for it: a process still there EXIT_MARGIN later is ended the same way (stacks half a
    second before). The caller exits right after this block."""
    def give_up() -> None:
        print(f"{name}: rclpy shutdown hung for {SHUTDOWN_GRACE:g} s after the exit report; exiting",
              file=sys.stderr, flush=True)
        os._exit(code)

    print(f"{TEARDOWN}{code}", flush=True)
    timer = threading.Timer(SHUTDOWN_GRACE, give_up)
    timer.daemon = True
    timer.start()
    watch(2 * SHUTDOWN_GRACE)
    try:
        yield
    finally:
        timer.cancel()
        watch(EXIT_MARGIN - 0.5)


def watch(stacks_after: float) -> None:
    """Every thread's stack on stderr after `stacks_after` s, then SIGALRM at its default action (it needs
    no GIL) half a second later; replaces the watch before."""
    faulthandler.dump_traceback_later(stacks_after, exit=False)
    signal.signal(signal.SIGALRM, signal.SIG_DFL)
    signal.setitimer(signal.ITIMER_REAL, stacks_after + 0.5)
