"""Offline simulation of the hierarchical loop: concrete system + abstract system + interface u_g.

* continuous: u = u_g applied continuously; exact (matrix exponential) between the abstract
  controller's events, which rollout.py locates to machine precision.
* sampled: u_k = u_g(x_k, x̂_k, û_k) held over [t_k, t_k + h) (zero-order hold), the concrete system
  integrated exactly; the abstract side is exact in continuous time. This is what the ROS lockstep
  run computes, and every step is judged by the same core/monitor.RelationMonitor as the interface
  node judges it (r̄ on the interval's sups, the declared jumps, undeclared jumps, the counters), with
  jumps judged at the run's jump fraction f (governor.jump_fraction); continuous mode keeps f = 1.

A disturbance signal (core/disturbance.Signal, the plant x' = A x + B u + E w, docs/robustness.md) drives the
plant when given: in sampled mode w_k = w(t_k) is held over each step like u_k (the ZOH of [B E]); in continuous
mode w is held on pieces [t_i, t_{i+1}): exact for piecewise-constant w (constant; random, split at its breaks),
while sinusoid and worst_case are evaluated at t_i and held for one hold step min(output_step, step). The
monitor tests every step (piece) against ‖w‖ ≤ w̄ ((R5)). Without a signal the run is the w = 0 one, unchanged.

A `plant` other than the scenario's LTI model (core/plants.py, e.g. MuJoCo; docs/mujoco.md) is stepped in sampled
mode only, one step at a time: x_{k+1} = plant.step(u_k, h). The monitor still judges each step with the
scenario's (A, B), so with a declared disturbance it measures the plant's mismatch with that model.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from . import certificate as cf
from .certificate import Certificate
from .controllers import Controller, Mode
from .disturbance import Drive, Signal
from .errors import InputError
from .governor import Governor, GovernorOptions, Limit, jump_fraction
from .jumps import CONTINUOUS, JumpCheck
from .linalg import expm
from .monitor import RelationMonitor, StepReport
from .plants import LtiPlant, Plant
from .relation import Relation
from .steps import StepGrid
from .rollout import (AbstractRollout, Event, IntervalBound, Segment, interval_bound, mode_matrix, segment_sups,
                      step_jumps)
from .systems import Problem, as_positive, as_vector, zoh  # noqa: F401 (zoh: the tests import it from here)

MODES = ("continuous", "sampled")
DISTURBANCE_KEYS = ("w_bar", "signal_budget", "mismatch_steps", "mismatch_first_step", "mismatch_first_t",
                    "max_mismatch", "verdict")    # in the summary only when a disturbance is declared


@dataclass(frozen=True)
class SimOptions:
    duration: float = 100.0
    mode: str = "continuous"
    step: float = 0.01            # sampled: the zero-order-hold step h
    output_step: float = 0.05     # continuous: spacing of recorded samples (events are always recorded)
    saturate: bool = False        # clip u at b (radially) and report it

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise InputError(f"simulation.mode: expected one of {MODES}, got {self.mode!r}")
        for key in ("duration", "step", "output_step"):
            as_positive(getattr(self, key), f"simulation.{key}")


@dataclass(frozen=True)
class Initial:
    x: np.ndarray
    xhat: np.ndarray
    t0: float = 0.0


def interface_gains(cert: Certificate) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Lx, Lxh, Lu) with u_g = Lx x + Lxh x̂ + Lu û, read off interface_input (it is linear)."""
    n, nr, mr = cert.P.shape[0], cert.P.shape[1], cert.S.shape[1]
    zn, znr, zmr = np.zeros(n), np.zeros(nr), np.zeros(mr)
    cols = lambda f, k: np.column_stack([f(np.eye(k)[i]) for i in range(k)]) if k else np.zeros((cert.K.shape[0], 0))  # noqa: E731
    return (cols(lambda v: cf.interface_input(cert, v, znr, zmr), n),
            cols(lambda v: cf.interface_input(cert, zn, v, zmr), nr),
            cols(lambda v: cf.interface_input(cert, zn, znr, v), mr))


@dataclass
class SimulationResult:
    label: str
    mode: str
    epsilon: float
    input_bound: float
    rbar_max: float
    t: np.ndarray
    x: np.ndarray
    xhat: np.ndarray
    uhat: np.ndarray
    u: np.ndarray
    y: np.ndarray
    yhat: np.ndarray
    V: np.ndarray
    output_error: np.ndarray
    rbar: np.ndarray               # r̄ as judged at each sample: sampled, on the interval's sups; continuous, pointwise
    rate: np.ndarray               # ‖dû/dt(t⁺)‖ at each sample
    rate_sup: np.ndarray           # sampled: sup ‖dû/dt‖ over (t_{k−1}, t_k]; continuous: = rate
    saturated: np.ndarray
    jumps: list[JumpCheck] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)
    governor: dict[str, object] | None = None      # Governor.summary() when one was active
    limits: list[Limit] = field(default_factory=list)
    monitor: dict[str, object] = field(default_factory=dict)   # RelationMonitor.summary(): the counters
    assumption: np.ndarray | None = None   # with a disturbance: rows (t_k, ‖M^½r_k‖, bound, realized mismatch)

    def summary(self) -> dict[str, object]:
        j, m = self.jumps, self.monitor
        return {
            "label": self.label, "mode": self.mode, "samples": int(self.t.size),
            "duration": float(self.t[-1] - self.t[0]),
            "epsilon": self.epsilon,
            "max_output_error": float(self.output_error.max()),
            "output_error_within_epsilon": bool(self.output_error.max() <= self.epsilon),
            "max_V": float(self.V.max()),
            "V_within_epsilon": bool(self.V.max() <= self.epsilon),
            "max_input_norm": float(np.linalg.norm(self.u, axis=1).max()),
            "input_bound": self.input_bound,
            "input_within_bound": bool(np.linalg.norm(self.u, axis=1).max() <= self.input_bound * (1 + 1e-12)),
            "saturated_samples": int(self.saturated.sum()),
            "max_rate": float(max(self.rate.max(), self.rate_sup.max())),
            "max_rbar": float(self.rbar.max()), "rbar_max": self.rbar_max,
            "rbar_violations": m["rbar_violations"], "rbar_unbounded": m["rbar_unbounded"],
            "jumps": len(j),
            "jumps_apriori_passed": sum(c.apriori_ok for c in j),
            "jumps_apriori_failed": sum(not c.apriori_ok for c in j),
            "jumps_literal_passed": sum(c.literal_ok for c in j),
            "jumps_measured_failed": sum(c.measured_ok is False for c in j),
            "undeclared_jumps": m["undeclared_jumps"], "monitor_jump_fraction": m["jump_fraction"],
            **(self.governor or {"governor": "off"}),
            **{k: m[k] for k in DISTURBANCE_KEYS if k in m},
        }


def simulate(relation: Relation, controller: Controller, initial: Initial, options: SimOptions, label: str = "gaas",
             progress: Callable[[int, int, str], None] | None = None,
             governor: GovernorOptions | None = None, signal: Signal | None = None,
             plant: Plant | None = None) -> SimulationResult:
    """Simulate the loop from `initial` for options.duration; `progress(done, 100, text)` if given.

    With an active `governor` the abstract planner limits û's jumps (core/governor.py) with its planner
    step = options.step; margin `measured` needs the sampled mode (V_g measured at the steps). `signal`: the
    disturbance w(t) driving the plant (Scenario.disturbance_signal; None: w = 0), needs problem.disturbance.
    `plant`: what is stepped (core/plants.make_plant); None or an LtiPlant: the concrete system itself."""
    problem, cert = relation.problem, relation.cert
    c, a = problem.concrete, problem.abstract
    if signal is not None and problem.disturbance is None:
        raise InputError("disturbance.signal: a signal needs a declared disturbance (E, bound)")
    external = plant if plant is not None and not isinstance(plant, LtiPlant) else None
    if external is not None and options.mode != "sampled":
        raise InputError("simulation.mode: a plant other than the LTI model runs in sampled mode only "
                         "(--mode sampled)")
    if external is not None and (external.n, external.m) != (c.n, c.m):
        raise InputError(f"plant: the plant has n = {external.n}, m = {external.m}; the concrete system n = {c.n}, "
                         f"m = {c.m}")
    drive = Drive(problem, cert, signal) if signal is not None else None
    x0 = as_vector(initial.x, "initial.x", c.n)
    xh0 = as_vector(initial.xhat, "initial.xhat", a.n)
    v0 = cf.simulation_function(cert, x0, xh0, controller.value(initial.t0, xh0))
    gov = None
    if governor is not None and governor.active:
        governor.check_mode(options.mode)
        gov = Governor(relation, options.step, governor, initial.t0, v0)
    rollout = AbstractRollout(a, controller, initial.t0, xh0, gov)
    monitor = RelationMonitor(relation, options.step, saturate=options.saturate,
                              jump_fraction=monitor_fraction(relation, options, governor, v0, gov),
                              record_assumption=problem.disturbance is not None)
    monitor.start(initial.t0, v0)
    t_end = initial.t0 + options.duration
    rec = _Recorder(problem, monitor, progress, initial.t0, t_end, label)
    if options.mode == "continuous":
        _run_continuous(problem, cert, rollout, monitor, rec, x0, t_end, options, drive)
    else:
        if external is not None:
            external.reset(x0)
        _run_sampled(problem, rollout, monitor, rec, x0, t_end, options, drive, external)
    out = rec.result(label, options.mode, relation, monitor.checks)
    out.monitor = monitor.summary()
    if monitor.assumption is not None:        # (recorded with a declared disturbance)
        out.assumption = np.array([(s.t, s.residual, s.bound, s.mismatch) for s in monitor.assumption]
                                  ).reshape(-1, 4)
    if gov is not None:
        out.governor, out.limits = gov.summary(rollout.t), gov.limits
    return out


def monitor_fraction(relation: Relation, options: SimOptions, governor: GovernorOptions | None, v0: float,
                     gov: Governor | None = None) -> float:
    """The jump fraction the monitor judges jumps at: in sampled mode (u held over each step, as live) the run's
    (governor.jump_fraction: the governor's own f, or with the governor off the f its options give at the
    step); in continuous mode (u = u_g at every instant) the Corollary's f = 1."""
    if options.mode == "continuous":
        return CONTINUOUS
    if gov is not None:
        return gov.fraction
    return jump_fraction(relation, options.step, governor or GovernorOptions("off"), v0)[0]


class _Recorder:
    """Collects samples; V_g, ‖y − ŷ‖, r̄ and the counters come from the RelationMonitor."""

    def __init__(self, problem: Problem, monitor: RelationMonitor,
                 progress: Callable[[int, int, str], None] | None, t0: float, t_end: float, label: str) -> None:
        self.p, self.monitor = problem, monitor
        self.blocks: list[tuple] = []
        self.events: list[Event] = []
        self.progress, self.t0, self.t_end, self.label, self.shown = progress, t0, t_end, label, -1

    def report(self, t: float) -> None:
        if self.progress is None:
            return
        done = int(100 * (t - self.t0) / (self.t_end - self.t0))
        if done > self.shown:
            self.shown = done
            self.progress(done, 100, f"simulating {self.label}: t = {t:.6g} of {self.t_end:g}")

    def add_step(self, r: StepReport, x: np.ndarray, xhat: np.ndarray, uhat: np.ndarray, rate: np.ndarray,
                 rate_sup: float) -> None:
        """One sampled step as the monitor judged it."""
        self.blocks.append((np.array([r.t]), x[None], xhat[None], uhat[None], r.u[None],
                            (x @ self.p.concrete.C.T)[None], (xhat @ self.p.abstract.C.T)[None], np.array([r.V]),
                            np.array([r.output_error]), np.array([r.rbar]), np.array([np.linalg.norm(rate)]),
                            np.array([rate_sup]), np.array([r.clipped])))

    def add_rows(self, t: np.ndarray, x: np.ndarray, xhat: np.ndarray, uhat: np.ndarray, rate: np.ndarray,
                 rate_sup: np.ndarray, u: np.ndarray, V: np.ndarray, err: np.ndarray, rbar: np.ndarray) -> None:
        """Sampled steps as rows, as the monitor judged them at once (RelationMonitor.block: none clipped)."""
        self.blocks.append((t, x, xhat, uhat, u, x @ self.p.concrete.C.T, xhat @ self.p.abstract.C.T, V, err, rbar,
                            np.linalg.norm(rate, axis=1), rate_sup, np.zeros(len(t), dtype=bool)))

    def add_block(self, t: np.ndarray, x: np.ndarray, xhat: np.ndarray, uhat: np.ndarray, rate: np.ndarray) -> None:
        """Continuous mode: samples as rows, u = u_g applied continuously, r̄ judged pointwise."""
        m = self.monitor
        u, clipped = zip(*(m.input(xx, xh, uh) for xx, xh, uh in zip(x, xhat, uhat)))
        u, clipped = np.array(u), np.array(clipped)
        rn = np.linalg.norm(rate, axis=1)
        rb = m.relation.rbar(np.linalg.norm(xhat, axis=1), np.linalg.norm(uhat, axis=1), rn)
        V, err, _ = m.samples(x, xhat, uhat, rb, clipped)
        self.blocks.append((t, x, xhat, uhat, u, x @ self.p.concrete.C.T, xhat @ self.p.abstract.C.T, V, err, rb,
                            rn, rn, clipped))

    def add(self, t: float, x: np.ndarray, xhat: np.ndarray, uhat: np.ndarray, rate: np.ndarray) -> None:
        self.add_block(np.array([t]), x[None], xhat[None], uhat[None], rate[None])

    def result(self, label: str, mode: str, relation: Relation, jumps: list[JumpCheck]) -> SimulationResult:
        t, x, xhat, uhat, u, y, yhat, V, err, rb, rate, rate_sup, clipped = (np.concatenate(col)
                                                                             for col in zip(*self.blocks))
        problem = relation.problem
        return SimulationResult(label, mode, problem.epsilon, problem.input_bound, relation.rbar_max, t, x, xhat,
                                uhat, u, y, yhat, V, err, rb, rate, rate_sup, saturated=clipped.astype(bool),
                                jumps=list(jumps), events=self.events)


def _mode_rate(problem: Problem, mode: Mode, xhat: np.ndarray, uhat: np.ndarray) -> np.ndarray:
    """dû/dt = G (Â x̂ + B̂ û) + u1 inside a mode."""
    a = problem.abstract
    return mode.G @ (a.A @ xhat + a.B @ uhat) + mode.u1


def _coupled_matrix(problem: Problem, cert: Certificate, mode: Mode) -> np.ndarray:
    """z' = F z for z = (x, x̂, w0, w1), û = G x̂ + w0, u = u_g (continuous application)."""
    c, a = problem.concrete, problem.abstract
    n, nr, mr = c.n, a.n, a.m
    Lx, Lxh, Lu = interface_gains(cert)
    F = np.zeros((n + nr + 2 * mr,) * 2)
    F[:n, :n] = c.A + c.B @ Lx
    F[:n, n:n + nr] = c.B @ (Lxh + Lu @ mode.G)
    F[:n, n + nr:n + nr + mr] = c.B @ Lu
    F[n:n + nr, n:n + nr] = a.A + a.B @ mode.G
    F[n:n + nr, n + nr:n + nr + mr] = a.B
    F[n + nr:n + nr + mr, n + nr + mr:] = np.eye(mr)
    return F


def _run_continuous(problem: Problem, cert: Certificate, rollout: AbstractRollout, monitor: RelationMonitor,
                    rec: _Recorder, x0: np.ndarray, t_end: float, opt: SimOptions, drive: Drive | None = None
                    ) -> None:
    x = x0.copy()
    rec.add(rollout.t, x, rollout.xhat, rollout.uhat, rollout.rate())
    segments, events = rollout.advance(t_end)
    pending = iter(events)
    ev = next(pending, None)
    for i, seg in enumerate(segments):
        x = (_integrate_segment(problem, cert, rec, seg, x, opt) if drive is None else
             _integrate_disturbed(problem, cert, rec, seg, x, opt, drive))
        rec.report(seg.t1)
        if ev is not None and ev.t == seg.t1:
            xe = x
            rec.events.append(ev)
            if ev.is_jump:                      # x(τ) exact: u_g is applied continuously
                monitor.check_jumps(step_jumps([ev]), lambda _t: xe)
            mode = segments[i + 1].mode if i + 1 < len(segments) else rollout.mode
            rec.add(ev.t, x, ev.xhat, ev.uhat_plus, _mode_rate(problem, mode, ev.xhat, ev.uhat_plus))
            ev = next(pending, None)


def _integrate_segment(problem: Problem, cert: Certificate, rec: _Recorder, seg: Segment, x: np.ndarray,
                       opt: SimOptions) -> np.ndarray:
    """Integrate one segment, recording grid samples inside it and its end (left limit)."""
    n, nr, mr = problem.concrete.n, problem.abstract.n, problem.abstract.m
    times = np.append(StepGrid(0.0, opt.output_step).inside(seg.t0, seg.t1), seg.t1)
    z0 = np.concatenate([x, seg.xhat0, seg.mode.u0, seg.mode.u1])

    def unpack(z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return z[:n], z[n:n + nr], z[n + nr:n + nr + mr], z[n + nr + mr:]

    states: np.ndarray | list[np.ndarray]                # (the solver's rows, or the exponentials' states)
    if rec.monitor.saturate:
        a = problem.abstract

        def rhs(_t: float, z: np.ndarray) -> np.ndarray:
            xx, xh, w0, w1 = unpack(z)
            uh = seg.mode.G @ xh + w0
            u, _ = rec.monitor.input(xx, xh, uh)
            return np.concatenate([problem.concrete.A @ xx + problem.concrete.B @ u,
                                   a.A @ xh + a.B @ uh, w1, np.zeros(mr)])

        from scipy.integrate import solve_ivp    # here: only the continuous-time reference needs it (a costly import)

        sol = solve_ivp(rhs, (seg.t0, seg.t1), z0, method="DOP853", t_eval=times, rtol=1e-11, atol=1e-12)
        states = sol.y.T
    else:
        F = _coupled_matrix(problem, cert, seg.mode)
        states = [expm(F * (times[0] - seg.t0)) @ z0]
        if times.size > 2:        # uniform grid inside the segment: one exponential for all its steps
            step = expm(F * opt.output_step)
            for _ in range(times.size - 2):
                states.append(step @ states[-1])
        if times.size > 1:
            states.append(expm(F * (times[-1] - times[-2])) @ states[-1])
    for tt, z in zip(times, states):
        xx, xh, w0, _ = unpack(z)
        uh = seg.mode.G @ xh + w0
        rec.add(float(tt), xx, xh, uh, _mode_rate(problem, seg.mode, xh, uh))
    return unpack(states[-1])[0].copy()


def _integrate_disturbed(problem: Problem, cert: Certificate, rec: _Recorder, seg: Segment, x: np.ndarray,
                        opt: SimOptions, drive: Drive) -> np.ndarray:
    """_integrate_segment with w held on pieces (drive.holds), recording the same samples. Unsaturated, each
    piece is exact, z(t_{i+1}) = e^{Fτ} z(t_i) + ∫_0^τ e^{Fσ} dσ [E; 0] w_i, and tested by the monitor against the
    closed loop's x-block A + B L_x (F is block triangular: x̂, û do not depend on x) (docs/robustness.md, (R5))."""
    n, nr, mr = problem.concrete.n, problem.abstract.n, problem.abstract.m
    mon = rec.monitor
    hold = min(opt.output_step, opt.step)
    out = StepGrid(0.0, opt.output_step).inside(seg.t0, seg.t1)
    rec_t = np.append(out, seg.t1)
    holds = drive.holds(seg.t0, seg.t1, hold)
    near = np.abs(holds[:, None] - np.append(rec_t, seg.t0)[None, :]).min(axis=1, initial=np.inf) <= 1e-9 * hold
    pts = np.union1d(rec_t, holds[~near])             # a hold point at a recorded sample is that sample
    recorded = set(rec_t.tolist())
    z = np.concatenate([x, seg.xhat0, seg.mode.u0, seg.mode.u1])
    N, nw = z.size, drive.E.shape[1]
    F = _coupled_matrix(problem, cert, seg.mode)
    Fa = np.zeros((N + nw,) * 2)
    Fa[:N, :N], Fa[:n, N:] = F, drive.E
    A_cl = F[:n, :n]
    cache: dict[float, np.ndarray] = {}
    t = seg.t0
    for tt in pts:
        xx, xh, w0 = z[:n], z[n:n + nr], z[n + nr:n + nr + mr]
        uh = seg.mode.G @ xh + w0
        w = drive.at(t, xx, xh, uh)
        tau = float(tt - t)
        if mon.saturate:
            z = _saturated_piece(problem, rec, seg, z, w, t, float(tt), drive)
        else:
            if tau not in cache:
                if len(cache) > 64:
                    cache.clear()
                cache[tau] = expm(Fa * tau)
            X = cache[tau]
            predicted = X[:N, :N] @ z
            z = predicted + X[:N, N:] @ w
            if mon.dist is not None:
                mon.judge_residual(float(tt), z[:n], predicted[:n], mon.residual_test(tau, A_cl),
                                   mon.assumption_steps + 1)     # continuous mode: k counts the pieces
        t = float(tt)
        if tt in recorded:
            xx, xh, w0 = z[:n], z[n:n + nr], z[n + nr:n + nr + mr]
            uh = seg.mode.G @ xh + w0
            rec.add(t, xx, xh, uh, _mode_rate(problem, seg.mode, xh, uh))
    return z[:n].copy()


def _saturated_piece(problem: Problem, rec: _Recorder, seg: Segment, z: np.ndarray, w: np.ndarray, t0: float,
                     t1: float, drive: Drive) -> np.ndarray:
    """One piece of the saturated loop (u = sat u_g is not linear: integrated numerically, not tested)."""
    from scipy.integrate import solve_ivp

    n, nr, mr = problem.concrete.n, problem.abstract.n, problem.abstract.m
    a, c = problem.abstract, problem.concrete
    Ew = drive.E @ w

    def rhs(_t: float, zz: np.ndarray) -> np.ndarray:
        xx, xh, w0, w1 = zz[:n], zz[n:n + nr], zz[n + nr:n + nr + mr], zz[n + nr + mr:]
        uh = seg.mode.G @ xh + w0
        u, _ = rec.monitor.input(xx, xh, uh)
        return np.concatenate([c.A @ xx + c.B @ u + Ew, a.A @ xh + a.B @ uh, w1, np.zeros(mr)])

    return solve_ivp(rhs, (t0, t1), z, method="DOP853", rtol=1e-11, atol=1e-12).y[:, -1]


BLOCK = 1024  # sampled mode: steps propagated at once between events (powers of the one-step map)


def _run_sampled(problem: Problem, rollout: AbstractRollout, monitor: RelationMonitor, rec: _Recorder,
                 x0: np.ndarray, t_end: float, opt: SimOptions, drive: Drive | None = None,
                 external: Plant | None = None) -> None:
    """Exact ZOH stepping, each step judged by the monitor as the interface judges it (the planner's interval
    bound and declared jumps, u from the monitor). Between events, where the loop is linear and u is not
    clipped, whole blocks of steps come from precomputed powers of the one-step map. With a disturbance
    signal every step is single: w_k = w(t_k) held with u_k, x_{k+1} = Φ x_k + Γ u_k + Γ_w w_k (LtiPlant.step).
    With an `external` plant (MuJoCo) every step is single too: x_{k+1} = external.step(u_k, h)."""
    c = problem.concrete
    lti = LtiPlant(c.A, c.B, drive.E if drive is not None else None)
    Phi, Gam = lti.matrices(opt.step)
    steps = int(round((t_end - rollout.t) / opt.step))
    grid = StepGrid(rollout.t, opt.step, steps)
    x = x0.copy()
    r = monitor.step(rollout.t, x, rollout.xhat, rollout.uhat, rollout.rate(), None, [])
    rec.add_step(r, x, rollout.xhat, rollout.uhat, rollout.rate(), float(np.linalg.norm(rollout.rate())))
    u = r.u
    powers: dict[bytes, np.ndarray] = {}
    k = 0
    gov = rollout.governor
    measured = gov is not None and gov.options.measures
    while k < steps:
        m = 0
        if drive is None and external is None:
            m, x, u = _sampled_block(problem, rollout, monitor, rec, x, u, grid, k, opt, Phi, Gam, powers)
        if m == 0:
            if gov is not None and measured:  # the planner sees V_g(t_k) on plant/state t_k before it computes k+1
                gov.observe(rollout.t, cf.simulation_function(monitor.cert, x, rollout.xhat, rollout.uhat))
            t_k, xhat_k, uhat_k = rollout.t, rollout.xhat, rollout.uhat
            segments, events = rollout.advance(grid.time_of(k + 1))
            rec.events += events
            bound = interval_bound(problem.abstract, segments)
            assert bound is not None, "an advance to a later t_{k+1} covers at least one segment"
            # w_k from the state at t_k (x̂, û before the advance: at t_k⁺)
            w = drive.at(t_k, x, xhat_k, uhat_k) if drive is not None else None
            x = lti.advance(x, u, opt.step, w) if external is None else external.step(u, opt.step)
            r = monitor.step(rollout.t, x, rollout.xhat, rollout.uhat, rollout.rate(), bound, step_jumps(events))
            rec.add_step(r, x, rollout.xhat, rollout.uhat, rollout.rate(), bound.rate)
            u = r.u
            m = 1
        k += m
        rec.report(rollout.t)


def _sampled_block(problem: Problem, rollout: AbstractRollout, monitor: RelationMonitor, rec: _Recorder,
                   x: np.ndarray, u: np.ndarray, grid: StepGrid, k: int, opt: SimOptions, Phi: np.ndarray,
                   Gam: np.ndarray, powers: dict[bytes, np.ndarray]) -> tuple[int, np.ndarray, np.ndarray]:
    """Propagate up to BLOCK steps with z_{k+i} = Gᵢ z_k; returns (steps taken, x, u). 0 when an event,
    a knot, clipping, or a fast abstract mode (scan step < h) needs the exact single step."""
    a, ctl, gov = problem.abstract, rollout.ctl, rollout.governor
    n, nr, mr = problem.concrete.n, a.n, a.m
    mode = rollout.mode
    cert = monitor.cert
    if gov is not None and (gov.options.measures or np.any(gov.withheld(rollout.t)) or np.any(gov.ddot)):
        return 0, x, u                                 # the governor acts at every step
    if monitor.saturate and monitor.input(x, rollout.xhat, rollout.uhat)[1]:
        return 0, x, u                                 # u_k itself is clipped: the powers assume it is not
    F = mode_matrix(a, mode)
    if float(np.abs(F[:nr, :nr]).sum(axis=1).max()) * opt.step > 0.05:
        return 0, x, u                                 # the rollout would scan inside a step: stay exact
    assert grid.steps is not None, "_run_sampled's grid has an end"
    knot = ctl.next_time_event(rollout.t)
    room = min(BLOCK, grid.steps - k, grid.index_before(knot) - k if np.isfinite(knot) else BLOCK)
    if room < 2:
        return 0, x, u
    key = F.tobytes() + opt.step.hex().encode()
    if key not in powers:
        Lx, Lxh, Lu = interface_gains(cert)
        E = expm(F * opt.step)
        G = np.zeros((n + F.shape[0],) * 2)
        G[:n, :n] = Phi + Gam @ Lx
        G[:n, n:n + nr] = Gam @ (Lxh + Lu @ mode.G)
        G[:n, n + nr:n + nr + mr] = Gam @ Lu
        G[n:, n:] = E
        stack = [G]
        for _ in range(BLOCK - 1):
            stack.append(G @ stack[-1])
        powers[key] = np.array(stack)
    z0 = np.concatenate([x, rollout.xhat, mode.u0, mode.u1])
    Z = powers[key][:room] @ z0
    xs, xh, w0, w1 = Z[:, :n], Z[:, n:n + nr], Z[:, n + nr:n + nr + mr], Z[:, n + nr + mr:]
    uh = xh @ mode.G.T + w0
    ok = np.ones(room, dtype=bool)
    for surf in ctl.surfaces(rollout.key):            # stop before any sample past a switching surface
        g0 = rollout.xhat[surf.component] - surf.threshold
        ok &= (xh[:, surf.component] - surf.threshold) * g0 > 0
    if monitor.saturate:
        ok &= np.linalg.norm(cf.interface_input(cert, xs, xh, uh), axis=1) <= problem.input_bound
    m = int(np.argmin(ok)) if not ok.all() else room
    if m < 1:
        return 0, x, u
    t = grid.time_of(k + 1 + np.arange(m))
    rate = (xh[:m] @ a.A.T + uh[:m] @ a.B.T) @ mode.G.T + w1[:m]
    starts = np.vstack([z0[n:], Z[:m - 1, n:]])        # ξ at the start of each step: the interval's sups
    sups = segment_sups(a, mode, starts, opt.step)
    judged = monitor.block(t, xs[:m], xh[:m], uh[:m], sups)
    if judged is not None:
        rec.add_rows(t, xs[:m], xh[:m], uh[:m], rate, sups[:, 0], *judged)
        u = judged[0][-1]
    else:
        for i in range(m):                             # a row needs the monitor's single-step path
            bound = IntervalBound(float(sups[i, 0]), float(sups[i, 1]), float(sups[i, 2]))
            r = monitor.step(float(t[i]), xs[i], xh[i], uh[i], rate[i], bound, [])
            rec.add_step(r, xs[i], xh[i], uh[i], rate[i], bound.rate)
            u = r.u
    rollout.resume(t[-1], Z[m - 1, n:])
    return m, xs[m - 1].copy(), u
