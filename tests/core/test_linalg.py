"""core/linalg.py against scipy.linalg (the reference it replaces in a run), and a run's processes without scipy."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import scipy.linalg as sla

from gaas_ros.core.certificate import Metric
from gaas_ros.core.linalg import expm, null_space
from gaas_ros.core.scenario import load_scenario
from paths import ROOT


@pytest.mark.parametrize("scale", [0.0, 1e-8, 1e-2, 0.2, 1.0, 2.5, 8.0, 40.0])
@pytest.mark.parametrize("n", [1, 2, 3, 6])
def test_expm_agrees_with_scipy_on_every_pade_degree_and_with_squaring(n, scale):
    rng = np.random.default_rng(1000 * n + int(scale * 10))
    A = rng.standard_normal((n, n)) * scale
    want = sla.expm(A)
    assert np.linalg.norm(expm(A) - want, 1) <= 1e-12 * np.linalg.norm(want, 1)


def test_expm_of_the_case_study_zoh_matrices_agrees_with_scipy():
    sc = load_scenario(ROOT / "gaas_ros" / "config" / "case_study_1.yaml")
    c = sc.problem.concrete
    n, m = c.B.shape
    E = np.zeros((n + m, n + m))
    E[:n, :n], E[:n, n:] = c.A, c.B
    for h in (1e-3, 0.1, 1.0, 10.0):
        want = sla.expm(E * h)
        assert np.abs(expm(E * h) - want).max() <= 1e-13 * max(1.0, np.abs(want).max())


@pytest.mark.parametrize("k", [0.001, 0.5, 3.0])
@pytest.mark.parametrize("t", [10.0, 300.0, 700.0])
@pytest.mark.parametrize("ramp", [0.0, 1.0])
def test_expm_of_a_rollout_mode_over_a_long_segment_is_exact_to_rounding(k, t, ramp):
    """A rollout's mode matrix (û = G x̂ + w0, w0' = w1) is triangular and non-normal: scaled by ‖A‖ alone,
    needless squarings cost up to 6e-14 relative at t = 700 (the switching times of case study 1 were off by
    4e-14); scaled by ‖A^k‖^{1/k} and with the triangle's diagonals recomputed, it is at rounding level."""
    F = np.array([[-k, 1.0, 0.0], [0.0, 0.0, ramp], [0.0, 0.0, 0.0]]) * t
    want = sla.expm(F)
    assert np.abs(expm(F) - want).max() <= 1e-15 * np.abs(want).max()


def test_expm_refuses_a_non_square_or_non_finite_matrix():
    with pytest.raises(ValueError, match="square"):
        expm(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="non-finite"):
        expm(np.array([[np.nan]]))


@pytest.mark.parametrize("shape, rank", [((3, 5), 3), ((5, 3), 2), ((4, 4), 1), ((2, 6), 0)])
def test_null_space_spans_the_same_kernel_as_scipy(shape, rank):
    rng = np.random.default_rng(sum(shape) + rank)
    A = rng.standard_normal((shape[0], rank)) @ rng.standard_normal((rank, shape[1]))
    Z, want = null_space(A), sla.null_space(A)
    assert Z.shape == want.shape
    assert np.allclose(Z.T @ Z, np.eye(Z.shape[1]), atol=1e-12) and np.abs(A @ Z).max() <= 1e-12
    assert np.allclose(Z @ Z.T, want @ want.T, atol=1e-12)          # the same projector onto ker A


def test_generalized_eigenvalues_agree_with_scipy_and_refuse_an_indefinite_b():
    rng = np.random.default_rng(7)
    A, B = rng.standard_normal((2, 5, 5))
    a, b = A + A.T, B @ B.T + 0.1 * np.eye(5)
    metric = Metric.of(b)
    assert np.allclose(metric.relative_eigvalsh(a), sla.eigh(a, b, eigvals_only=True), rtol=1e-12, atol=1e-12)
    assert Metric.of(-b) is None


def test_the_processes_of_a_run_import_neither_scipy_nor_cvxpy():
    mods = ["gaas_ros.launcher", "gaas_ros.ros.planner_node", "gaas_ros.ros.interface_node",
            "gaas_ros.ros.plant_node", "gaas_ros.bag.recorder"]
    code = ("import importlib, sys\n"
            f"for m in {mods!r}:\n"
            "    importlib.import_module(m)\n"
            "from gaas_ros.core.certified import certify\n"
            f"certify({str(ROOT / 'gaas_ros' / 'config' / 'case_study_1.yaml')!r})\n"
            "print(sorted({n.split('.')[0] for n in sys.modules} & {'scipy', 'cvxpy'}))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]", out.stdout
