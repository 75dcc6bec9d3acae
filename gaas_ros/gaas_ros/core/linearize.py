"""Linearization of a MuJoCo model to the scenario's x' = A x + B u, and an estimate of the mismatch w̄
(docs/mujoco.md).

x = (qpos of the selected hinge/slide joints, then their qvel), u = ctrl of the selected actuators (the order
of core/plants.MujocoPlant). The continuous dynamics are f(x, u) = (qvel_sel, qacc_sel), qacc from mj_forward
with the other joints and actuators at the operating point.

* `linearize`: A, B by central finite differences of f (the one used: it is the continuous-time Jacobian the
  scenario's model means, independent of the integrator and the timestep).
* `transition_linearization`: A, B from mjd_transitionFD (one physics step) and a matrix logarithm; it carries
  the integrator's O(timestep^p) error and logm's conditioning, and is kept as a cross-check (tests).
* `mismatch_estimate`: max over sampled (x, u) of ‖f(x, u) − A x − B u‖, the w of x' = A x + B u + w (E = I,
  docs/robustness.md (R1)). Sampling gives an estimate, not a proof: the live assumption monitor tests it.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from itertools import product
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import InputError
from .plants import actuator_ids, joint_ids, load_model
from .systems import as_vector

if TYPE_CHECKING:
    from .certificate import Certificate
    from .systems import Problem

DELTA = 1e-6           # central-difference step (relative to max(1, |x_i|))
SAFETY = 1.5           # the declared w̄ is SAFETY × the largest sampled mismatch


@dataclass(frozen=True)
class OperatingPoint:
    """The whole model's qpos (nq), qvel (nv) and ctrl (nu) about which f is linearized."""

    qpos: np.ndarray
    qvel: np.ndarray
    ctrl: np.ndarray


class Dynamics:
    """f(x, u) = (qvel_sel, qacc_sel) of a MuJoCo model through mj_forward; the joints and actuators not selected
    stay at the operating point."""

    def __init__(self, model_path: str | Path, joints: tuple[str, ...], actuators: tuple[str, ...],
                 qpos: np.ndarray | None = None, qvel: np.ndarray | None = None,
                 ctrl: np.ndarray | None = None) -> None:
        import mujoco

        self._mj = mujoco
        self.path = Path(model_path)
        self.model = load_model(self.path, "MODEL")
        self.data = mujoco.MjData(self.model)
        self.joints, self.actuators = tuple(joints), tuple(actuators)
        jid = joint_ids(self.model, self.joints, "--state")
        self.qadr = np.array([self.model.jnt_qposadr[j] for j in jid], dtype=int)
        self.dadr = np.array([self.model.jnt_dofadr[j] for j in jid], dtype=int)
        self.uadr = np.array(actuator_ids(self.model, self.actuators, "--input"), dtype=int)
        self.n, self.m = 2 * len(jid), len(self.uadr)
        self.op = operating_point(self.model, qpos, qvel, ctrl)

    @property
    def x0(self) -> np.ndarray:
        return np.concatenate([self.op.qpos[self.qadr], self.op.qvel[self.dadr]])

    @property
    def u0(self) -> np.ndarray:
        return self.op.ctrl[self.uadr].copy()

    def _set(self, x: np.ndarray, u: np.ndarray) -> None:
        d, k = self.data, self.n // 2
        d.qpos[:], d.qvel[:], d.ctrl[:] = self.op.qpos, self.op.qvel, self.op.ctrl
        d.qpos[self.qadr], d.qvel[self.dadr], d.ctrl[self.uadr] = x[:k], x[k:], u
        d.act[:] = 0.0

    def __call__(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        self._set(x, u)
        self._mj.mj_forward(self.model, self.data)
        return np.concatenate([self.data.qvel[self.dadr], self.data.qacc[self.dadr]])


def operating_point(model: Any, qpos: np.ndarray | None = None, qvel: np.ndarray | None = None,
                    ctrl: np.ndarray | None = None) -> OperatingPoint:
    """Keyframe 0 if the model has one, else qpos0, qvel = 0, ctrl = 0; each given part replaces its default."""
    if model.nkey > 0:
        base = OperatingPoint(model.key_qpos[0].copy(), model.key_qvel[0].copy(), model.key_ctrl[0].copy())
    else:
        base = OperatingPoint(model.qpos0.copy(), np.zeros(model.nv), np.zeros(model.nu))
    return OperatingPoint(base.qpos if qpos is None else as_vector(qpos, "--qpos", model.nq),
                          base.qvel if qvel is None else as_vector(qvel, "--qvel", model.nv),
                          base.ctrl if ctrl is None else as_vector(ctrl, "--ctrl", model.nu))


def linearize(f: Dynamics, x0: np.ndarray | None = None, u0: np.ndarray | None = None,
              delta: float = DELTA) -> tuple[np.ndarray, np.ndarray]:
    """Continuous-time (A, B) = (∂f/∂x, ∂f/∂u) at (x0, u0) (default: the operating point) by central differences,
    column j = (f(z + δ_j e_j) − f(z − δ_j e_j)) / 2δ_j with δ_j = delta · max(1, |z_j|)."""
    x0 = f.x0 if x0 is None else np.asarray(x0, float)
    u0 = f.u0 if u0 is None else np.asarray(u0, float)
    z0 = np.concatenate([x0, u0])
    J = np.zeros((f.n, z0.size))
    for j in range(z0.size):
        dz = np.zeros_like(z0)
        dz[j] = delta * max(1.0, abs(z0[j]))
        hi, lo = z0 + dz, z0 - dz
        J[:, j] = (f(hi[:f.n], hi[f.n:]) - f(lo[:f.n], lo[f.n:])) / (2 * dz[j])
    return J[:, :f.n], J[:, f.n:]


def transition_linearization(f: Dynamics, eps: float = 1e-6, timestep: float | None = None
                             ) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) from MuJoCo's discrete transition Jacobians (mjd_transitionFD, one step τ, centred) at the operating
    point: [[A, B], [0, 0]] = logm([[A_d, B_d], [0, I]]) / τ, then the selected rows and columns (exact for the
    ZOH of a linear system; here within the integrator's O(τ) error). mjd_transitionFD refuses RK4: a model on
    RK4 is differenced with semi-implicit Euler. `timestep`: τ (default: the model's)."""
    from scipy.linalg import logm

    import mujoco

    m = mujoco.MjModel.from_xml_path(str(f.path))        # a copy: the integrator and τ are changed here only
    if m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4:
        m.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
    if timestep is not None:
        m.opt.timestep = timestep
    mj, d = mujoco, mujoco.MjData(m)
    d.qpos[:], d.qvel[:], d.ctrl[:] = f.op.qpos, f.op.qvel, f.op.ctrl
    mj.mj_forward(m, d)
    nx, nu = 2 * m.nv + m.na, m.nu
    Ad, Bd = np.zeros((nx, nx)), np.zeros((nx, nu))
    mj.mjd_transitionFD(m, d, eps, True, Ad, Bd, None, None)
    Z = np.zeros((nx + nu,) * 2)
    Z[:nx, :nx], Z[:nx, nx:], Z[nx:, nx:] = Ad, Bd, np.eye(nu)
    L = np.real(logm(Z)) / m.opt.timestep
    rows = np.concatenate([f.dadr, m.nv + f.dadr])      # tangent coordinates: a hinge/slide's dq is its dof
    return L[np.ix_(rows, rows)], L[np.ix_(rows, nx + f.uadr)]


def box_samples(center: np.ndarray, half_widths: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    """`count` uniform points of the box center ± half_widths, then its vertices (up to 2^10 of them)."""
    pts = center + half_widths * rng.uniform(-1, 1, size=(count, center.size))
    if center.size <= 10:
        pts = np.vstack([pts, center + half_widths * np.array(list(product((-1, 1), repeat=center.size)))])
    return pts


def ellipsoid_samples(center: np.ndarray, M: np.ndarray, radius: float, count: int,
                      rng: np.random.Generator) -> np.ndarray:
    """`count` points of {x : (x − c)ᵀ M (x − c) ≤ radius²}, half of them on its boundary (V_g ≤ ε is one)."""
    F = np.linalg.cholesky(M).T                           # M = FᵀF
    z = rng.normal(size=(count, center.size))
    z /= np.linalg.norm(z, axis=1, keepdims=True)
    r = np.where(np.arange(count) % 2 == 0, 1.0, rng.uniform(size=count) ** (1.0 / center.size))
    return center + radius * np.linalg.solve(F, (z * r[:, None]).T).T


def ball_samples(center: np.ndarray, radius: float, count: int, rng: np.random.Generator) -> np.ndarray:
    """`count` points of the ball ‖u − center‖ ≤ radius, half on its sphere (‖u‖ ≤ b is one)."""
    z = rng.normal(size=(count, center.size))
    z /= np.linalg.norm(z, axis=1, keepdims=True)
    r = np.where(np.arange(count) % 2 == 0, 1.0, rng.uniform(size=count) ** (1.0 / center.size))
    return center + radius * z * r[:, None]


def mismatch(f: Dynamics, A: np.ndarray, B: np.ndarray, xs: np.ndarray, us: np.ndarray) -> np.ndarray:
    """‖f(x, u) − A x − B u‖ for each pair of rows: the w (E = I) the linear model leaves (docs/robustness.md)."""
    return np.array([np.linalg.norm(f(x, u) - A @ x - B @ u) for x, u in zip(xs, us)])


def mismatch_estimate(f: Dynamics, A: np.ndarray, B: np.ndarray, half_widths: np.ndarray, input_radius: float,
                      samples: int = 4000, seed: int = 0) -> float:
    """max ‖f(x, u) − A x − B u‖ over `samples` x in the box x0 ± half_widths (and its vertices) paired with u in the
    ball ‖u − u0‖ ≤ input_radius. An estimate from below of the true maximum, not a bound."""
    rng = np.random.default_rng(seed)
    xs = box_samples(f.x0, np.asarray(half_widths, float), samples, rng)
    us = ball_samples(f.u0, input_radius, xs.shape[0], rng)
    return float(mismatch(f, A, B, xs, us).max())


def certified_mismatch(f: Dynamics, problem: Problem, cert: Certificate, samples: int = 4000, seed: int = 0
                       ) -> float:
    """max ‖f(x, u) − A x − B u‖ (A, B the problem's) over the certified set: x = P x̂ + S û + e with V_g = ‖e‖_M ≤ ε
    (half the samples on V_g = ε), x̂, û in the balls of abstract_bounds (0 where not given), u = u_g(x, x̂, û)
    (eq. (linear explicit interface function)). An estimate from below of the largest mismatch a run that keeps
    its guarantee can meet, not a bound."""
    from . import certificate as cf

    rng = np.random.default_rng(seed)
    c, a = problem.concrete, problem.abstract
    e = ellipsoid_samples(np.zeros(c.n), cert.M, problem.epsilon, samples, rng)
    xh = ball_samples(np.zeros(a.n), problem.xhat_max or 0.0, samples, rng)
    uh = ball_samples(np.zeros(a.m), problem.uhat_max or 0.0, samples, rng)
    x = e + xh @ cert.P.T + uh @ cert.S.T
    u = cf.interface_input(cert, x, xh, uh)
    return float(mismatch(f, c.A, c.B, x, u).max())


def scenario_skeleton(f: Dynamics, A: np.ndarray, B: np.ndarray, C: np.ndarray, w_bar: float, epsilon: float,
                      input_bound: float, step: float, output: Path) -> dict[str, Any]:
    """A scenario for `gaas synthesize`: the linearization (A, B, C), the MuJoCo plant block, an abstract model of
    k = min(p, m) single integrators (x̂' = û, ŷ = the first k outputs, 0 for the rest: m_r ≤ m), a synthesis
    block, the estimated disturbance bound, a constant û = 0 controller, sampled simulation at `step`."""
    p, k = C.shape[0], min(C.shape[0], B.shape[1])
    model = os.path.relpath(f.path.resolve(), output.resolve().parent)
    x0 = f.x0
    return {
        "name": output.stem,
        "description": f"linearization of {f.path.name} by gaas linearize (edit: ε, b, the controller)",
        "concrete": {"A": A.tolist(), "B": B.tolist(), "C": C.tolist()},
        "abstract": {"A": np.zeros((k, k)).tolist(), "B": np.eye(k).tolist(), "C": np.eye(p, k).tolist()},
        "epsilon": float(epsilon),
        "input_bound": float(input_bound),
        "disturbance": {"bound": float(w_bar)},          # E = I: w = f(x, u) − A x − B u
        "plant": {"type": "mujoco", "model": model, "state": list(f.joints), "input": list(f.actuators)},
        "synthesis": {"objective": "max_rate", "drift_fraction": 0.6},
        "controller": {"type": "constant", "u": [0.0] * k},
        "initial": {"x": x0.tolist(), "xhat": (C @ x0)[:k].tolist()},
        "simulation": {"mode": "sampled", "step": float(step), "duration": 10.0},
    }


def parse_matrix(text: str, key: str, n: int) -> np.ndarray:
    """--output-C as YAML/JSON rows, e.g. '[[1, 0, 0, 0]]', n columns."""
    import yaml

    from .systems import as_matrix

    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        raise InputError(f"{key}: expected a matrix such as [[1, 0, 0, 0]], got {text!r}") from None
    return as_matrix(value, key, (None, n))
