"""The harness of a node process: `bootstrap()` (DDS on loopback, the run's FastDDS profile, signals that only
ask to stop), then `run(factory)`: configure and activate (autostart), spin until the run completes or a
stop is asked, publish the run report, and a teardown that cannot hang (ros/compat/teardown.py). Its exit code.
"""

from __future__ import annotations

import faulthandler
import os
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Callable

from . import dds, stopping

if TYPE_CHECKING:
    from .gaas_node import GaasNode


def bootstrap() -> None:
    """Before rclpy creates a participant: DDS stays on loopback unless the user chose otherwise, the lockstep
    participant lease (ros/dds.py), SIGINT/SIGTERM as flags (ros/stopping.py). Idempotent."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    dds.use_profile()
    stopping.install()


def run(factory: Callable[[], GaasNode], argv: list[str] | None = None) -> int:
    """Spin a node until its run completes or it is stopped (ros2/demos talker style). Returns the exit code.

    With GAAS_PROFILE=DIR set, the run is profiled (cProfile) into DIR/<node>.prof (for benchmarks); with
    GAAS_PROFILE_CPU=1 too, by the main thread's CPU time instead of wall time (a wait for the CPU on a busy
    machine then counts for nothing).
    """
    target = os.environ.get("GAAS_PROFILE")
    if target:
        import cProfile

        profiler = cProfile.Profile(time.thread_time) if os.environ.get("GAAS_PROFILE_CPU") else cProfile.Profile()
        code = profiler.runcall(_run, factory, argv)
        Path(target).mkdir(parents=True, exist_ok=True)
        profiler.dump_stats(str(Path(target) / f"{factory.__name__}.prof"))
        return code
    return _run(factory, argv)


def _run(factory: Callable[[], GaasNode], argv: list[str] | None) -> int:
    # SIGINT/SIGTERM only set a flag (ros/stopping.py, installed by the entry point; again here for callers
    # that come in another way), seen between spins: an exception raised inside a callback (say right
    # after a publish, before its count) would leave the run report short of what was sent.
    bootstrap()
    import rclpy
    from rclpy.executors import ExternalShutdownException

    from ..core.errors import GaasError
    from .gaas_node import SUCCESS
    from .compat.lean import spin_loop
    from .compat.rcl_take import GuardedExecutor
    from .compat.teardown import bounded_shutdown
    from .timeouts import LINGER

    STOP = stopping.STOP
    faulthandler.enable()      # a crash inside rclpy/DDS prints the Python stack it happened under
    rclpy.init(args=argv if argv is not None else sys.argv,
               signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = None
    code = 0
    # One executor for the whole run: rclpy.spin_once(node) would add and remove the node (and rebuild
    # its wait set) on every call.
    executor = GuardedExecutor()
    loop = None
    try:
        node = factory()
        if node.autostart and not STOP.is_set():
            if node.trigger_configure() != SUCCESS:
                if not STOP.is_set():
                    print(f"error: {node.configured_error}", file=sys.stderr, flush=True)
                    code = 2
                node.finished = True
            elif not STOP.is_set():
                node.trigger_activate()
        loop = spin_loop(node, executor, node.executor_kind)
        while rclpy.ok() and not node.finished and not node.run_complete() and not STOP.is_set():
            loop.spin_once(timeout_sec=0.1)
        if STOP.is_set() and node.before_run is not None and not (node.finished or node.run_complete()):
            node.stopped_early()
        code = code or node.exit_code
        # Realtime (best-effort: nothing to acknowledge) spins LINGER on, so that the last samples leave;
        # lockstep's reliable writers are waited on instead, until every reader acknowledged (close()).
        end = time.monotonic() + (LINGER if getattr(node, "mode", "") == "realtime" else 0.0)
        while rclpy.ok() and time.monotonic() < end and not STOP.is_set():
            executor.spin_once(timeout_sec=0.05)
    except ExternalShutdownException:
        pass
    except GaasError as exc:
        print(f"error: {exc}", file=sys.stderr, flush=True)
        code = 2
    finally:
        if loop is not None and loop is not executor:
            loop.close()
        if node is not None:
            node.close(code)
        with bounded_shutdown(node.get_name() if node is not None else "gaas node", code):
            if node is not None:
                node.destroy_node()
            executor.shutdown()
            rclpy.try_shutdown()
    return code
