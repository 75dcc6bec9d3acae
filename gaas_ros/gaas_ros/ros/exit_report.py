"""The line every process we start prints as it ends; the launcher reads it (summary, loss check, memory)."""

from __future__ import annotations

import json
import os

PREFIX = "gaas-exit "


def rss_mb() -> float:
    """Resident memory of this process [MiB] (Linux /proc)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def exit_line(counts: dict[str, int], rss_start: float | None) -> str:
    """Messages per topic (published by a node, or recorded by the recorder) and resident memory."""
    return PREFIX + json.dumps({"counts": counts, "rss_start_mb": rss_start, "rss_end_mb": rss_mb()})
