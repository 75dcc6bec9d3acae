"""The processes a live test starts, stopped by PID and checked after it as launch_testing's
post_shutdown_test checks them (the `processes` fixture of tests/ros/conftest.py)."""

from __future__ import annotations

from dataclasses import dataclass

from rosproc import Process


@dataclass
class Started:
    process: Process
    expect: int | None          # the exit code it must have after the test (None: the test's own business)
    stop_timeout: float         # the SIGINT grace of its stop, s


class Processes:
    """`processes(args, expect=0, …)` starts `Process(args, domain, …)` on the test's domain (rosproc.Process's
    keywords: cwd, env, command, …). After the test every survivor is stopped by PID (SIGINT, then SIGTERM,
    then SIGKILL: Process.stop), and each process's exit code must be its `expect`."""

    def __init__(self, domain: int) -> None:
        self.domain = domain
        self.started: list[Started] = []

    def __call__(self, args: list[str], expect: int | None = 0, stop_timeout: float = 10.0, **kwargs) -> Process:
        process = Process(args, self.domain, **kwargs)
        self.started.append(Started(process, expect, stop_timeout))
        return process

    def stop_all(self) -> list[str]:
        """Stop the survivors; what did not end with its expected exit code."""
        wrong = []
        for s in self.started:
            code = s.process.stop(timeout=s.stop_timeout)      # at once for one that has ended
            if s.expect is not None and code != s.expect:
                command = " ".join(map(str, s.process.popen.args))[:160]
                tail = "\n".join(s.process.lines[-20:])
                wrong.append(f"{command} exited with {code}, not {s.expect}; its last lines:\n{tail}")
        return wrong
