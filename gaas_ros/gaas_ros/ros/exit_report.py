"""The line every process we start prints as it ends; the launcher reads it (summary, loss check, memory)."""

from __future__ import annotations

import faulthandler
import json
import os
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager

from .timeouts import ACK_TIMEOUT, DELIVER_TIMEOUT, SHUTDOWN_GRACE  # noqa: F401  (one place: ros/timeouts.py)

PREFIX = "gaas-exit "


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
    """Around destroy_node / rclpy shutdown, after the exit report: if the teardown hangs (it can, on a
    loaded machine, and the launcher's SIGKILL would then make a good run a failure), say so and exit with
    `code` anyway. Everything the process had to say was already said and flushed."""
    def give_up() -> None:
        print(f"{name}: rclpy shutdown hung for {SHUTDOWN_GRACE:g} s after the exit report; exiting",
              file=sys.stderr, flush=True)
        os._exit(code)

    timer = threading.Timer(SHUTDOWN_GRACE, give_up)
    timer.daemon = True
    timer.start()
    # The timer needs the GIL; a teardown that hangs holding it (seen once under heavy load: the recorder
    # was SIGKILLed after printing its exit report) is ended by faulthandler's own thread, which does not,
    # with every thread's stack on stderr to show where (exit 1: such a hang is a fault).
    faulthandler.dump_traceback_later(2 * SHUTDOWN_GRACE, exit=True)
    try:
        yield
    finally:
        timer.cancel()
        faulthandler.cancel_dump_traceback_later()
