"""Across hosts: planner, interface and plant in three network namespaces this test creates (veth pairs
on a bridge in a fourth, 10.231.0.0/24, no route anywhere else), realtime mode, with packet loss
(nftables `numgen random` drops) and a bandwidth-limited link (tbf: a token bucket, so queueing delay
and tail drops once the link is saturated; these kernels have no netem, so no fixed delay or jitter).

DDS inside the namespaces: UDPv4 only (shared memory would bypass the links), discovery range SUBNET
with the three addresses as static peers; nothing else may leave them because nothing else is routed.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time

import pytest

from gaas_ros.core.scenario import load_scenario

from paths import CONFIG, ROOT

HOSTS = {"plant_simulator": "10.231.0.1", "interface": "10.231.0.2", "abstract_planner": "10.231.0.3"}
MODULES = {"plant_simulator": "gaas_ros.ros.plant_node", "interface": "gaas_ros.ros.interface_node",
           "abstract_planner": "gaas_ros.ros.planner_node"}
HUB = "gaas_hub"
STEP, DURATION = 0.02, 4.0

pytestmark = pytest.mark.skipif(
    os.geteuid() != 0 or not shutil.which("ip") or not shutil.which("nft") or not shutil.which("tc"),
    reason="needs root, iproute2 (ip, tc) and nftables (nft): .ci/run installs them")


def sh(*args: str) -> None:
    subprocess.run(args, check=True, capture_output=True, text=True)


def ns(name: str) -> str:
    return f"gaas_{name.split('_')[0]}"


def _remove_namespaces() -> None:
    for name in [ns(node) for node in HOSTS] + [HUB]:
        subprocess.run(["ip", "netns", "del", name], capture_output=True)


@pytest.fixture(scope="module")
def hosts():
    _remove_namespaces()                      # left over from an interrupted run of this test
    sh("ip", "netns", "add", HUB)
    try:
        sh("ip", "-n", HUB, "link", "add", "br0", "type", "bridge")
        sh("ip", "-n", HUB, "link", "set", "br0", "up")
        for i, (node, addr) in enumerate(HOSTS.items()):
            n = ns(node)
            sh("ip", "netns", "add", n)
            sh("ip", "link", "add", f"gaasv{i}", "type", "veth", "peer", "name", f"gaash{i}")
            sh("ip", "link", "set", f"gaasv{i}", "netns", n)
            sh("ip", "link", "set", f"gaash{i}", "netns", HUB)
            sh("ip", "-n", HUB, "link", "set", f"gaash{i}", "master", "br0", "up")
            sh("ip", "-n", n, "addr", "add", f"{addr}/24", "dev", f"gaasv{i}")
            sh("ip", "-n", n, "link", "set", f"gaasv{i}", "up")
            sh("ip", "-n", n, "link", "set", "lo", "up")
            sh("ip", "-n", n, "route", "add", "224.0.0.0/4", "dev", f"gaasv{i}")   # discovery multicast
        yield
    finally:
        _remove_namespaces()


def impair(loss_percent: int = 0, rate: str | None = None) -> None:
    """Loss on every node's outgoing packets (nftables), and optionally a token-bucket rate limit (tbf)."""
    for i, node in enumerate(HOSTS):
        n = ns(node)
        subprocess.run(["ip", "netns", "exec", n, "nft", "delete", "table", "inet", "gaas"], capture_output=True)
        subprocess.run(["ip", "netns", "exec", n, "tc", "qdisc", "del", "dev", f"gaasv{i}", "root"],
                       capture_output=True)
        if loss_percent:
            rules = ("table inet gaas {\n chain out {\n  type filter hook output priority 0; policy accept;\n"
                     f"  oifname gaasv{i} ip daddr 10.231.0.0/24 numgen random mod 100 < {loss_percent} drop\n"
                     " }\n}\n")          # the link only: a probe beside a node (report_probe.py) is not cut off
            subprocess.run(["ip", "netns", "exec", n, "nft", "-f", "-"], input=rules, check=True, text=True,
                           capture_output=True)
        if rate:
            sh("ip", "netns", "exec", n, "tc", "qdisc", "add", "dev", f"gaasv{i}", "root", "tbf", "rate", rate,
               "burst", "4kb", "latency", "200ms")


def run_across_hosts(tmp_path, domain: int) -> dict[str, object]:
    """The three nodes, one per namespace, realtime; returns the interface's summary and the plant's output."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED="1",
               ROS_AUTOMATIC_DISCOVERY_RANGE="SUBNET",                    # inside the test namespaces only
               ROS_STATIC_PEERS=";".join(HOSTS.values()), FASTDDS_BUILTIN_TRANSPORTS="UDPv4")
    params = {"scenario": str(CONFIG / "case_study_2.yaml"), "mode": "realtime", "step": STEP,
              "duration": DURATION, "stale_timeout": 0.2}
    procs, logs = {}, {}
    probe = subprocess.Popen(["ip", "netns", "exec", ns("interface"), sys.executable,
                              str(ROOT / "tests" / "ros" / "report_probe.py"), "interface", "300"],
                             stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=env)
    try:
        for node in ("interface", "abstract_planner", "plant_simulator"):
            extra = {"stale_timeout": 0.2} if node == "interface" else {}
            if node == "plant_simulator":
                extra = {"expected_subscribers": 2, "ready_timeout": 20.0, "stale_timeout": 0.2}
            p = {k: v for k, v in params.items() if k != "stale_timeout"} | extra
            args = [a for k, v in p.items() for a in ("-p", f"{k}:={v}")]
            logs[node] = open(tmp_path / f"{node}.log", "w+")
            if node == "plant_simulator":          # once the interface heard the planner (a bad link may never)
                end = time.monotonic() + 90
                while ("abstract inputs matched" not in (tmp_path / "interface.log").read_text()
                       and time.monotonic() < end):
                    time.sleep(0.1)
            procs[node] = subprocess.Popen(["ip", "netns", "exec", ns(node), sys.executable, "-m", MODULES[node],
                                            "--ros-args", *args], stdout=logs[node], stderr=subprocess.STDOUT,
                                           env=env)
        procs["plant_simulator"].wait(timeout=120)
        time.sleep(0.5)
    finally:
        for node, p in procs.items():
            if p.poll() is None:
                p.send_signal(2)
        for p in procs.values():
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                p.kill()
        try:
            report, _ = probe.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            probe.kill()
            report = probe.communicate()[0]
    out = {}
    for node, f in logs.items():
        f.seek(0)
        out[node] = f.read()
        f.close()
    assert report.strip(), out                          # the interface's run report reached the probe
    return {"summary": json.loads(report)["relation"], "plant": out["plant_simulator"], "interface": out["interface"]}


CASES = [("clean link", 0, None), ("5 % loss", 5, None), ("20 % loss", 20, None),
         ("60 % loss", 60, None), ("64 kbit/s tbf", 0, "64kbit")]


@pytest.mark.parametrize("label,loss,rate", CASES)
def test_guarantee_across_hosts(hosts, tmp_path, label, loss, rate):
    from rosproc import unique_domain

    eps = load_scenario(CONFIG / "case_study_2.yaml").problem.epsilon
    impair(loss, rate)
    try:
        res = run_across_hosts(tmp_path, unique_domain())
    finally:
        impair()
    s, plant = res["summary"], res["plant"]
    total = int(round(DURATION / STEP))
    line = next((ln for ln in plant.splitlines() if "latency p50" in ln), "no latency line")
    plant_stale = plant.count("plant/input is stale")
    print(f"| {label} | {s['steps']} of {total + 1} | {s['max_output_error']:.4g} (ε = {eps:g}) | "
          f"{s['stale']} | {plant_stale} | {line.split(': ', 1)[-1]} |")
    if "run complete" not in plant:          # the link was too bad for discovery: said so, nothing started
        assert "timed out" in plant and "waiting for the peers" in plant, plant
        return
    holds = s["max_output_error"] <= eps and s["max_V"] <= eps
    served = s["steps"] >= 0.5 * total
    if label == "clean link":
        assert holds and s["steps"] >= 0.95 * total and s["stale"] == 0 and plant_stale == 0, s
    # Either the loop was served and kept ε, or the interface or the plant reported staleness: never silent.
    assert (holds and served) or s["stale"] > 0 or plant_stale > 0, (s, plant)
