"""Plants: what x_{k+1} is, given x_k and u_k held over a step h (docs/mujoco.md).

One small interface, `Plant`, for every kind: the offline sampled simulation (core/simulation.py) and the
plant node step it the same way, so a run with any plant is judged by the same monitor.

* `LtiPlant`: the scenario's own model, the exact zero-order hold x_{k+1} = Φ x_k + Γ u_k (+ Γ_w w_k), Φ, Γ
  from `systems.zoh` (or, with a disturbance, `disturbance.held_step`, the ZOH of [B E]) (docs/robustness.md).
* `MujocoPlant`: a MuJoCo model; x is the selected joints' qpos, then their qvel, u goes to data.ctrl of the
  selected actuators and is held over h in h / timestep physics steps.

A third kind (a recorded or a hardware plant) implements the same five members and gets a branch in
`make_plant`.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Protocol, runtime_checkable

import numpy as np

from .errors import GaasError, InputError
from .systems import as_vector, zoh

if TYPE_CHECKING:
    from .scenario import Scenario

PLANT_TYPES = ("lti", "mujoco")
STEP_TOL = 1e-9        # h must be an integer multiple of the physics timestep to within this [s]
HINGE, SLIDE = 3, 2    # mujoco.mjtJoint values of the joints a state may select (one qpos, one dof each)


class PlantError(GaasError):
    """The plant cannot go on (MuJoCo: the simulation diverged; it would reset itself to qpos0)."""


@runtime_checkable
class Plant(Protocol):
    """A plant stepped under a zero-order hold. `labels` names the n entries of x (plant/state's names)."""

    n: int
    m: int
    labels: tuple[str, ...]

    @property
    def state(self) -> np.ndarray:
        """The current x (a copy)."""

    def reset(self, x0: np.ndarray) -> None:
        """Start from x0."""

    def step(self, u: np.ndarray, h: float, w: np.ndarray | None = None) -> np.ndarray:
        """Hold u (and, where the kind takes one, the disturbance w) for h seconds; return the new x."""


class LtiPlant:
    """x' = A x + B u (+ E w), stepped exactly: x_{k+1} = Φ x_k + Γ u_k (+ Γ_w w_k). Without w (or E) Φ, Γ are
    `zoh(A, B, h)`; with w, `held_step(A, B, E, h)`: the same matrices as the plant node and the sampled
    simulation had before plants existed, so their runs are bit for bit unchanged."""

    def __init__(self, A: np.ndarray, B: np.ndarray, E: np.ndarray | None = None,
                 labels: tuple[str, ...] | None = None) -> None:
        self.A, self.B, self.E = np.asarray(A, float), np.asarray(B, float), E
        self.n, self.m = self.B.shape
        self.labels = labels or tuple(f"x[{i}]" for i in range(self.n))
        self._x = np.zeros(self.n)
        self._cache: dict[tuple[float, bool], tuple[np.ndarray, ...]] = {}

    def matrices(self, h: float, with_w: bool = False) -> tuple[np.ndarray, ...]:
        """(Φ, Γ) of the step h, or (Φ, Γ, Γ_w) with `with_w` (needs E)."""
        key = (float(h), with_w)
        if key not in self._cache:
            if with_w:
                from .disturbance import held_step      # disturbance imports sampled: only a run with w needs it

                if self.E is None:
                    raise ValueError("LtiPlant: a disturbance w needs E")
                self._cache[key] = held_step(self.A, self.B, self.E, h)
            else:
                self._cache[key] = zoh(self.A, self.B, h)
        return self._cache[key]

    @property
    def state(self) -> np.ndarray:
        return self._x.copy()

    def reset(self, x0: np.ndarray) -> None:
        self._x = as_vector(x0, "initial.x", self.n).copy()

    def advance(self, x: np.ndarray, u: np.ndarray, h: float, w: np.ndarray | None = None) -> np.ndarray:
        """x_{k+1} = Φ x + Γ u (+ Γ_w w) from a given x (the one place of this formula; the plant keeps no state)."""
        if w is None:
            Phi, Gam = self.matrices(h)
            return Phi @ x + Gam @ u
        Phi, Gam, Gam_w = self.matrices(h, True)
        return (Phi @ x + Gam @ u) + Gam_w @ w

    def step(self, u: np.ndarray, h: float, w: np.ndarray | None = None) -> np.ndarray:
        self._x = self.advance(self._x, u, h, w)
        return self._x.copy()


@dataclass(frozen=True)
class Push:
    """A constant external force/torque on a body (world frame, at the body's centre of mass) through
    data.xfrc_applied, from `after` seconds after reset on: a plant pushed beyond its declared disturbance."""

    body: str
    force: np.ndarray
    torque: np.ndarray
    after: float = 0.0


def joint_labels(joints: tuple[str, ...]) -> tuple[str, ...]:
    """The names of x = (qpos of the joints, then their qvel): plant/state's labels for a MuJoCo plant."""
    return tuple(f"{j}.qpos" for j in joints) + tuple(f"{j}.qvel" for j in joints)


@dataclass(frozen=True)
class PlantSpec:
    """The scenario's `plant:` block; `model` is an absolute path (the file was loaded and checked)."""

    type: str = "lti"
    model: Path | None = None
    state: tuple[str, ...] = ()
    input: tuple[str, ...] = ()
    substeps: int | None = None
    push: Push | None = None

    @property
    def labels(self) -> tuple[str, ...] | None:
        """plant/state's names: the MuJoCo joints' (joint_labels), None for the LTI plant (x[0], …)."""
        return joint_labels(self.state) if self.type == "mujoco" else None


def _warning(text: str) -> None:
    """MuJoCo's warnings on stderr, one line each; MuJoCo's own handler also appends them to MUJOCO_LOG.TXT in
    the working directory, a file a run must not leave behind (a divergence is a PlantError besides)."""
    print(f"MuJoCo warning: {' '.join(text.split())}", file=sys.stderr, flush=True)


def load_model(path: Path, key: str = "plant.model") -> Any:
    """mujoco.MjModel of an MJCF file, or an InputError naming `key`, the file and MuJoCo's reason (one line)."""
    import mujoco        # only a MuJoCo plant needs it

    mujoco.set_mju_user_warning(_warning)
    if not path.is_file():
        raise InputError(f"{key}: no MJCF file {path}")
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:          # MuJoCo's XML and compile errors
        raise InputError(f"{key}: {path} is not a valid MJCF model ({' '.join(str(exc).split())})") from None


def _ids(model: Any, kind: Any, names: tuple[str, ...], key: str, noun: str, known: list[str],
         check: Callable[[int, int], None] | None = None) -> list[int]:
    """The ids of MuJoCo objects of `kind` by name, each once, or an InputError naming `key` (and what exists);
    `check(i, id)` vets each one found."""
    import mujoco

    ids = []
    for i, name in enumerate(names):
        j = mujoco.mj_name2id(model, kind, name)
        if j < 0:
            raise InputError(f"{key}[{i}]: no {noun} {name!r} in the model ({noun}s: {', '.join(known) or 'none'})")
        if check is not None:
            check(i, j)
        ids.append(j)
    if len(set(ids)) != len(ids):
        raise InputError(f"{key}: a {noun} is listed twice ({', '.join(names)})")
    return ids


def joint_ids(model: Any, names: tuple[str, ...], key: str = "plant.state") -> list[int]:
    """The ids of hinge or slide joints by name (one qpos and one dof each), or an InputError naming `key`."""
    import mujoco

    def hinge_or_slide(i: int, j: int) -> None:
        if int(model.jnt_type[j]) not in (HINGE, SLIDE):
            raise InputError(f"{key}[{i}]: joint {names[i]!r} is not a hinge or slide joint (free and ball joints "
                             f"have qpos and qvel of different sizes)")

    return _ids(model, mujoco.mjtObj.mjOBJ_JOINT, names, key, "joint",
                [model.joint(k).name for k in range(model.njnt)], hinge_or_slide)


def actuator_ids(model: Any, names: tuple[str, ...], key: str = "plant.input") -> list[int]:
    """The ids of actuators by name, or an InputError naming `key`."""
    import mujoco

    return _ids(model, mujoco.mjtObj.mjOBJ_ACTUATOR, names, key, "actuator",
                [model.actuator(k).name for k in range(model.nu)])


def body_id(model: Any, name: str, key: str = "plant.push.body") -> int:
    """The id of a body by name (the one plant.push acts on), or an InputError naming `key`."""
    import mujoco

    b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    if b < 0:
        raise InputError(f"{key}: no body {name!r} in the model")
    return b


def substeps_of(h: float, timestep: float) -> int:
    """h / timestep as an integer, or an InputError naming both (h must be a multiple to within STEP_TOL)."""
    k = int(round(h / timestep))
    if k < 1 or abs(k * timestep - h) > STEP_TOL:
        raise InputError(f"simulation.step: h = {h:g} s is not an integer multiple of the MuJoCo model's timestep "
                         f"{timestep:g} s (set plant.substeps, or a step that is)")
    return k


class MujocoPlant:
    """A MuJoCo model as a plant. x = (qpos of `state_joints`, then their qvel), in the order given; u_i goes to
    data.ctrl of `actuators[i]` and is held for h. `substeps`: h is split into that many physics steps (the
    model's timestep is set to h / substeps); otherwise h must be a multiple of the model's timestep.
    Joints and actuators not selected start from keyframe 0 (if the model has one, else qpos0, qvel 0, ctrl 0)
    and are not part of x. MuJoCo is deterministic: the same reset and inputs give the same bits."""

    def __init__(self, model_path: str | Path, state_joints: tuple[str, ...] | list[str],
                 actuators: tuple[str, ...] | list[str], substeps: int | None = None,
                 push: Push | None = None) -> None:
        import mujoco

        self._mj = mujoco
        self.model = load_model(Path(model_path))
        self.data = mujoco.MjData(self.model)
        self.joints, self.actuators = tuple(state_joints), tuple(actuators)
        jid = joint_ids(self.model, self.joints)
        self.qadr = np.array([self.model.jnt_qposadr[j] for j in jid], dtype=int)
        self.dadr = np.array([self.model.jnt_dofadr[j] for j in jid], dtype=int)
        self.uadr = np.array(actuator_ids(self.model, self.actuators), dtype=int)
        self.n, self.m = 2 * len(jid), len(self.uadr)
        self.labels = joint_labels(self.joints)
        self.substeps = substeps
        self.timestep = float(self.model.opt.timestep)
        self.push = push
        self.push_body = -1 if push is None else body_id(self.model, push.body)
        self.elapsed = 0.0
        self.reset(np.zeros(self.n))

    @property
    def state(self) -> np.ndarray:
        return np.concatenate([self.data.qpos[self.qadr], self.data.qvel[self.dadr]])

    def reset(self, x0: np.ndarray) -> None:
        mj, m, d = self._mj, self.model, self.data
        x0 = as_vector(x0, "initial.x", self.n)
        if m.nkey > 0:
            mj.mj_resetDataKeyframe(m, d, 0)
        else:
            mj.mj_resetData(m, d)
        k = self.n // 2
        d.qpos[self.qadr], d.qvel[self.dadr] = x0[:k], x0[k:]
        d.ctrl[self.uadr] = 0.0
        self.elapsed = 0.0
        mj.mj_forward(m, d)

    def step(self, u: np.ndarray, h: float, w: np.ndarray | None = None) -> np.ndarray:
        """Hold u for h (h / timestep physics steps). w is not taken: the mismatch is MuJoCo's own physics
        (scenario.py refuses a disturbance signal with this plant)."""
        if w is not None:
            raise ValueError("MujocoPlant.step: a disturbance signal w is not applied to a MuJoCo plant")
        mj, m, d = self._mj, self.model, self.data
        if self.substeps is not None:
            k = self.substeps
            m.opt.timestep = h / k
        else:
            k = substeps_of(h, self.timestep)
        d.ctrl[self.uadr] = as_vector(u, "u", self.m)
        dt = float(m.opt.timestep)
        if self.push is None or self._push_on(self.elapsed) == self._push_on(self.elapsed + (k - 1) * dt):
            self._apply_push(self.elapsed)            # the same for the whole step: MuJoCo's own loop
            mj.mj_step(m, d, nstep=k)
            self.elapsed += k * dt
        else:                                         # the push starts inside this step
            for _ in range(k):
                self._apply_push(self.elapsed)
                mj.mj_step(m, d)
                self.elapsed += dt
        bad = self._diverged()
        if bad:
            raise PlantError(f"MuJoCo: the simulation diverged {self.elapsed:g} s after reset ({bad}); "
                             f"MuJoCo would reset it to qpos0, so the run stops here")
        return self.state

    def _push_on(self, elapsed: float) -> bool:
        return self.push is not None and elapsed >= self.push.after - STEP_TOL

    def _apply_push(self, elapsed: float) -> None:
        if self.push is not None:
            on = self._push_on(elapsed)
            self.data.xfrc_applied[self.push_body, :3] = self.push.force if on else 0.0
            self.data.xfrc_applied[self.push_body, 3:] = self.push.torque if on else 0.0

    def _diverged(self) -> str:
        """The MuJoCo warnings of a diverged simulation raised since the last reset ('' if none)."""
        w = self._mj.mjtWarning
        kinds = (("QPOS", w.mjWARN_BADQPOS), ("QVEL", w.mjWARN_BADQVEL), ("QACC", w.mjWARN_BADQACC),
                 ("CTRL", w.mjWARN_BADCTRL))
        return ", ".join(f"non-finite or huge {name}" for name, k in kinds if self.data.warning[int(k)].number > 0)


def make_plant(scenario: Scenario) -> Plant:
    """The plant a scenario's `plant:` block names (default: its own LTI model, with E when a disturbance is
    declared), reset to the scenario's initial x."""
    spec = scenario.plant
    c = scenario.problem.concrete
    if spec.type == "lti":
        dist = scenario.problem.disturbance
        plant: Plant = LtiPlant(c.A, c.B, dist.E if dist is not None else None)
    else:
        assert spec.model is not None, "the scenario loader requires plant.model for a MuJoCo plant"
        plant = MujocoPlant(spec.model, spec.state, spec.input, spec.substeps, spec.push)
    plant.reset(scenario.initial.x)
    return plant
