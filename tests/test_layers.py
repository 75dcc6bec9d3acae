"""The package's import graph: no cycle, and imports run only downwards through the layers

    core  <  output  <  ros  <  bag  <  launcher  <  cli

* core: gaas_ros/core/ (numpy, scipy, cvxpy; never rclpy);
* output: report.py (text tables) and plotting.py (matplotlib figures). They render core's results,
  import nothing but core, and bag/tools.py draws `gaas bag plot` with plotting.py, so they sit
  below bag; they import no rclpy, so they sit below ros too;
* ros: gaas_ros/ros/ (nodes, messages, QoS, graph tools);
* bag: gaas_ros/bag/ (recorder, reader, tools, recovery);
* launcher: launcher.py, process_group.py, run_plan.py, run_description.py, run_observer.py, run_summary.py and entry.py (the processes' entry points);
  cli: cli.py. The package's __init__.py files belong to their directory's layer.

Every import counts, at module level and inside functions (a function-level import runs when the
function is called), except under `if TYPE_CHECKING:`. The graph is read with ast, so nothing is imported.
"""

from __future__ import annotations

from collections import defaultdict

import importgraph as g

LAYERS = ("core", "output", "ros", "bag", "launcher", "cli")
_OUTPUT = {"gaas_ros.report", "gaas_ros.plotting"}


def layer(module: str) -> str:
    parts = module.split(".")
    if module in _OUTPUT:
        return "output"
    if len(parts) >= 2 and parts[1] in ("core", "ros", "bag"):
        return parts[1]
    if module in ("gaas_ros.launcher", "gaas_ros.run_description", "gaas_ros.run_observer", "gaas_ros.run_summary",
                  "gaas_ros.process_group", "gaas_ros.run_plan",
                  "gaas_ros.entry"):
        return "launcher"      # the run description is shared by the launcher and the launch file; entry
                               # starts the nodes (ros) and the recorder (bag)
    if module == "gaas_ros.cli":
        return "cli"
    assert module == "gaas_ros", f"{module}: not assigned to a layer (add it to LAYERS in {__file__})"
    return "core"          # the package __init__: a version string, imported by everything


def layer_graph() -> dict[tuple[str, str], list[str]]:
    """(from layer, to layer) → the imports behind that edge, as 'module:line → module'."""
    edges: dict[tuple[str, str], list[str]] = defaultdict(list)
    known = g.modules()
    for imp in g.imports():
        if imp.target in known and imp.target != imp.source:
            edges[(layer(imp.source), layer(imp.target))].append(f"{imp.source}:{imp.line} → {imp.target}")
    return edges


def test_every_module_has_a_layer_and_the_graph_is_not_empty() -> None:
    modules = g.modules()
    assert len(modules) > 30
    assert {layer(m) for m in modules} == set(LAYERS)
    # the reader resolves relative imports: a known edge of each kind is found
    imports = {(i.source, i.target, i.local) for i in g.imports()}
    assert ("gaas_ros.core.lqr", "gaas_ros.core.certificate", False) in imports      # from . import certificate
    assert ("gaas_ros.cli", "gaas_ros.launcher", True) in imports                    # inside a function
    assert ("gaas_ros.bag.reader", "mcap", False) in imports                         # third party


def test_no_module_of_the_package_is_imported_by_a_name_computed_at_run_time() -> None:
    """importlib.import_module with a computed name would hide an edge from this graph; the one such call
    loads ROS message packages (ros/message_types.py), which are third party."""
    assert [(m, name) for m, _, name in g.dynamic_imports()] == [("gaas_ros.ros.message_types", None)]


def test_the_import_graph_has_no_cycle() -> None:
    cycles = g.cycles(g.internal_graph())
    assert not cycles, "import cycles (each a strongly connected set of modules): " + "; ".join(
        " ↔ ".join(c) for c in cycles)


def test_no_import_runs_up_a_layer() -> None:
    rank = {name: i for i, name in enumerate(LAYERS)}
    edges = layer_graph()
    print("\nimports between layers (count):")
    for (a, b), where in sorted(edges.items(), key=lambda e: (rank[e[0][0]], rank[e[0][1]])):
        if a != b:
            print(f"  {a:8s} → {b:8s} {len(where):3d}")
    upward = [w for (a, b), where in edges.items() if rank[a] < rank[b] for w in where]
    assert not upward, "imports from a lower layer to a higher one:\n  " + "\n  ".join(sorted(upward))


def test_core_never_imports_rclpy_or_messages() -> None:
    ros_names = {"rclpy", "rcl_interfaces", "builtin_interfaces", "std_msgs", "sensor_msgs", "diagnostic_msgs",
                 "rosgraph_msgs", "lifecycle_msgs"}
    bad = [f"{i.source}:{i.line} → {i.target}" for i in g.imports()
           if layer(i.source) in ("core", "output") and i.target.split(".")[0] in ros_names]
    assert not bad, bad
