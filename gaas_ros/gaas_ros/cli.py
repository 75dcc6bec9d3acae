"""`gaas`: synthesize, verify, simulate and compare scenarios. Thin over core/."""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
from pathlib import Path
from typing import Any, Callable, Sequence

from .ros.options import BY_NAME, OPTIONS, Option, OptionError, governor_names

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")   # DDS stays on loopback

EXIT_OK, EXIT_FAIL, EXIT_INPUT, EXIT_INFEASIBLE = 0, 1, 2, 3


def _progress(enabled: bool) -> Callable[[int, int, str], None] | None:
    """A one-line progress display on a terminal (stderr), nothing otherwise."""
    if not (enabled and sys.stderr.isatty()):
        return None

    def show(done: int, total: int, message: str) -> None:
        end = "\n" if done >= total else ""
        sys.stderr.write(f"\r\033[K[{done}/{total}] {message}{end}")
        sys.stderr.flush()
    return show


def _emit(args: argparse.Namespace, payload: dict[str, Any], text: str) -> None:
    from .report import jsonable

    if args.json:
        print(json.dumps(jsonable(payload), indent=2, ensure_ascii=False))
    else:
        print(text)


def _verdict(args: argparse.Namespace, v: Any, passed: bool | None = None) -> int:
    """EXIT_OK or EXIT_FAIL; a failed certificate verdict also gets one stderr line naming the failed checks."""
    if not v.passed:
        print(f"gaas {args.command}: check failed: {v.failures()}", file=sys.stderr)
    return EXIT_OK if (v.passed if passed is None else passed) else EXIT_FAIL


def _load(args: argparse.Namespace):
    from .core.scenario import load_scenario

    return load_scenario(args.scenario)


def _synthesis_options(args: argparse.Namespace, base: Any) -> Any:
    from .core.synthesis_options import SynthesisOptions

    opts = base or SynthesisOptions()
    changes = {k: v for k, v in (("objective", args.objective), ("rate", args.rate),
                                 ("drift_fraction", args.drift_fraction), ("solver", args.solver),
                                 ("a1_range", tuple(args.a1_range) if args.a1_range else None)) if v is not None}
    return dataclasses.replace(opts, **changes)


def _disturbance_text(problem: Any, v: Any, rate: float | None) -> str:
    """The disturbance's bounds (docs/robustness.md), only when the scenario declares one ("" otherwise);
    `rate`: the ‖dû/dt‖ verify was given for the largest w̄ at a rate."""
    if problem.disturbance is None:
        return ""
    from .report import table

    b = v.bounds
    rows = [["r̄_w = ‖M^½ E‖", b.rbar_w], ["declared w̄ (‖w‖ ≤ w̄)", b.w_bar],
            ["its share r̄_w w̄ of r̄max", b.disturbance_drift], ["largest w̄ tolerated with û held", b.w_bar_max_held]]
    if b.w_bar_max_at_rate is not None:
        rows.append([f"largest w̄ tolerated at ‖dû/dt‖ = {rate:g}", b.w_bar_max_at_rate])
    return "\n\n" + table(rows, ["disturbance x' = Ax + Bu + Ew (docs/robustness.md)", "value"])


def _synthesis_label(opts: Any) -> str:
    if opts.objective == "max_disturbance":
        return f"largest w̄ at ‖dû/dt‖ = {opts.rate:g}"
    return "admissible ‖dû/dt‖" if opts.objective == "max_rate" else "ε"


def cmd_synthesize(args: argparse.Namespace) -> int:
    from .core.synthesis import PLATEAU_RTOL, synthesize
    from .report import certificate_text, verification_text

    sc = _load(args)
    opts = _synthesis_options(args, sc.synthesis)
    res = synthesize(sc.problem, opts, _progress(not args.json))
    v = res.verification
    label = _synthesis_label(opts)
    eps = "" if opts.objective == "min_epsilon" else f"ε = {res.problem.epsilon:.6g}, "
    text = "\n".join([f"scenario {sc.name}: synthesized ({opts.objective}, {label} = {res.objective_value:.6g}, "
                      f"{eps}b = {res.problem.input_bound:g})",
                      certificate_text(res.certificate), "", verification_text(v, res.problem.epsilon)])
    text += _disturbance_text(res.problem, v, opts.rate if opts.objective == "max_disturbance" else None)
    if res.a1_plateau:
        lo, hi = res.a1_plateau
        label = "w̄" if opts.objective == "max_disturbance" else label
        text += (f"\na1 search: a1 in [{lo:.4g}, {hi:.4g}] gives {label} within {PLATEAU_RTOL:.0%} of the best "
                 f"({res.solves} SDPs; untrusted solves are listed with --json, never followed)")
    if args.output:
        from .core.scenario import write_certified

        write_certified(sc.source, res.problem, res.certificate, args.output,
                        v.bounds.rbar_max if opts.drift_fraction < 1 else None)
        text += f"\nwrote {args.output}"
    payload = {"scenario": sc.name, "objective": opts.objective, "objective_value": res.objective_value,
               "epsilon": res.problem.epsilon, "certificate": res.certificate.to_dict(),
               "verification": v.to_dict(),
               "selection": {"pq_exact": res.selection.pq_exact, "sr_exact": res.selection.sr_exact,
                             "invariant_zero_at_zero": res.selection.invariant_zero_at_zero},
               "a1_plateau": list(res.a1_plateau) if res.a1_plateau else None,
               "a1_search": [{"a1": a, "value": val, "status": s} for a, val, s in res.trace]}
    if res.problem.disturbance is not None:      # the w̄ certified (max_disturbance) or declared
        payload["w_bar"] = res.problem.w_bar
        if opts.objective == "max_disturbance":
            payload["rate"] = opts.rate
    _emit(args, payload, text)
    return _verdict(args, v)


def _verified(sc: Any, args: argparse.Namespace) -> tuple[Any, Any, Any]:
    """(relation, verification, synthesis result or None): --rbar-max, if given, in place of the scenario's."""
    from .core.relation import Relation
    from .core.verification import verify

    resolved = sc.resolve(_progress(not args.json))
    problem, cert, rmax, syn = resolved.problem, resolved.cert, resolved.rbar_max, resolved.synthesis
    if getattr(args, "rbar_max", None) is not None:
        rmax = args.rbar_max
    form = getattr(args, "input_form", None) or sc.input_form
    # with a disturbance, the largest w̄ at the synthesis rate too (none is given without one: output unchanged)
    rate = sc.synthesis.rate if problem.disturbance is not None and sc.synthesis is not None else None
    v = verify(problem, cert, rbar_max=rmax, input_form=form, initial=sc.initial_state(), rate=rate)
    if syn is not None:
        v.notes.insert(0, "certificate synthesized from the scenario's synthesis options")
        v.notes.extend(syn.selection.notes)
    return Relation(problem, cert, rmax), v, syn


def cmd_verify(args: argparse.Namespace) -> int:
    from .report import certificate_text, verification_text

    from .core.sampled import sampled_certificate

    from .core.selection import invariant_zero_at_zero

    sc = _load(args)
    rel, v, _ = _verified(sc, args)
    problem, cert = rel.problem, rel.cert
    zero = invariant_zero_at_zero(problem.concrete)
    if zero:
        v.notes.append("the concrete system has an invariant zero at zero ([A B; C 0] loses rank at s = 0): the "
                       "Remark's system [A B; C 0][S; R] = [P B̂; 0] may have no exact solution, then r̄2 > 0 "
                       "and the drift budget must cover r̄2‖û‖ (config/examples/zero_at_zero.yaml)")
    text = (f"scenario {sc.name}\n" + certificate_text(cert) + "\n\n" + verification_text(v, problem.epsilon)
            + _disturbance_text(problem, v, sc.synthesis.rate if sc.synthesis is not None else None))
    sampled = None
    if v.passed:      # info only; it presumes the continuous certificate
        from .core.governor import jump_fraction

        v0, step = v.bounds.initial_value, sc.simulation.step
        f, how = jump_fraction(rel, step, sc.governor, v0)     # the run's, as the nodes take it
        sampled = sampled_certificate(rel, step, v0, f)
        text += (f"\nsampled-data check at simulation.step = {sampled.h:g} (info, docs/sampled_data.md): "
                 f"{'holds' if sampled.holds else 'FAILS'}, bound {sampled.worst_bound:.6g} against ε, jumps may "
                 f"use {sampled.jump_fraction:.6g} of the Corollary's allowance (the run's jump fraction, {how}; "
                 f"the largest certified here is {sampled.jump_fraction_certified:.6g}; `gaas max-step` for h*)")
    _emit(args, {"scenario": sc.name, "certificate": cert.to_dict(), "verification": v.to_dict(),
                 "invariant_zero_at_zero": zero, "sampled": sampled.to_dict() if sampled else None}, text)
    return _verdict(args, v)


def cmd_max_step(args: argparse.Namespace) -> int:
    from .core.sampled import max_step, sampled_certificate
    from .report import max_step_text, sampled_text

    sc = _load(args)
    rel, v, _ = _verified(sc, args)
    problem, rmax = rel.problem, rel.rbar_max
    if not v.passed:
        return _verdict(args, v)
    v0 = v.bounds.initial_value
    m = max_step(rel, v0, args.jump_fraction, lo=args.lo, hi=args.hi, tol=args.tol)
    configured = sampled_certificate(rel, sc.simulation.step, v0, args.jump_fraction)
    # the same computation (tolerance, scan) for every f, so the entry for --jump-fraction is h_star itself
    trade = [(f, m.h_star if f == args.jump_fraction else
              max_step(rel, v0, f, lo=args.lo, hi=args.hi, tol=args.tol).h_star)
             for f in (0.0, 0.25, 0.5, 0.75)]
    text = "\n".join([f"scenario {sc.name}: sampled-data certificate (ε = {problem.epsilon:g}, r̄max = {rmax:g})",
                      max_step_text(m, problem.epsilon), "",
                      "h* against the jump fraction f: " + ", ".join(
                          f"f = {f:g}: {'none' if h is None else f'{h:.4g}'}" for f, h in trade), "",
                      f"at the scenario's simulation.step = {sc.simulation.step:g}:", sampled_text(configured)])
    _emit(args, {"scenario": sc.name, "epsilon": problem.epsilon, "rbar_max": rmax, "v0": v0,
                 "jump_fraction": args.jump_fraction, "max_step": m.to_dict(),
                 "h_star": m.h_star, "configured_step": configured.to_dict(),
                 "trade_off": [{"jump_fraction": f, "h_star": h} for f, h in trade]}, text)
    return EXIT_OK if m.h_star is not None else EXIT_FAIL


def _sim_options(sc: Any, args: argparse.Namespace) -> Any:
    changes = {k: v for k, v in (("mode", args.mode), ("step", args.step), ("duration", args.duration))
               if v is not None}
    if args.saturate:
        changes["saturate"] = True
    return dataclasses.replace(sc.simulation, **changes)


def _governor(sc: Any, args: argparse.Namespace) -> Any:
    """The scenario's governor with --governor / --governor-margin / --governor-fraction applied (an error in
    one names its flag)."""
    flags = governor_names(lambda o: o.flag)
    gov = sc.governor.overridden(args.governor, args.governor_margin, args.governor_fraction, flags)
    if args.governor_margin:
        gov.check_mode(args.mode or sc.simulation.mode, flags["margin"])
    return gov


def _sim_inputs(sc: Any, args: argparse.Namespace) -> tuple[Any, ...]:
    """(relation, verification, initial state, options, governor) of a simulation command."""
    from .core.simulation import Initial

    rel, v, _ = _verified(sc, args)
    x0, xh0, _ = sc.initial_state()
    return rel, v, Initial(x0, xh0, sc.initial.t0), _sim_options(sc, args), _governor(sc, args)


def _run(sc: Any, args: argparse.Namespace, with_baseline: bool) -> tuple[Any, list[Any], Any]:
    from .core.baseline import baseline_certificate, baseline_rbar_max
    from .core.relation import Relation
    from .core.simulation import simulate
    from .core.verification import verify

    from .core.plants import make_plant

    rel, v, init, opts, gov = _sim_inputs(sc, args)
    problem, cert = rel.problem, rel.cert
    signal = sc.disturbance_signal
    plant = (lambda: make_plant(sc)) if sc.plant.type != "lti" else (lambda: None)   # a MuJoCo plant per run
    results = [simulate(rel, sc.controller, init, opts, "gaas", _progress(not args.json), gov, signal, plant())]
    baseline = None
    if with_baseline:
        cert_b = baseline_certificate(problem, cert)
        rmax_b = baseline_rbar_max(problem, cert_b)
        baseline = (cert_b, verify(problem, cert_b, rbar_max=rmax_b, input_form=v.bounds.input_form,
                                   initial=sc.initial_state()))
        results.append(simulate(Relation(problem, cert_b, rmax_b), sc.controller, init, opts, "baseline",
                                governor=gov, signal=signal, plant=plant()))
    return (problem, cert, v), results, baseline


def _sim_payload(results: list[Any]) -> list[dict[str, Any]]:
    return [{"summary": r.summary(), "jumps": [j.to_dict() for j in r.jumps],
             "governor_limits": [dataclasses.asdict(g) for g in r.limits]} for r in results]


def _plots(args: argparse.Namespace, sc: Any, results: list[Any], with_input: bool = False) -> list[str]:
    if not args.plot:
        return []
    from .plotting import plot_results

    return [str(p) for p in plot_results(results, args.plot, sc.name, with_input)]


def _sim_ok(s: dict[str, Any]) -> bool:
    from .core.monitor import violations

    return not violations(s["epsilon"], s["max_V"], s["max_output_error"], s["jumps_apriori_failed"],
                          s["rbar_violations"], s["max_input_norm"], s["input_bound"], s.get("mismatch_first_t"))


def cmd_simulate(args: argparse.Namespace) -> int:
    from .report import jumps_text, limits_text, simulation_text

    sc = _load(args)
    (problem, cert, v), results, _ = _run(sc, args, with_baseline=False)
    plots = _plots(args, sc, results)
    s = results[0].summary()
    text = "\n".join([f"scenario {sc.name}: certificate verdict {'PASS' if v.passed else 'FAIL'}",
                      simulation_text(results), "", jumps_text(results[0])]
                     + (["", limits_text(results[0])] if results[0].governor else []) + [f"wrote {p}" for p in plots])
    _emit(args, {"scenario": sc.name, "verification": v.to_dict(), "simulation": _sim_payload(results)[0],
                 "plots": plots}, text)
    return _verdict(args, v, v.passed and _sim_ok(s))


def cmd_compare(args: argparse.Namespace) -> int:
    from .core.baseline import baseline_epsilon
    from .report import jumps_text, simulation_text, table

    if args.against == "governor":
        return _compare_governors(args)
    sc = _load(args)
    (problem, cert, v), results, (cert_b, v_b) = _run(sc, args, with_baseline=True)
    plots = _plots(args, sc, results)
    g, b = (r.summary() for r in results)
    eps_b = baseline_epsilon(problem, cert_b)
    rows = [["certificate verdict", v.passed, v_b.passed],
            ["r̄2 (‖M^½(AS + BR − PB̂)‖)", v.bounds.rbar2, v_b.bounds.rbar2],
            ["r̄3 (‖M^½ S‖)", v.bounds.rbar3, v_b.bounds.rbar3],
            ["smallest ε its bound certifies", v.bounds.drift_level, eps_b],
            ["max ‖y − ŷ‖ in simulation", g["max_output_error"], b["max_output_error"]],
            [f"‖y − ŷ‖ ≤ ε = {problem.epsilon:g}", g["output_error_within_epsilon"], b["output_error_within_epsilon"]]]
    text = "\n".join([f"scenario {sc.name}: gAAS against Girard & Pappas 2009 (S = 0), same M, K",
                      "baseline R = " + str(cert_b.R.tolist()), table(rows, ["", "gAAS", "baseline"]), "",
                      simulation_text(results), "", jumps_text(results[0])] + [f"wrote {p}" for p in plots])
    _emit(args, {"scenario": sc.name,
                 "gaas": {"certificate": cert.to_dict(), "verification": v.to_dict(),
                          "simulation": _sim_payload(results)[0]},
                 "baseline": {"certificate": cert_b.to_dict(), "verification": v_b.to_dict(),
                              "certified_epsilon": eps_b, "simulation": _sim_payload(results)[1]},
                 "plots": plots}, text)
    return _verdict(args, v, v.passed and _sim_ok(g))


def _compare_governors(args: argparse.Namespace) -> int:
    """The scenario under each governor policy (same certificate, margin and step); the verdict is the
    chosen policy's (--governor, else the scenario's)."""
    from .core.governor import POLICIES, GovernorOptions
    from .core.simulation import simulate
    from .report import jumps_text, limits_text, simulation_text

    sc = _load(args)
    rel, v, init, opts, chosen = _sim_inputs(sc, args)
    results = [simulate(rel, sc.controller, init, opts, f"governor {p}", _progress(not args.json),
                        GovernorOptions(p, chosen.margin), sc.disturbance_signal) for p in POLICIES]
    plots = _plots(args, sc, results, with_input=True)
    text = "\n".join([f"scenario {sc.name}: the abstract planner's jump governor, off / clip / spread "
                      f"(margin {chosen.margin})", simulation_text(results), "", jumps_text(results[0]), "",
                      limits_text(results[-1])]
                     + [f"wrote {p}" for p in plots])
    _emit(args, {"scenario": sc.name, "verification": v.to_dict(), "plots": plots,
                 "simulations": dict(zip(POLICIES, _sim_payload(results)))}, text)
    return _verdict(args, v, v.passed and _sim_ok(results[POLICIES.index(chosen.policy)].summary()))


def cmd_linearize(args: argparse.Namespace) -> int:
    """A, B of a MuJoCo model about an operating point, the mismatch estimate w̄, a scenario skeleton (docs/mujoco.md)."""
    import numpy as np
    import yaml

    from .core import linearize as lin
    from .core.errors import InputError
    from .core.systems import as_positive
    from .report import table

    f = lin.Dynamics(args.model, tuple(args.state), tuple(args.input), args.qpos, args.qvel, args.ctrl)
    if args.certified:
        return _certified_mismatch(args, f)
    if not args.output:
        raise InputError("--output: required (the scenario skeleton to write), unless --certified is given")
    A, B = lin.linearize(f)
    C = (lin.parse_matrix(args.output_C, "--output-C", f.n) if args.output_C is not None
         else np.eye(f.n)[:1])            # default: the first joint's qpos
    widths = np.broadcast_to(np.asarray(args.box, float), (f.n,)) if len(args.box) in (1, f.n) else None
    if widths is None or np.any(widths < 0) or not np.all(np.isfinite(widths)):
        raise InputError(f"--box: expected 1 or {f.n} non-negative half-widths, got {args.box}")
    if args.samples < 1:
        raise InputError(f"--samples: expected a positive number of samples, got {args.samples}")
    for key, value in (("--input-bound", args.input_bound), ("--epsilon", args.epsilon), ("--step", args.step)):
        as_positive(value, key)
    if not args.margin >= 1:
        raise InputError(f"--margin: expected a safety factor ≥ 1, got {args.margin}")
    sampled = lin.mismatch_estimate(f, A, B, widths, args.input_bound, args.samples, args.seed)
    w_bar = args.margin * sampled
    out = Path(args.output)
    data = lin.scenario_skeleton(f, A, B, C, w_bar, args.epsilon, args.input_bound, args.step, out)
    header = (f"# gaas linearize {Path(args.model).name}: A, B by central differences of qacc (mj_forward) at the "
              f"operating point x0 = {f.x0.tolist()}, u0 = {f.u0.tolist()}.\n"
              f"# disturbance.bound = {args.margin:g} × {sampled:.6g}, the largest ‖f(x, u) − A x − B u‖ over "
              f"{args.samples} samples of the box x0 ± {widths.tolist()} (and its vertices) with ‖u − u0‖ ≤ "
              f"{args.input_bound:g}.\n# An estimate, not a proof: the assumption monitor tests it on every step of "
              f"a run (docs/mujoco.md).\n")
    out.write_text(header + yaml.safe_dump(data, sort_keys=False, allow_unicode=True))
    text = "\n".join([f"{f.path.name}: x = {', '.join(f.joints)} (qpos, then qvel), u = {', '.join(f.actuators)}",
                      table([[f"A[{i}]", "  ".join(f"{v: .6g}" for v in row)] for i, row in enumerate(A)]
                            + [[f"B[{i}]", "  ".join(f"{v: .6g}" for v in row)] for i, row in enumerate(B)],
                            ["continuous-time model (central differences)", "row"]),
                      f"largest sampled mismatch ‖f − Ax − Bu‖ = {sampled:.6g}; declared w̄ = {w_bar:.6g} "
                      f"(× {args.margin:g})", f"wrote {out}"])
    _emit(args, {"A": A, "B": B, "C": C, "x0": f.x0, "u0": f.u0, "sampled_mismatch": sampled, "w_bar": w_bar,
                 "margin": args.margin, "output": str(out)}, text)
    return EXIT_OK


def _certified_mismatch(args: argparse.Namespace, f: Any) -> int:
    """gaas linearize --certified SCENARIO: the mismatch sampled on that scenario's certified set against its w̄."""
    from .core import linearize as lin
    from .core.errors import InputError
    from .core.scenario import load_scenario

    sc = load_scenario(args.certified)
    resolved = sc.resolve(_progress(not args.json))
    problem, cert = resolved.problem, resolved.cert
    if (problem.concrete.n, problem.concrete.m) != (f.n, f.m):
        raise InputError(f"--certified: {args.certified} has n = {problem.concrete.n}, m = {problem.concrete.m}; "
                         f"the model's selection n = {f.n}, m = {f.m}")
    sampled = lin.certified_mismatch(f, problem, cert, args.samples, args.seed)
    ok = args.margin * sampled <= problem.w_bar
    text = (f"{sc.name}: largest ‖f(x, u) − A x − B u‖ sampled on V_g ≤ ε with u = u_g: {sampled:.6g} "
            f"({args.samples} samples); × {args.margin:g} = {args.margin * sampled:.6g} "
            f"{'≤' if ok else '>'} declared w̄ = {problem.w_bar:.6g} (an estimate, not a proof)")
    _emit(args, {"scenario": sc.name, "sampled_mismatch": sampled, "margin": args.margin, "w_bar": problem.w_bar,
                 "covered": ok}, text)
    return EXIT_OK if ok else EXIT_FAIL


def cmd_launch(args: argparse.Namespace) -> int:
    from .launcher import Launch

    if args.plot and not args.record:
        raise _input_error("--plot needs --record FILE.mcap (the figures are drawn from the recording)")
    options = {o.name: getattr(args, o.name) for o in OPTIONS if not o.positional}
    code = Launch(args.scenario, options, quiet=args.quiet, fail_on_violation=args.fail_on_violation,
                  json_output=args.json).run()
    if args.plot and code == 0:
        from .bag.tools import plot

        for p in plot(args.record, args.plot):
            print(f"wrote {p}")
    return code


def _input_error(text: str) -> Exception:
    from .core.errors import InputError

    return InputError(text)


def cmd_run(args: argparse.Namespace) -> int:
    from .entry import run_node      # installs the nodes' signal handling (ros/stopping.py) first

    return run_node(args.node, [args.node, *args.node_args])


def cmd_bag(args: argparse.Namespace) -> int:
    from .bag import tools

    if args.bag_command == "record":
        from .bag.recorder import main as record_main

        return record_main([*args.topics, "-o", args.output])
    if args.bag_command == "info" and args.recover or args.bag_command == "recover":
        from .bag import recover

        if args.bag_command == "info":
            print(recover.report(recover.scan(args.file), args.file))
        else:
            out = args.output or str(Path(args.file).with_suffix("")) + ".recovered.mcap"
            print(recover.report(recover.recover(args.file, out), args.file, out))
    elif args.bag_command == "info":
        print(tools.info_text(args.file))
    elif args.bag_command == "play":
        tools.play(args.file, rate=args.rate, topics=args.topics, clock=args.clock, delay=args.delay,
                   wait_subscribers=args.wait_subscribers)
    elif args.bag_command == "plot":
        for p in tools.plot(args.file, args.output, args.scenario):
            print(f"wrote {p}")
    elif args.bag_command == "export":
        for p in tools.export_csv(args.file, args.csv):
            print(f"wrote {p}")
    return EXIT_OK


def cmd_topic(args: argparse.Namespace) -> int:
    from .ros import graph_tools

    if args.topic_command == "list":
        print(graph_tools.topic_list(args.show_types))
    elif args.topic_command == "echo":
        n = graph_tools.echo(args.topic, once=args.once, as_csv=args.csv, count=args.count, wait=args.wait,
                             timeout=args.timeout)
        return EXIT_OK if n else EXIT_FAIL
    elif args.topic_command == "hz":
        graph_tools.hz(args.topic, window=args.window, reports=args.reports, wait=args.wait)
    return EXIT_OK


def cmd_node(args: argparse.Namespace) -> int:
    from .ros import graph_tools

    print(graph_tools.node_list())
    return EXIT_OK


def _option_argument(s: argparse.ArgumentParser, o: Option) -> None:
    """`--name` of run option `o`: its type, accepted values, default and help (ros/options.py)."""
    def value(text: str) -> object:
        try:
            return o.check(text)
        except OptionError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    value.__name__ = o.kind.__name__
    if o.positional:
        s.add_argument(o.name, type=value, help=o.help().replace("%", "%%"))
        return
    s.add_argument(o.flag, type=value, default=o.check(o.default) if o.default else None,
                   metavar=o.metavar or ("{" + ",".join(o.choices) + "}" if o.choices else None),
                   help=o.help().replace("%", "%%"))


def _governor_args(s: argparse.ArgumentParser) -> None:
    for name in ("governor", "governor_margin", "governor_fraction"):
        _option_argument(s, BY_NAME[name])


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="gaas", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)

    def common(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("scenario", help="scenario YAML file (see config/)")
        sp.add_argument("--json", action="store_true", help="print one JSON object instead of tables")

    def cert_opts(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--rbar-max", type=float, help="drift budget r̄max (default: the scenario's, else a1 ε / 2)")
        sp.add_argument("--input-form", choices=("exact", "paper"), help="input bound the verdict uses")

    s = sub.add_parser("synthesize", help="synthesize (M, K, a1) and P, Q, R, S, then verify")
    common(s)
    s.add_argument("--objective", choices=("max_rate", "min_epsilon", "max_disturbance"),
                   help="max_disturbance: the largest w̄ (‖w‖ ≤ w̄, x' = Ax + Bu + Ew) at --rate")
    s.add_argument("--rate", type=float, help="for min_epsilon and max_disturbance: the ‖dû/dt‖ to admit")
    s.add_argument("--drift-fraction", type=float, help="r̄max = fraction · a1 ε / 2 (the rest is for jumps)")
    s.add_argument("--a1-range", type=float, nargs=2, metavar=("LOW", "HIGH"))
    s.add_argument("--solver", choices=("clarabel", "scs"))
    s.add_argument("--output", "-o", help="write the scenario with the synthesized certificate to this YAML file")
    s.set_defaults(func=cmd_synthesize)

    s = sub.add_parser("verify", help="check every condition of Assumption 4.1 and Thm 4.2")
    common(s)
    cert_opts(s)
    s.set_defaults(func=cmd_verify)

    s = sub.add_parser("max-step", help="largest zero-order-hold step h at which the sampled loop keeps V_g ≤ ε")
    common(s)
    cert_opts(s)
    s.add_argument("--jump-fraction", type=float, default=0.5, metavar="F",
                   help="jumps admitted with ‖M^½Sδ‖ ≤ F (ε − ω(τ⁻)) (default 0.5; 0: rate only)")
    s.add_argument("--lo", type=float, default=1e-4, help="smallest step scanned [s] (default 1e-4)")
    s.add_argument("--hi", type=float, default=10.0, help="largest step scanned [s] (default 10)")
    s.add_argument("--tol", type=float, default=1e-3, help="relative bisection tolerance on h* (default 1e-3)")
    s.set_defaults(func=cmd_max_step)

    for name, func, text in (("simulate", cmd_simulate, "simulate the hierarchical loop offline"),
                             ("compare", cmd_compare, "simulate gAAS and the Girard & Pappas 2009 baseline")):
        s = sub.add_parser(name, help=text)
        common(s)
        cert_opts(s)
        s.add_argument("--mode", choices=("continuous", "sampled"))
        s.add_argument("--step", type=float, help="sampled mode: zero-order-hold step h")
        s.add_argument("--duration", type=float)
        s.add_argument("--saturate", action="store_true", help="clip u at b and report it")
        s.add_argument("--plot", metavar="DIR", help="write PNG figures into DIR")
        _governor_args(s)
        if name == "compare":
            s.add_argument("--against", choices=("baseline", "governor"), default="baseline",
                           help="baseline: gAAS beside Girard & Pappas 2009; governor: off, clip and spread")
        s.set_defaults(func=func)

    s = sub.add_parser("linearize", help="linearize a MuJoCo model and write a scenario skeleton with a w̄ estimate")
    s.add_argument("model", help="MJCF model file (.xml)")
    s.add_argument("--state", nargs="+", required=True, metavar="JOINT",
                   help="hinge/slide joints of x: x = their qpos, then their qvel, in this order")
    s.add_argument("--input", nargs="+", required=True, metavar="ACTUATOR", help="actuators of u, in this order")
    s.add_argument("--qpos", type=float, nargs="+", help="operating point: all nq qpos (default: keyframe 0, else qpos0)")
    s.add_argument("--qvel", type=float, nargs="+", help="operating point: all nv qvel (default: keyframe 0, else 0)")
    s.add_argument("--ctrl", type=float, nargs="+", help="operating point: all nu ctrl (default: keyframe 0, else 0)")
    s.add_argument("--output-C", metavar="ROWS", help="output matrix C as YAML rows, e.g. '[[1, 0, 0, 0]]' "
                   "(default: the first joint's qpos)")
    s.add_argument("--epsilon", type=float, default=0.1, help="the scenario's ε (default 0.1)")
    s.add_argument("--input-bound", type=float, default=10.0, help="b: ‖u‖ ≤ b, also the sampled u (default 10)")
    s.add_argument("--box", type=float, nargs="+", default=[0.1], metavar="H",
                   help="half-widths of the sampled state box around x0 (1 or n values; default 0.1)")
    s.add_argument("--samples", type=int, default=4000, help="sampled (x, u) pairs (default 4000)")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--margin", type=float, default=1.5, help="w̄ = margin × the largest sampled mismatch (default 1.5)")
    s.add_argument("--step", type=float, default=0.01, help="the scenario's control step h (default 0.01)")
    s.add_argument("--output", "-o", help="scenario skeleton to write (YAML; required unless --certified)")
    s.add_argument("--certified", metavar="SCENARIO", help="instead: sample the mismatch on SCENARIO's certified "
                   "set (V_g ≤ ε, u = u_g) and compare margin × it with its declared w̄ (exit 1 if larger)")
    s.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    s.set_defaults(func=cmd_linearize)

    s = sub.add_parser("launch", help="run planner, interface, plant (and recorder) as ROS 2 processes")
    for o in OPTIONS:
        _option_argument(s, o)
    s.add_argument("--plot", metavar="DIR", help="after the run, draw the figures from the recording into DIR")
    s.add_argument("--quiet", action="store_true", help="do not echo the nodes' output")
    s.add_argument("--fail-on-violation", action="store_true",
                   help="exit 1 when the interface reports ε exceeded, a failed jump, r̄ > r̄max or a mismatch beyond "
                   "w̄ (as `gaas simulate`)")
    s.add_argument("--json", action="store_true",
                   help="print the summary as one JSON object on stdout (the nodes' output goes to stderr)")
    s.set_defaults(func=cmd_launch)

    s = sub.add_parser("run", help="run one node (what `ros2 run gaas_ros NODE` does)")
    s.add_argument("node", choices=("abstract_planner", "interface", "plant_simulator", "recorder"))
    s.add_argument("node_args", nargs=argparse.REMAINDER, help="--ros-args -p scenario:=FILE …")
    s.set_defaults(func=cmd_run)

    bag = sub.add_parser("bag", help="record, inspect, replay, plot and export MCAP recordings")
    bsub = bag.add_subparsers(dest="bag_command", required=True)
    b = bsub.add_parser("record", help="record topics (default: all) to a rosbag2-compatible MCAP")
    b.add_argument("topics", nargs="*")
    b.add_argument("-o", "--output", required=True)
    b = bsub.add_parser("info", help="topics, types, counts, duration")
    b.add_argument("file")
    b.add_argument("--recover", action="store_true",
                   help="scan a damaged or truncated file record by record and report what can be salvaged")
    b = bsub.add_parser("recover", help="write the complete messages of a truncated recording to a new MCAP")
    b.add_argument("file")
    b.add_argument("-o", "--output", help="output file (default: FILE.recovered.mcap)")
    b = bsub.add_parser("play", help="republish with the recorded timing")
    b.add_argument("file")
    b.add_argument("--rate", type=float, default=1.0)
    b.add_argument("--topics", nargs="+")
    b.add_argument("--clock", action="store_true", help="publish /clock from the recorded time")
    b.add_argument("--delay", type=float, default=1.0, help="seconds to wait before playing")
    b.add_argument("--wait-subscribers", type=int, default=0, metavar="N",
                   help="first wait until every played topic has N subscribers")
    b = bsub.add_parser("plot", help="the paper's figures from a recording")
    b.add_argument("file")
    b.add_argument("-o", "--output", required=True, metavar="DIR")
    b.add_argument("--scenario", help="scenario file, if the recording has none embedded")
    b = bsub.add_parser("export", help="one CSV per topic")
    b.add_argument("file")
    b.add_argument("--csv", required=True, metavar="DIR")
    bag.set_defaults(func=cmd_bag)

    topic = sub.add_parser("topic", help="inspect live topics")
    tsub = topic.add_subparsers(dest="topic_command", required=True)
    t = tsub.add_parser("list")
    t.add_argument("-t", "--show-types", action="store_true")
    t = tsub.add_parser("echo")
    t.add_argument("topic")
    t.add_argument("--once", action="store_true")
    t.add_argument("--csv", action="store_true")
    t.add_argument("--count", type=int)
    t.add_argument("--wait", type=float, default=10.0, help="seconds to wait for the topic to appear")
    t.add_argument("--timeout", type=float, help="give up after this many seconds")
    t = tsub.add_parser("hz")
    t.add_argument("topic")
    t.add_argument("--window", type=float, default=1.0, help="seconds per report")
    t.add_argument("--reports", type=int, help="stop after this many reports")
    t.add_argument("--wait", type=float, default=10.0)
    topic.set_defaults(func=cmd_topic)

    node = sub.add_parser("node", help="inspect live nodes")
    nsub = node.add_subparsers(dest="node_command", required=True)
    nsub.add_parser("list")
    node.set_defaults(func=cmd_node)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    from .core.errors import InfeasibleError, InputError, GaasError

    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except InputError as exc:
        print(f"gaas {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except InfeasibleError as exc:
        print(f"gaas {args.command}: infeasible: {exc}", file=sys.stderr)
        return EXIT_INFEASIBLE
    except GaasError as exc:
        print(f"gaas {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_FAIL
    except KeyboardInterrupt:
        print(f"gaas {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:            # `gaas … | head`: the reader left; say nothing more
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
