"""`gaas launch`: the planner, interface, plant and recorder as separate processes (like ros2 launch).

The run is described once (run_description.py, shared with launch/gaas.launch.py). The certificate is
resolved and verified once (core/certified.py) before any node starts; the four processes start at
once. Readiness, the run's start and end and its results are seen through ROS (run_observer.py: the
nodes' lifecycle states, the recorder's subscriptions in the graph, the plant's run phase on /diagnostics,
every process's run report, ros/run_report.py), never through their output, which is only echoed with a
prefix. The planner and the interface end by themselves when the run completes; on SIGINT/SIGTERM, or
when a process dies, the others get SIGINT, then SIGTERM, then SIGKILL.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import time
from pathlib import Path
from typing import Mapping

from . import run_plan, run_summary
from .core.errors import InputError
from .process_group import Proc, ProcessGroup
from .ros.names import CLOCK
from .ros.options import OPTIONS, checked
from .ros.run_report import COMPLETE, RunReport, delivered_counts
from .ros.timeouts import DRAIN, EXIT_GRACE, READY_TIMEOUT
from .run_description import LOOP, RECORDED, RECORDER_LAST, namespace
from .run_summary import plant_text

RECORDED_TOPICS = [spec.partition(":")[0] for spec in RECORDED]
RECORDER_WANTS = {mode: [t for t in RECORDED_TOPICS if t != RECORDER_LAST and (t != CLOCK or mode == "lockstep")]
                  for mode in ("lockstep", "realtime")}    # the recorder is ready once subscribed to these


class Launch:
    def __init__(self, scenario: str, options: Mapping[str, object] | None = None, *,
                 ready_timeout: float = READY_TIMEOUT, quiet: bool = False, fail_on_violation: bool = False,
                 json_output: bool = False) -> None:
        """`options`: run options of ros/options.py by name (text or typed; None, missing: the
        default); a bad value is an InputError naming its `gaas launch` flag."""
        try:
            given = checked(dict(options or {}))
        except ValueError as exc:
            raise InputError(str(exc)) from None
        v = {o.name: given.get(o.name) for o in OPTIONS if not o.positional}
        v.update({o.name: o.check(o.default) for o in OPTIONS if o.default and v.get(o.name) is None})
        self.values = v                       # every run option but the scenario (None: the scenario's, or off)
        self.scenario_path, self.mode, self.duration, self.step = scenario, v["mode"], v["duration"], v["step"]
        self.record, self.namespace, self.method = v["record"], v["namespace"], v["method"]
        self.ready_timeout, self.quiet, self.executor, self.lookahead = ready_timeout, quiet, v["executor"], v["lookahead"]
        self.json_output = json_output
        self.fail_on_violation = fail_on_violation
        self.group: ProcessGroup | None = None
        self.stopping = False
        self.observer = None
        self.loaded = None                              # the certified scenario (certified_scenario)
        self.plan: run_plan.RunPlan | None = None

    def options(self, scenario: str | None = None) -> dict[str, object]:
        """This run as the run options of run_description.py (what gaas.launch.py takes)."""
        return {"scenario": scenario or self.scenario_path, **self.values}

    def commands(self, scenario: str, step: float | None = None) -> dict[str, list[str]]:
        return run_plan.commands(self.values, scenario, step, self.ready_timeout)

    def report(self, name: str) -> RunReport | None:
        return self.observer.reports.get(name) if self.observer is not None else None

    def wait_ready(self) -> None:
        """Every loop node active (its lifecycle state), the recorder subscribed to its topics (the graph); or
        the plant already stepping (it starts only once its peers are active and matched)."""
        end = time.monotonic() + self.ready_timeout
        waiting: dict[str, str | None] = {p.name: None for p in self.procs}     # name → its last state seen
        while waiting and self.observer.started is None and self.observer.ended is None:
            for p in [p for p in self.procs if p.name in waiting]:
                if p.popen.poll() is not None and not (p.code() == 0 and p.name in LOOP):   # (0: a short run, over)
                    raise RuntimeError(f"{p.name} exited with code {p.popen.returncode} before it was ready"
                                       + (f" (state: {waiting[p.name]})" if waiting[p.name] else ""))
                state = "active" if p.code() == 0 else self.observer.readiness(p.name, RECORDER_WANTS[self.mode])
                waiting[p.name] = state or waiting[p.name]
                if state == "active":
                    del waiting[p.name]
            if self.stopping:                  # Ctrl-C during start-up: supervise() ends the run (130)
                return
            if time.monotonic() > end:
                raise RuntimeError("not ready within {:g} s: {}".format(self.ready_timeout, ", ".join(
                    f"{n} ({s or 'no lifecycle service yet'})" for n, s in waiting.items())))
            time.sleep(0.05)

    # --- the run -----------------------------------------------------------------------------
    def certified_scenario(self, directory: str | None = None) -> str:  # noqa: ARG002  (kept for callers)
        """Certify the scenario and check the options against it (run_plan.plan); the path the nodes get."""
        self.plan = run_plan.plan(self.scenario_path, self.values,
                                  lambda text: print(f"gaas launch: {text}", file=sys.stderr, flush=True))
        self.loaded = self.plan.scenario
        return self.plan.path

    @property
    def procs(self) -> list[Proc]:
        return self.group.procs if self.group is not None else []

    def _on_signal(self, signum, frame) -> None:  # noqa: ARG002
        if self.group is not None:
            self.group.hurry = self.stopping      # a second signal: do not wait for slow readers
        self.stopping = True

    def run(self) -> int:
        previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
        for s in previous:
            signal.signal(s, self._on_signal)
        json_fd = _stdout_to_stderr() if self.json_output else None   # stdout carries the JSON summary only
        started = time.monotonic()
        duration: float | None = None
        try:
            scenario, step, duration = self.prepare()
            code, wall = self.run_processes(scenario, step)
        except RuntimeError as exc:
            print(f"gaas launch: {exc}", file=sys.stderr, flush=True)
            code, wall = 1, time.monotonic() - started
        finally:
            if self.group is not None:
                self.group.stop_all(deliver=not self.group.hurry and all(p.code() in (None, 0) for p in self.procs))
            if self.observer is not None:
                self.observer.close()
            for s, h in previous.items():
                signal.signal(s, h)
            if json_fd is not None:
                _restore_stdout(json_fd)
        return self.finish(code, wall, duration)

    def prepare(self) -> tuple[str, float, float]:
        """Before any process starts: the certified scenario's path, the step and the duration; refuses what
        cannot run (raises)."""
        scenario = self.certified_scenario()
        step = float(self.step or self.loaded.simulation.step)
        duration = float(self.duration or self.loaded.simulation.duration)
        self.warn_step(step)
        self.plan.check_step(step)
        if self.record:
            Path(self.record).parent.mkdir(parents=True, exist_ok=True)
        return scenario, step, duration

    def run_processes(self, scenario: str, step: float) -> tuple[int, float]:
        """Start the processes, see them ready, supervise the run; (code, wall time of the loop)."""
        commands = self.commands(scenario, step)
        # our reader of the run reports before any process starts: a node that fails at once still reports
        from .run_observer import RunObserver

        self.observer = RunObserver(self.mode, namespace({"namespace": self.namespace}), LOOP, tuple(commands))
        self.group = ProcessGroup(self.observer.reports, self.quiet, self.json_output)
        for name in ("recorder", *LOOP):              # all at once: the readiness is the nodes' own
            if name in commands:
                self.group.start(name, commands[name])
        self.wait_ready()
        if not self.stopping:
            self.group.say("[launch] every process ready; the run is under way")
        ready = time.monotonic()
        code = self.supervise(self.group.get("plant_simulator"))
        wall = time.monotonic() - (self.observer.started or ready)   # until the plant's own figure is read
        if code == 0:
            self.wait_loop_exit()
            if self.record and delivered_counts(self.observer.reports, LOOP) is None:
                time.sleep(DRAIN)          # the recorder cannot know what it must have: let it listen
        return code, wall

    def finish(self, code: int, wall: float, duration: float | None) -> int:
        """Name what failed, print the summary; the exit status."""
        for p in self.procs:
            if p.code() != p.popen.returncode:
                print(f"gaas launch: warning: {p.name} hung after its run was done, in its DDS teardown (FastDDS "
                      "busy-spins destroying the participant, eProsima/Fast-DDS#6513) or its interpreter's exit, "
                      f"and its watchdog ended it; exit code {p.code()} as it reported", file=sys.stderr, flush=True)
        failed = [p for p in self.procs if p.code() != 0]
        for p in failed:
            print(f"gaas launch: {p.name} exited with code {p.code()}", file=sys.stderr, flush=True)
        if failed and code == 0:
            code = 1
        if self.stopping and code == 0:
            code = 130
        plant = self.report("plant_simulator")
        wall = (plant.loop_s if plant is not None else None) or wall   # its first step to its last: not moved by load
        result = self.result(wall, duration, code)
        if self.json_output:
            print(json.dumps(run_summary.data(result), ensure_ascii=False), flush=True)
        else:
            print(run_summary.text(result), flush=True)
        if self.fail_on_violation and code == 0 and (why := run_summary.verdict(result)):
            print(f"gaas launch: --fail-on-violation: {why}; exit status 1", file=sys.stderr, flush=True)
            code = 1
        return code

    def wait_loop_exit(self) -> None:
        """The planner and the interface end by themselves once the run completed (their own step count). A
        node is done here once it exited or sent its run report: it has published its last message and its
        readers acknowledged it (ros/loop_publisher.py); its DDS teardown goes on while the recorder stops."""
        end = time.monotonic() + EXIT_GRACE
        loop = [p for p in self.procs if p.name in LOOP]
        while (time.monotonic() < end and not self.stopping
               and any(p.popen.poll() is None and p.report is None for p in loop)):
            time.sleep(0.02)

    def warn_step(self, step: float) -> None:
        """Warn (stderr, not refuse) when the step is larger than the sampled-data certificate admits."""
        if text := self.plan.step_warning(step):
            print(f"gaas launch: warning: {text}", file=sys.stderr, flush=True)

    def supervise(self, plant: Proc) -> int:
        """Until the plant announces the end of the run on /diagnostics (or exits): 0 when it completed. A
        process that fails before (a loop node that exits 0 has merely finished its part) is named, and the
        run stops (exit 1)."""
        while True:
            if self.stopping:
                return 130
            if self.observer.ended is not None:
                return 0 if self.observer.ended == COMPLETE else 1
            for p in self.procs:
                code = p.code()
                if code is None or (code == 0 and p.name in LOOP and p is not plant):
                    continue
                if p is plant and code == 0:
                    return 0                  # its last status was lost (realtime: best-effort)
                how = f"was killed by {signal.Signals(-code).name}" if code < 0 else f"exited with code {code}"
                print(f"gaas launch: {p.name} (pid {p.popen.pid}) {how} during the run; stopping the others",
                      file=sys.stderr, flush=True)
                return 1
            time.sleep(0.02)

    def result(self, wall: float, duration: float | None, code: int) -> run_summary.RunResult:
        """What the summary is made of: the reports and exit codes, in the order the processes started."""
        return run_summary.RunResult(
            self.method, self.mode, code, wall, duration, {p.name: p.report for p in self.procs if p.report},
            {p.name: p.code() for p in self.procs}, None if self.loaded is None else plant_text(self.loaded.plant),
            self.plan.certificate_id if self.plan is not None else None, self.record, self.namespace)


def _stdout_to_stderr() -> int:
    """Point file descriptor 1 at stderr (FastDDS logs to stdout from C++); the real stdout's duplicate."""
    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(2, 1)
    return saved


def _restore_stdout(saved: int) -> None:
    sys.stdout.flush()
    os.dup2(saved, 1)
    os.close(saved)
