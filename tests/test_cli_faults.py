"""Bad scenarios and certificates through the real `gaas` command: the documented exit status, one
stderr line that names the field (or the failed check) and the reason, no traceback, and for
`gaas launch` no node started.

Exit status (cli.py): 0 verdict holds, 1 verdict fails, 2 bad input, 3 synthesis infeasible.
"""

from __future__ import annotations

import copy
import os
import subprocess
import sys
from typing import Callable

import pytest
import yaml

from paths import CONFIG, ROOT

CS1 = (CONFIG / "case_study_1.yaml").read_text()
SYN = (CONFIG / "case_study_1_synthesis.yaml").read_text()


def gaas(*args: str) -> subprocess.CompletedProcess:
    """`python -m gaas_ros.cli ARGS` with this tree's package first on the path."""
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               PYTHONPATH=os.pathsep.join([str(ROOT / "gaas_ros"), *filter(None, [os.environ.get("PYTHONPATH")])]))
    return subprocess.run([sys.executable, "-m", "gaas_ros.cli", *args], capture_output=True, text=True, cwd=ROOT,
                          env=env, timeout=120)


def text(old: str, new: str, base: str = CS1) -> Callable[[], str]:
    """The file's text with one exact edit (for faults yaml.safe_dump cannot write)."""
    assert base.count(old) == 1, old
    return lambda: base.replace(old, new)


def data(edit: Callable[[dict], object], base: str = CS1) -> Callable[[], str]:
    """The file's data with one edit, written back as YAML."""
    def make() -> str:
        d = copy.deepcopy(yaml.safe_load(base))
        edit(d)
        return yaml.safe_dump(d, sort_keys=False, allow_unicode=True)
    return make


def _unstable_with_tiny_b(d: dict) -> None:
    d["concrete"]["A"] = [[0, 1], [0, 3]]
    d.update(input_bound=0.001, abstract_bounds={"xhat_max": 10.0, "uhat_max": 1.0})


def _unreachable_unstable_mode(d: dict) -> None:
    # (ε = 1e-9 used to stand here, but it has a certificate, ‖dû/dt‖ ≤ 5e-8: the LQR seed finds it)
    d["concrete"].update(A=[[1, 0], [0, -1]], B=[[0], [1]], C=[[0, 1]])
    d.update(input_bound=100.0, abstract_bounds={"xhat_max": 1.0, "uhat_max": 1.0})
    d["synthesis"].update(a1_grid=3, a1_refine=0)


M_NONSYM = [[3.9544, 1.0], [1.1805, 4.2262]]

# (id, command, scenario, exit status, stderr label, what the one stderr line must contain)
FAULTS = [
    ("malformed-yaml", "verify", text("B: [[0], [1]]\n  C", "B: [[0], [1]\n  C"), 2, "error",
     ["not valid YAML (line 10, column 3: expected ',' or ']', but got '<scalar>' (while parsing a flow sequence "
      "that starts at line 9, column 6))"]),
    ("python-complex-tag", "verify", text("epsilon: 0.5", "epsilon: !!python/complex 1+2j"), 2, "error",
     ["not valid YAML (line 15, column 10: could not determine a constructor for the tag", "python/complex"]),
    ("unknown-top-level-key", "verify", data(lambda d: d.update(colour="red")), 2, "error",
     ["colour: unknown key (allowed: abstract, "]),
    ("unknown-nested-key", "verify", data(lambda d: d["certificate"].update(N=1)), 2, "error",
     ["certificate.N: unknown key (allowed: K, M, P, Q, R, S, a1)"]),
    ("A-not-square", "verify", data(lambda d: d["concrete"].update(A=[[0, 1, 0], [0, 0, 1]])), 2, "error",
     ["concrete.A: expected a square matrix, got 2x3"]),
    ("B-rows-not-A-rows", "verify", data(lambda d: d["concrete"].update(B=[[0], [1], [2]])), 2, "error",
     ["concrete.B: expected shape 2x?, got 3x1"]),
    ("C-columns-wrong", "verify", data(lambda d: d["concrete"].update(C=[[1, 0, 0]])), 2, "error",
     ["concrete.C: expected shape ?x2, got 1x3"]),
    ("K-wrong-shape", "verify", data(lambda d: d["certificate"].update(K=[[1], [1]])), 2, "error",
     ["certificate.K: expected shape 1x2, got 2x1"]),
    ("empty-B", "verify", data(lambda d: d["abstract"].update(B=[[]])), 2, "error",
     ["abstract.B: expected at least one input (column), got an empty matrix"]),
    ("nan-in-M", "verify", text("M: [[3.9544,", "M: [[.nan,"), 2, "error",
     ["certificate.M[0][0]: expected a finite number, got nan"]),
    ("inf-in-K", "verify", text("K: [[-1.3298,", "K: [[-.inf,"), 2, "error",
     ["certificate.K[0][0]: expected a finite number, got -inf"]),
    ("complex-string-in-A", "verify", data(lambda d: d["concrete"]["A"][0].__setitem__(1, "1+2j")), 2, "error",
     ["concrete.A[0][1]: expected a real number, got the complex value '1+2j'"]),
    ("complex-looking-a1", "verify", text("a1: 0.5", "a1: 1+2j"), 2, "error",
     ["certificate.a1: expected a real number, got the complex value '1+2j'"]),
    ("integer-beyond-float", "verify", text("epsilon: 0.5", "epsilon: 1" + "0" * 400), 2, "error",
     ["epsilon: expected a finite number, got an integer beyond the float range"]),
    ("exponent-read-as-text", "verify", text("epsilon: 0.5", "epsilon: 5e-1"), 2, "error",
     ["epsilon: expected a number, got the string '5e-1'", "write 1.0e-3"]),
    ("negative-epsilon", "verify", data(lambda d: d.update(epsilon=-0.5)), 2, "error",
     ["epsilon: expected a positive number, got -0.5"]),
    ("uhat-not-the-controllers", "verify", data(lambda d: d["initial"].update(uhat=[0.5])), 2, "error",
     ["initial.uhat: the controller gives û(t0) = [-0.0401]"]),
    ("M-not-symmetric", "verify", data(lambda d: d["certificate"].update(M=M_NONSYM)), 1, "check failed",
     ["M = Mᵀ (Assumption 4.1): max |M_ij − M_ji| / √(M_ii M_jj) = 0.0442"]),
    ("M-not-positive-definite", "verify", data(lambda d: d["certificate"].update(M=[[1, 0], [0, -1]])), 1,
     "check failed", ["M ≻ 0 (Assumption 4.1): M is not positive definite (λmin(M) = -1)"]),
    ("K-breaks-the-Lyapunov-inequality", "verify", data(lambda d: d["certificate"].update(K=[[1.0, 1.0]])), 1,
     "check failed", ["(A+BK)ᵀM + M(A+BK) ≺ −a1 M (eq. (linear Lyapunov ineq)): λmax of ((A+BK)ᵀM + M(A+BK) + a1 M, M) ="]),
    ("a1-too-large", "verify", data(lambda d: d["certificate"].update(a1=0.6)), 1, "check failed",
     ["(A+BK)ᵀM + M(A+BK) ≺ −a1 M", "holds for every a1 < 0.542"]),
    ("infeasible-tiny-input-bound", "synthesize", data(_unstable_with_tiny_b, SYN), 3, "infeasible",
     ["input_bound: b = 0.001 is used up by ‖Q x̂‖ + ‖R û‖ = 3 alone"]),
    ("infeasible-unreachable-mode", "synthesize", data(_unreachable_unstable_mode, SYN), 3, "infeasible",
     ["no certificate found for a1 in [0.01, 100] (3 log-spaced values", "no LQR-seeded certificate verifies"]),
    ("synthesis-bad-option", "synthesize", data(lambda d: d["synthesis"].update(a1_range=[[1], [2]]), SYN), 2,
     "error", ["synthesis.a1_range[0]: expected a number, got a list"]),
    # gaas launch: it must stop before the first node (no "[launch] started"); --duration keeps a regression short
    ("launch-malformed-yaml", "launch", text("B: [[0], [1]]\n  C", "B: [[0], [1]\n  C"), 2, "error",
     ["not valid YAML (line 10, column 3:"]),
    ("launch-unknown-key", "launch", data(lambda d: d["simulation"].update(dt=1)), 2, "error",
     ["simulation.dt: unknown key"]),
    ("launch-complex", "launch", data(lambda d: d["concrete"]["A"][0].__setitem__(1, "1+2j")), 2, "error",
     ["concrete.A[0][1]: expected a real number"]),
    ("launch-uhat-not-the-controllers", "launch", data(lambda d: d["initial"].update(uhat=[0.5])), 2, "error",
     ["initial.uhat: the controller gives"]),
    ("launch-M-not-symmetric", "launch", data(lambda d: d["certificate"].update(M=M_NONSYM)), 1, "error",
     ["the certificate fails M = Mᵀ (Assumption 4.1)", "no node started"]),
    ("launch-infeasible", "launch", data(_unstable_with_tiny_b, SYN), 3, "infeasible",
     ["input_bound: b = 0.001 is used up"]),
]


@pytest.mark.parametrize("command, make, code, label, parts", [f[1:] for f in FAULTS], ids=[f[0] for f in FAULTS])
def test_a_bad_scenario_gives_one_clear_line_and_its_exit_status(tmp_path, command, make, code, label, parts):
    path = tmp_path / "bad.yaml"
    path.write_text(make())
    extra = ["--duration", "0.5"] if command == "launch" else []
    r = gaas(command, str(path), *extra)
    assert r.returncode == code, r.stdout + r.stderr
    assert "Traceback" not in r.stderr and "Traceback" not in r.stdout
    # a synthesis: scenario may be preceded by the launcher's progress note, which is not an error line
    lines = [ln for ln in r.stderr.strip().splitlines() if "synthesizing the certificate of" not in ln]
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith(f"gaas {command}: {label}: "), lines[0]
    for part in parts:
        assert part in lines[0], lines[0]
    if command == "launch":
        assert "[launch] started" not in r.stdout, r.stdout
    if code == 2:                   # an input error names the file, then the key path
        assert lines[0].startswith(f"gaas {command}: error: {path}: "), lines[0]
