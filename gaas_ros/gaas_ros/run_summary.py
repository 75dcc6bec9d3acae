"""`gaas launch`'s summary: a pure function of the processes' run reports (ros/run_report.py), their exit codes
and the run's settings. The table, the `--json` object, the loss check and `--fail-on-violation`'s verdict."""

from __future__ import annotations

from dataclasses import dataclass

from .core.monitor import mismatch_count, violations
from .core.plants import PlantSpec
from .ros.run_report import RunReport, latency_text
from .run_description import PUBLISHES


@dataclass(frozen=True)
class RunResult:
    method: str
    mode: str
    code: int                                   # the launcher's exit status
    wall: float                                 # wall time of the loop [s]
    duration: float | None                      # simulated [s]
    reports: dict[str, RunReport]               # process → its run report (a process that died has none)
    exit_codes: dict[str, int | None]           # process → its exit code
    plant: str | None = None                    # plant_text of the scenario's plant
    certificate_id: str | None = None
    record: str | None = None
    namespace: str | None = None

    @property
    def relation(self) -> dict[str, object] | None:
        r = self.reports.get("interface")
        return r.relation if r is not None else None

    @property
    def governor(self) -> dict[str, object] | None:
        r = self.reports.get("abstract_planner")
        return r.governor if r is not None else None

    @property
    def latency(self) -> dict[str, object] | None:
        r = self.reports.get("plant_simulator")
        return r.latency if r is not None else None


def resolved(topic: str, namespace: str | None) -> str:
    """A run's topic name as the graph has it (relative names under the pushed namespace)."""
    if topic.startswith("/") or not namespace:
        return topic if topic.startswith("/") else "/" + topic
    return f"/{namespace.strip('/')}/{topic}"


def loss_report(result: RunResult) -> str:
    """Recorded against published, per topic, for every topic whose publishers all exited cleanly."""
    rec = result.reports.get("recorder")
    if rec is None:
        return "no recorder count (the recorder did not finish)"
    recorded = rec.counts
    published: dict[str, int] = {}
    unknown: set[str] = set()
    unclean: list[str] = []
    for name, code in result.exit_codes.items():
        if name == "recorder":
            continue
        report = result.reports.get(name)
        if report is None or code != 0:
            # died, or crashed after its report (e.g. in the DDS teardown): what it sent last may not
            # have left the process, so its topics cannot be checked
            unknown |= {resolved(t, result.namespace) for t in PUBLISHES.get(name, ())}
            unclean.append(name)
            continue
        for topic, n in report.counts.items():
            published[topic] = published.get(topic, 0) + n
    late = sorted(f"{t} ({n})" for n, r in result.reports.items() for t in r.unacknowledged)
    checked = {t: n for t, n in published.items() if t not in unknown and t in recorded}
    lost = {t: n - recorded[t] for t, n in checked.items() if recorded[t] < n}
    extra = {t: recorded[t] - n for t, n in checked.items() if recorded[t] > n}
    out = f"{sum(recorded[t] for t in checked)} / {sum(checked.values())} on {len(checked)} topics"
    out += " (none lost)" if not lost else " (LOST " + ", ".join(f"{n} on {t}" for t, n in lost.items()) + ")"
    if extra:      # a foreign publisher (refused by the nodes, ros/provenance.py) was recorded too
        out += ("; recorded more than the run's nodes published: " + ", ".join(
            f"{n} on {t}" for t, n in extra.items()) + " (another publisher; counts cannot tell them apart)")
    if unknown:
        out += f"; not checked: {', '.join(sorted(unknown))} ({', '.join(unclean)} did not exit cleanly)"
    return out + (f"; a reader had not acknowledged at exit: {', '.join(late)}" if late else "")


def verdict(result: RunResult) -> str:
    """What the interface's summary reports against the guarantee (empty: nothing), judged as `gaas simulate`
    judges it (core/monitor.violations; ‖u‖ ≤ b holds: the interface clips u at b); no summary is one too."""
    s = result.relation
    if not s:
        return "the interface reported no summary"
    return "; ".join(violations(s["epsilon"], s["max_V"], s["max_output_error"], s["jumps_failed"],
                                s["rbar_violations"], void_from=s.get("mismatch_first_t")))


def data(result: RunResult) -> dict[str, object]:
    """The summary as one JSON object (`gaas launch --json`)."""
    wall, duration, reports = result.wall, result.duration, result.reports
    return {"method": result.method, "mode": result.mode, "exit_status": result.code, "plant": result.plant,
            "certificate_id": result.certificate_id, "interface": result.relation, "governor": result.governor,
            "latency": result.latency,
            "memory_mb": {n: {"ready": r.rss_ready_mb, "end": r.rss_end_mb} for n, r in reports.items()},
            "published": {n: r.counts for n, r in reports.items()},
            "exit_codes": dict(result.exit_codes),
            "wall_time_s": wall, "duration_s": duration,
            "real_time_factor": duration / wall if duration and wall > 0 else None,
            "recording": result.record, "recorded_published": loss_report(result) if result.record else None}


def _relation_rows(s: dict[str, object]) -> list[tuple[str, object]]:
    rows = [("max ‖y − ŷ‖", f"{s['max_output_error']:.6g} against ε = {s['epsilon']:g} "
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
    return rows


def _governor_row(g: dict[str, object] | None) -> str:
    if g is None:
        return "off"
    return (f"{g['governor']} ({g['governor_margin']} margin, f = {g['jump_fraction']:.3g}): "
            f"{g['jumps_limited']} jumps limited, " + (f"{g['rates_limited']} ramps limited, " if g.get("rates_limited")
                                                       else "")
            + f"{g['releases']} releases, ‖d‖ withheld at the end {g['withheld_at_end']:.6g}")


def text(result: RunResult) -> str:
    """The summary table `gaas launch` prints."""
    s = result.relation or {}
    rows: list[tuple[str, object]] = [("method", s.get("method", result.method)), ("mode", result.mode)]
    if result.plant is not None:
        rows += [("plant", result.plant)]
    rows += [("exit status", result.code)]
    if s:
        rows += _relation_rows(s)
    rows += [("governor", _governor_row(result.governor))]
    memory = [f"{n} {r.rss_ready_mb:.0f} → {r.rss_end_mb:.0f}" for n, r in result.reports.items()
              if r.rss_ready_mb is not None]
    if memory:
        rows += [("memory (RSS MiB, ready → end)", ", ".join(memory))]
    if result.latency is not None:
        rows += [("loop latency (realtime)", latency_text(result.latency).removeprefix("latency "))]
    rows += [("wall time of the loop", f"{result.wall:.3f} s")]
    if result.duration and result.wall > 0:
        rows += [("real-time factor", f"{result.duration / result.wall:.3g}")]
    if result.record:
        rows += [("recording", result.record), ("recorded / published", loss_report(result))]
    width = max(len(k) for k, _ in rows)
    return "\n".join(["gaas launch summary:"] + [f"  {k.ljust(width)}  {v}" for k, v in rows])


def plant_text(spec: PlantSpec) -> str:
    """The summary's plant row: the scenario's own model, or the MuJoCo model with its joints and actuators."""
    if spec.type == "lti":
        return "lti (the scenario's A, B)"
    push = (f"; pushed: {spec.push.body} from t = {spec.push.after:g} s" if spec.push is not None else "")
    return f"mujoco ({spec.model.name}: x from {', '.join(spec.state)}, u to {', '.join(spec.input)}{push})"
