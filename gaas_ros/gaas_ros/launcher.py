"""`gaas launch`: the planner, interface, plant and recorder as separate processes (like ros2 launch).

The run is described once (run_description.py, shared with launch/gaas.launch.py). The certificate is
resolved and verified once (core/certified.py) before any node starts; the four processes start at
once. Readiness and the run's start and end are seen through ROS (run_observer.py: the nodes'
lifecycle states, the recorder's subscriptions in the graph, the plant's statuses on /diagnostics),
never through their output. The planner and the interface end by themselves when the run completes;
on SIGINT/SIGTERM, or when a process dies, the others get SIGINT, then SIGTERM, then SIGKILL. Their
output is echoed with a prefix; their exit reports (ros/exit_report.py) give the summary.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from .core.certified import certify
from .core.errors import GaasError, InputError
from .core.plants import PlantSpec
from .core.monitor import mismatch_count, violations
from .ros.exit_report import PREFIX as EXIT_PREFIX, TEARDOWN
from .ros.names import CLOCK
from .ros.stopping import LAUNCHER, blocked
from .ros.dds import use_profile
from .ros.timeouts import DELIVER_GRACE, DRAIN, EXIT_GRACE, READY_TIMEOUT, SETTLE, STOP_GRACE, THREAD_JOIN
from .run_description import LOOP, PUBLISHES, RECORDED, RECORDER_LAST, namespace, parameters, recorder_arguments

RECORDED_TOPICS = [spec.partition(":")[0] for spec in RECORDED]
STOP_ORDER = (("plant_simulator",), ("abstract_planner", "interface"), ("recorder",))


def ros_env(extra: dict[str, str] | None = None) -> dict[str, str]:
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env["PYTHONUNBUFFERED"] = "1"
    env.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
    use_profile(env)                       # the lockstep participant lease (ros/dds.py)
    env.update(extra or {})
    return env


@dataclass
class Proc:
    name: str
    popen: subprocess.Popen
    lines: list[str] = field(default_factory=list)
    exit: dict[str, object] | None = None    # its exit report (ros/exit_report.py): counts, memory
    pump: threading.Thread | None = None      # reads its output until EOF
    teardown: int | None = None               # the exit code its teardown line announced (ros/exit_report.py)

    def take(self, line: str) -> bool:
        """Keep the line if it is its exit report or its teardown line (ros/exit_report.py)."""
        if line.startswith(EXIT_PREFIX):
            self.exit = json.loads(line[len(EXIT_PREFIX):])
        elif line.startswith(TEARDOWN):
            self.teardown = int(line[len(TEARDOWN):])
        else:
            return False
        return True

    def code(self) -> int | None:
        """Its exit code, None while it runs. SIGALRM after its teardown line is its watchdog: the DDS
        teardown or the interpreter's exit hung after everything was done (ros/exit_report.py), so the code
        is the announced one."""
        rc = self.popen.poll()
        return self.teardown if rc == -signal.SIGALRM and self.teardown is not None else rc


class Launch:
    def __init__(self, scenario: str, mode: str = "lockstep", duration: float | None = None,
                 step: float | None = None, record: str | None = None, namespace: str | None = None,
                 method: str = "gaas", ready_timeout: float = READY_TIMEOUT, quiet: bool = False,
                 executor: str = "lean", lookahead: int = 1, stale_policy: str = "hold",
                 stale_timeout: float = 0.5, governor: str | None = None, governor_margin: str | None = None,
                 governor_fraction: str | None = None, fail_on_violation: bool = False,
                 json_output: bool = False, foreign_publishers: str = "refuse",
                 disturbance_scale: float | None = None) -> None:
        self.scenario_path, self.mode, self.duration, self.step = scenario, mode, duration, step
        self.record, self.namespace, self.method = record, namespace, method
        self.ready_timeout, self.quiet, self.executor, self.lookahead = ready_timeout, quiet, executor, lookahead
        self.json_output = json_output
        self.foreign_publishers = foreign_publishers
        self.disturbance_scale = disturbance_scale
        self.stale = {"stale_policy": stale_policy, "stale_timeout": float(stale_timeout)}
        self.governor = {k: v for k, v in (("governor", governor), ("governor_margin", governor_margin),
                                           ("governor_fraction", governor_fraction)) if v}
        self.governor_summary: dict[str, object] | None = None
        self.fail_on_violation = fail_on_violation
        self.procs: list[Proc] = []
        self.summary: dict[str, object] | None = None
        self.stopping = False
        self.hurry = False
        self.run_started: float | None = None
        self.lock = threading.Lock()
        self.observer = None
        self.expected: dict[str, int] | None = None    # per topic, told to the recorder at the stop
        self.loaded = None                              # the certified scenario (certified_scenario)

    def options(self, scenario: str | None = None) -> dict[str, object]:
        """This run as the run options of run_description.py (what gaas.launch.py takes)."""
        return {"scenario": scenario or self.scenario_path, "mode": self.mode, "method": self.method,
                "record": self.record, "duration": self.duration, "step": self.step, **self.governor,
                "namespace": self.namespace, "executor": self.executor, "lookahead": self.lookahead, **self.stale,
                "foreign_publishers": self.foreign_publishers, "disturbance_scale": self.disturbance_scale}

    def commands(self, scenario: str, step: float | None = None) -> dict[str, list[str]]:
        """The arguments of each process (after the executable): the loop nodes' --ros-args, the recorder's."""
        opts = self.options(scenario)
        params = parameters(opts)
        params["plant_simulator"]["ready_timeout"] = float(self.ready_timeout)
        out = {name: self._ros_args(params[name]) for name in LOOP}
        rec = recorder_arguments(opts, scenario, {"method": self.method, "mode": self.mode,
                                                  "step": str(step or self.step or "")})
        if rec:     # --counts-from-stdin: at the stop we tell it what was published (_tell_recorder)
            out["recorder"] = [*rec, "--counts-from-stdin", *self._ros_args({})]
        return out

    # --- processes -------------------------------------------------------------------------
    def _ros_args(self, params: dict[str, object]) -> list[str]:
        args = ["--ros-args"]
        for k, v in params.items():
            args += ["-p", f"{k}:={v}"]
        ns = namespace({"namespace": self.namespace})
        if ns:
            args += ["-r", f"__ns:={ns}"]
        return args

    def start(self, name: str, args: list[str]) -> Proc:
        # python -m gaas_ros.entry NODE: the entry point's signal handlers come before any heavy import,
        # and the node starts with SIGINT/SIGTERM blocked until they are installed (ros/stopping.py)
        with blocked():
            popen = subprocess.Popen([sys.executable, "-m", "gaas_ros.entry", name, *args],
                                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1,
                                     stdin=subprocess.PIPE if name == "recorder" else None,
                                     env=ros_env({LAUNCHER: str(os.getpid())}), start_new_session=True)
        proc = Proc(name, popen)
        self.procs.append(proc)
        self._say(f"[launch] started {name} (pid {popen.pid})")
        proc.pump = threading.Thread(target=self._pump, args=(proc,), daemon=True)
        proc.pump.start()
        return proc

    def _say(self, line: str) -> None:
        """Our and the nodes' output: stdout, or stderr when stdout carries the JSON summary."""
        if not self.quiet:
            with self.lock:
                print(line, file=sys.stderr if self.json_output else sys.stdout, flush=True)

    def _pump(self, proc: Proc) -> None:
        for line in proc.popen.stdout:
            line = line.rstrip("\n")
            proc.lines.append(line)
            if line.startswith("gaas-summary "):
                self.summary = json.loads(line.split(" ", 1)[1])
                continue
            if line.startswith("gaas-governor "):
                self.governor_summary = json.loads(line.split(" ", 1)[1])
                continue
            if proc.take(line):
                continue
            self._say(f"[{proc.name}] {line}")

    def wait_ready(self) -> None:
        """Every loop node active (its lifecycle state), the recorder subscribed to its topics (the graph); or
        the plant already stepping (it starts only once its peers are active and matched)."""
        end = time.monotonic() + self.ready_timeout
        waiting = {p.name: None for p in self.procs}
        while waiting and self.observer.started is None and self.observer.ended is None:
            for p in self.procs:
                if p.name not in waiting:
                    continue
                if p.code() == 0 and p.name in LOOP:      # a short run may be over before it was seen
                    del waiting[p.name]
                    continue
                if p.popen.poll() is not None:
                    raise RuntimeError(f"{p.name} exited with code {p.popen.returncode} before it was ready"
                                       + (f" (state: {waiting[p.name]})" if waiting[p.name] else ""))
                if p.name == "recorder":
                    wanted = [t for t in RECORDED_TOPICS if t != RECORDER_LAST and (t != CLOCK or self.mode == "lockstep")]
                    if self.observer.subscribed("recorder", wanted):
                        del waiting[p.name]
                    continue
                if self.observer.started is not None:     # the plant is stepping: every node was ready
                    break
                state = self.observer.lifecycle_state(p.name)
                waiting[p.name] = state or waiting[p.name]
                if state == "active":
                    del waiting[p.name]
            if self.stopping:                  # Ctrl-C during start-up: supervise() ends the run (130)
                return
            if time.monotonic() > end:
                raise RuntimeError("not ready within {:g} s: {}".format(self.ready_timeout, ", ".join(
                    f"{n} ({s or 'no lifecycle service yet'})" for n, s in waiting.items())))
            time.sleep(0.05)

    def _resolved(self, topic: str) -> str:
        if topic.startswith("/") or not self.namespace:
            return topic if topic.startswith("/") else "/" + topic
        return f"/{self.namespace.strip('/')}/{topic}"

    def stop_all(self) -> None:
        """Signal each process we started (by PID), in stages: the plant first (the loop stops), then the
        planner and the interface once what they sent is delivered, the recorder last, so that it has
        received everything the others published. SIGINT lets the nodes wait for a slow reader (the
        recorder's backlog); once a process died, or on a second Ctrl-C, SIGTERM (a dead reader never
        acknowledges, so they wait only ACK_TIMEOUT). Then SIGTERM, then SIGKILL, if they do not end. The
        recorder first gets on stdin what the nodes published (once they all exited cleanly, acknowledged):
        it finalizes as soon as it has recorded that much (bag/recorder.py)."""
        deliver = not self.hurry and all(p.code() in (None, 0) for p in self.procs)
        for stage in STOP_ORDER:
            # a loop node that printed its exit report publishes nothing more: it is left to its teardown
            group = [p for p in self.procs if p.name in stage and (p.exit is None or p.name == "recorder")]
            if any(p.popen.poll() is None for p in group):
                self._stop(group, deliver)
                if stage is not STOP_ORDER[-1]:
                    time.sleep(SETTLE)
        rest = [p for p in self.procs if p.popen.poll() is None]     # a teardown that does not end
        if rest:
            self._stop(rest, deliver)
        for p in self.procs:
            p.popen.wait()
            if p.pump is not None:
                p.pump.join(timeout=THREAD_JOIN)  # its last lines (counts, summary) are read

    def _stop(self, procs: list[Proc], deliver: bool) -> None:
        alive = [p for p in procs if p.popen.poll() is None]
        for p in alive:
            if p.name == "recorder":
                self._tell_recorder(p)
        first = (signal.SIGINT, DELIVER_GRACE) if deliver else (signal.SIGTERM, STOP_GRACE[0])
        for sig, grace in (first, (signal.SIGTERM, STOP_GRACE[1]), (signal.SIGKILL, 0.0)):
            for p in alive:
                try:
                    p.popen.send_signal(sig)
                except ProcessLookupError:
                    pass
            end = time.monotonic() + grace
            while time.monotonic() < end and any(p.popen.poll() is None for p in alive):
                if sig == signal.SIGINT and self.hurry:        # a second Ctrl-C: stop waiting for readers
                    break
                time.sleep(0.02)
            alive = [p for p in alive if p.popen.poll() is None]
            if not alive:
                break

    def expected_counts(self) -> dict[str, int] | None:
        """What the loop nodes published per topic, once every one of them exited 0 with its exit report and
        every reader acknowledged everything (lockstep: the recorder has it all); else None."""
        loop = [p for p in self.procs if p.name in LOOP]
        if any(p.code() not in (None, 0) or p.exit is None or p.exit.get("unacknowledged") for p in loop):
            return None
        out: dict[str, int] = {}
        for p in loop:
            for topic, n in p.exit["counts"].items():
                out[topic] = out.get(topic, 0) + n
        return out

    def _tell_recorder(self, rec: Proc) -> None:
        """Before its stop signal: what the nodes published (when known), then EOF. The recorder finalizes as
        soon as it has recorded that much, instead of waiting for a quiet period (bag/recorder.py)."""
        if rec.popen.stdin is None or rec.popen.stdin.closed:
            return
        try:
            if self.expected is not None:
                rec.popen.stdin.write(json.dumps({"expect": self.expected}) + "\n")
            rec.popen.stdin.close()
        except OSError:              # it is gone already (kill -9): nothing to tell
            pass

    # --- the run -----------------------------------------------------------------------------
    def certified_scenario(self, directory: str | None = None) -> str:  # noqa: ARG002  (kept for callers)
        """Resolve the certificate once (core/certified.py: cached by scenario content, so the nodes read
        the same one) and verify it; the nodes get a scenario with it in.

        Raises (InputError, InfeasibleError, GaasError for a failed verdict) before any node starts.
        """
        c = certify(self.scenario_path, log=lambda text: print(f"gaas launch: {text}", file=sys.stderr, flush=True))
        v = c.verification
        if not v.passed:
            raise GaasError(f"{self.scenario_path}: the certificate fails {v.failures()} "
                            f"(`gaas verify {self.scenario_path}` shows every check); no node started")
        self.certificate_id = c.id
        self.step_check = (c.relation, v.bounds.initial_value)   # for warn_step
        o = self.governor
        self.governor_options = c.scenario.governor.overridden(o.get("governor"), o.get("governor_margin"),
                                                               o.get("governor_fraction"))
        self.governor_options.check_mode(self.mode)
        signal = c.scenario.disturbance_signal
        if signal is not None and signal.state_dependent and self.method != "gaas":
            raise InputError(f"{self.scenario_path}: disturbance.signal worst_case runs live with --method gaas only "
                             "(the plant takes e and M from the gAAS certificate); `gaas compare` runs it per method")
        self.loaded = c.scenario
        return c.path

    def run(self) -> int:
        previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}

        def on_signal(signum, frame):  # noqa: ARG001
            self.hurry = self.stopping           # a second signal: do not wait for slow readers
            self.stopping = True

        for s in previous:
            signal.signal(s, on_signal)
        code = 1
        started = time.monotonic()
        duration: float | None = None
        try:
            scenario = self.certified_scenario()
            sc = self.loaded
            step = float(self.step or sc.simulation.step)
            duration = float(self.duration or sc.simulation.duration)
            self.warn_step(step)
            if self.governor_options.measures and self.mode == "lockstep":   # refused before any node starts
                from .core.governor import governable_step

                governable_step(self.step_check[0], step)
            if self.record:
                Path(self.record).parent.mkdir(parents=True, exist_ok=True)
            commands = self.commands(scenario, step)
            for name in ("recorder", *LOOP):              # all at once: the readiness is the nodes' own
                if name in commands:
                    self.start(name, commands[name])
            # rclpy and our participant while the processes start (they take a second to be ready, and the
            # plant's statuses on /diagnostics are transient-local in lockstep; realtime falls back on the
            # plant's exit code for the end of the run)
            from .run_observer import RunObserver

            self.observer = RunObserver(self.mode, namespace({"namespace": self.namespace}), LOOP)
            self.wait_ready()
            if not self.stopping:
                self._say("[launch] every process ready; the run is under way")
            plant = next(p for p in self.procs if p.name == "plant_simulator")
            ready = time.monotonic()
            code = self.supervise(plant)
            wall = time.monotonic() - (self.observer.started or ready)   # until the plant's own figure is read
            if code == 0:
                self.wait_loop_exit()
                self.expected = self.expected_counts()
                if self.record and self.expected is None:     # what the recorder has is not known: let it listen
                    time.sleep(DRAIN)
        except RuntimeError as exc:
            print(f"gaas launch: {exc}", file=sys.stderr, flush=True)
            code = 1
            wall = time.monotonic() - started
        finally:
            self.stop_all()
            if self.observer is not None:
                self.observer.close()
            for s, h in previous.items():
                signal.signal(s, h)
        for p in self.procs:
            if p.code() != p.popen.returncode:
                print(f"gaas launch: warning: {p.name} hung after its run was done, in its DDS teardown (FastDDS "
                      "busy-spins destroying the participant, eProsima/Fast-DDS#6513) or its interpreter's exit, "
                      f"and its watchdog ended it; exit code {p.code()} as it announced", file=sys.stderr, flush=True)
        failed = [p for p in self.procs if p.code() != 0]
        for p in failed:
            print(f"gaas launch: {p.name} exited with code {p.code()}", file=sys.stderr, flush=True)
        if failed and code == 0:
            code = 1
        if self.stopping and code == 0:
            code = 130
        plant_exit = next((p.exit for p in self.procs if p.name == "plant_simulator" and p.exit), {})
        wall = plant_exit.get("loop_s") or wall       # the plant's first step to its last: not moved by load
        self.print_summary(wall, duration, code)
        if self.fail_on_violation and code == 0 and (why := self.violations()):
            print(f"gaas launch: --fail-on-violation: {why}; exit status 1", file=sys.stderr, flush=True)
            code = 1
        return code

    def violations(self) -> str:
        """What the interface's summary reports against the guarantee (empty: nothing), judged as `gaas simulate`
        judges it (core/monitor.violations; ‖u‖ ≤ b holds: the interface clips u at b); no summary is one too."""
        s = self.summary
        if not s:
            return "the interface reported no summary"
        return "; ".join(violations(s["epsilon"], s["max_V"], s["max_output_error"], s["jumps_failed"],
                                    s["rbar_violations"], void_from=s.get("mismatch_first_t")))

    def wait_loop_exit(self) -> None:
        """The planner and the interface end by themselves once the run completed (their own step count). A
        node is done here once it exited or printed its exit report: it has published its last message and its
        readers acknowledged it (ros/common.py); its DDS teardown goes on while the recorder stops."""
        end = time.monotonic() + EXIT_GRACE
        loop = [p for p in self.procs if p.name in LOOP]
        while (time.monotonic() < end and not self.stopping
               and any(p.popen.poll() is None and p.exit is None for p in loop)):
            time.sleep(0.02)

    def warn_step(self, step: float) -> None:
        """Warn (stderr, not refuse) when the step is larger than the sampled-data certificate admits for the
        run's jump fraction (core/governor.jump_fraction, which the planner and the interface use too); h* in
        the text is for the smallest fraction the run could take (`auto`: 0, any f certified)."""
        from .core.governor import jump_fraction
        from .core.sampled import step_warning

        relation, v0 = self.step_check
        f, how = jump_fraction(relation, step, self.governor_options, v0)
        text = step_warning(relation, v0, step, f, self.governor_options.fraction_to_certify())
        if text:
            print(f"gaas launch: warning: {text}; the planner and the interface use the jump fraction "
                  f"f = {f:.3g}, {how}", file=sys.stderr, flush=True)

    def supervise(self, plant: Proc) -> int:
        """Until the plant announces the end of the run on /diagnostics (or exits): 0 when it completed. A
        process that fails before (a loop node that exits 0 has merely finished its part) is named, and the
        run stops (exit 1)."""
        while True:
            if self.stopping:
                return 130
            if self.observer.ended is not None:
                return 0 if self.observer.ended == "run complete" else 1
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

    def loss_report(self) -> str:
        """Recorded against published, per topic, for every topic whose publishers all exited cleanly."""
        rec = next((p for p in self.procs if p.name == "recorder"), None)
        if rec is None or rec.exit is None:
            return "no recorder count (the recorder did not finish)"
        recorded: dict[str, int] = rec.exit["counts"]
        published: dict[str, int] = {}
        unknown: set[str] = set()
        unclean: list[str] = []
        for p in self.procs:
            if p is rec:
                continue
            if p.exit is None or p.code() != 0:
                # died, or crashed after its report (e.g. in the DDS teardown): what it sent last may not
                # have left the process, so its topics cannot be checked
                unknown |= {self._resolved(t) for t in PUBLISHES.get(p.name, ())}
                unclean.append(p.name)
                continue
            for topic, n in p.exit["counts"].items():
                published[topic] = published.get(topic, 0) + n
        late = sorted(f"{t} ({p.name})" for p in self.procs if p.exit for t in p.exit.get("unacknowledged", ()))
        checked = {t: n for t, n in published.items() if t not in unknown and t in recorded}
        lost = {t: n - recorded[t] for t, n in checked.items() if recorded[t] < n}
        extra = {t: recorded[t] - n for t, n in checked.items() if recorded[t] > n}
        head = f"{sum(recorded[t] for t in checked)} / {sum(checked.values())} on {len(checked)} topics"
        out = head + (" (none lost)" if not lost else " (LOST " + ", ".join(f"{n} on {t}" for t, n in lost.items())
                      + ")")
        if extra:      # a foreign publisher (refused by the nodes, ros/provenance.py) was recorded too
            out += ("; recorded more than the run's nodes published: " + ", ".join(
                f"{n} on {t}" for t, n in extra.items()) + " (another publisher; counts cannot tell them apart)")
        out += (f"; not checked: {', '.join(sorted(unknown))} ({', '.join(unclean)} did not exit cleanly)"
                if unknown else "")
        return out + (f"; a reader had not acknowledged at exit: {', '.join(late)}" if late else "")

    def summary_data(self, wall: float, duration: float | None, code: int) -> dict[str, object]:
        """The summary as one JSON object (`gaas launch --json`)."""
        return {"method": self.method, "mode": self.mode, "exit_status": code,
                "plant": None if self.loaded is None else plant_text(self.loaded.plant),
                "certificate_id": getattr(self, "certificate_id", None), "interface": self.summary,
                "governor": self.governor_summary,
                "memory_mb": {p.name: {"ready": p.exit.get("rss_start_mb"), "end": p.exit.get("rss_end_mb")}
                              for p in self.procs if p.exit},
                "published": {p.name: p.exit["counts"] for p in self.procs if p.exit},
                "exit_codes": {p.name: p.code() for p in self.procs},
                "wall_time_s": wall, "duration_s": duration,
                "real_time_factor": duration / wall if duration and wall > 0 else None,
                "recording": self.record, "recorded_published": self.loss_report() if self.record else None}

    def print_summary(self, wall: float, duration: float | None, code: int) -> None:
        s = self.summary or {}
        rows = [("method", s.get("method", self.method)), ("mode", self.mode)]
        if self.loaded is not None:
            rows += [("plant", plant_text(self.loaded.plant))]
        rows += [("exit status", code)]
        if s:
            rows += [("max ‖y − ŷ‖", f"{s['max_output_error']:.6g} against ε = {s['epsilon']:g} "
                      f"({'within' if s['max_output_error'] <= s['epsilon'] else 'EXCEEDS'} ε)"),
                     ("min margin ε − V_g", f"{s['min_margin']:.6g}" if s.get("min_margin") is not None else "-"),
                     ("jumps checked / passed / failed", f"{s['jumps']} / {s['jumps'] - s['jumps_failed']} / "
                      f"{s['jumps_failed']} (measured failures: {s['jumps_measured_failed']})"
                      + (f", a-priori at jump fraction f = {s['jump_fraction']:.3g}" if "jump_fraction" in s else "")),
                     ("undeclared jumps", s.get("undeclared_jumps", 0)),
                     ("r̄ > r̄max at steps", s["rbar_violations"]), ("saturated steps", s["saturated"]),
                     ("rejected messages", s["rejected"]), ("steps", s["steps"]),
                     ("diagnostics published", s["statuses"])]
            if "mismatch_steps" in s:      # a declared disturbance: the assumption test (docs/robustness.md, (R5))
                rows += [("declared w̄", f"{s['w_bar']:g}"), ("mismatch beyond w̄ at steps", mismatch_count(s)),
                         ("max realized mismatch", f"{s['max_mismatch']:.6g} (the smallest w̄ consistent)"),
                         ("verdict", s["verdict"])]
        g = self.governor_summary
        rows += [("governor", "off" if g is None else
                  f"{g['governor']} ({g['governor_margin']} margin, f = {g['jump_fraction']:.3g}): "
                  f"{g['jumps_limited']} jumps limited, "
                  + (f"{g['rates_limited']} ramps limited, " if g.get("rates_limited") else "") +
                  f"{g['releases']} releases, ‖d‖ withheld at the end {g['withheld_at_end']:.6g}")]
        memory = [f"{p.name} {p.exit['rss_start_mb']:.0f} → {p.exit['rss_end_mb']:.0f}" for p in self.procs
                  if p.exit and p.exit.get("rss_start_mb") is not None]
        if memory:
            rows += [("memory (RSS MiB, ready → end)", ", ".join(memory))]
        rows += [("wall time of the loop", f"{wall:.3f} s")]
        if duration and wall > 0:
            rows += [("real-time factor", f"{duration / wall:.3g}")]
        if self.record:
            rows += [("recording", self.record), ("recorded / published", self.loss_report())]
        if self.json_output:
            print(json.dumps(self.summary_data(wall, duration, code), ensure_ascii=False), flush=True)
            return
        width = max(len(k) for k, _ in rows)
        print("\n".join(["gaas launch summary:"] + [f"  {k.ljust(width)}  {v}" for k, v in rows]), flush=True)


def plant_text(spec: PlantSpec) -> str:
    """The summary's plant row: the scenario's own model, or the MuJoCo model with its joints and actuators."""
    if spec.type == "lti":
        return "lti (the scenario's A, B)"
    push = (f"; pushed: {spec.push.body} from t = {spec.push.after:g} s" if spec.push is not None else "")
    return f"mujoco ({spec.model.name}: x from {', '.join(spec.state)}, u to {', '.join(spec.input)}{push})"
