"""`python -m bench [--quick] [--only NAME …]`: run the benchmarks, print a Markdown table."""

from __future__ import annotations

import argparse
import platform
import os
import time

from . import lockstep, plants, realtime, recording, simulation, startup, synthesis
from .common import HEADER

SUITES = {"startup": startup.bench, "lockstep": lockstep.bench, "realtime": realtime.bench, "synthesis": synthesis.bench, "simulation": simulation.bench,
          "recording": recording.bench, "plants": plants.bench}


def main() -> None:
    p = argparse.ArgumentParser(prog="python -m bench")
    p.add_argument("--quick", action="store_true", help="a run under two minutes")
    p.add_argument("--only", nargs="+", choices=sorted(SUITES))
    args = p.parse_args()
    print(f"machine: {platform.platform()}, {os.cpu_count()} cores, Python {platform.python_version()}; "
          f"{'quick' if args.quick else 'full'} run at {time.strftime('%Y-%m-%d %H:%M')}")
    print(HEADER)
    for name in args.only or SUITES:
        start = time.perf_counter()
        for row in SUITES[name](args.quick):
            print(row.markdown(), flush=True)
        print(f"<!-- {name}: {time.perf_counter() - start:.1f} s -->", flush=True)


if __name__ == "__main__":
    main()
