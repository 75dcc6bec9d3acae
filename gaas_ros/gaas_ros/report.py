"""Human-readable tables and JSON-ready dicts for the CLI (no math here: values come from core)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .core.certificate import Certificate
from .core.monitor import mismatch_count
from .core.sampled import MaxStep, SampledCertificate
from .core.simulation import SimulationResult
from .core.verification import Verification


def jsonable(obj: Any) -> Any:
    """numpy → lists/floats; ±inf and nan → the strings 'inf', '-inf', 'nan' (JSON has no such numbers)."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer, int)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        x = float(obj)
        return x if math.isfinite(x) else ("nan" if math.isnan(x) else ("inf" if x > 0 else "-inf"))
    return obj


def fmt(x: Any, digits: int = 6) -> str:
    if isinstance(x, (bool, np.bool_)):
        return "yes" if x else "no"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, (float, np.floating)):
        return f"{float(x):.{digits}g}"
    if x is None:
        return "-"
    return str(x)


def table(rows: list[list[Any]], header: list[str] | None = None) -> str:
    cells = [[fmt(c) for c in r] for r in ([header] if header else []) + rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(cells[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in cells]
    if header:
        lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def matrix(M: np.ndarray) -> str:
    return "[" + "; ".join(" ".join(f"{v:.6g}" for v in row) for row in np.atleast_2d(M)) + "]"


def certificate_text(cert: Certificate) -> str:
    return "\n".join(f"  {k:<3}= {matrix(getattr(cert, k))}" for k in ("M", "K", "P", "Q", "R", "S")) + \
        f"\n  a1 = {cert.a1:.6g}"


def verification_text(v: Verification, epsilon: float) -> str:
    b = v.bounds
    rows = [[c.name, c.source, c.value, c.tolerance, ("PASS" if c.passed else "FAIL") + ("" if c.in_verdict else " (info)")]
            for c in v.checks]
    out = [table(rows, ["check", "source", "value", "tolerance", "result"]), ""]
    out.append(table([
        ["r̄1  (eq. linear bounded var1)", b.rbar1],
        ["r̄2  (eq. linear bounded var2)", b.rbar2],
        ["r̄3  (eq. linear bounded var3)", b.rbar3],
        ["largest a1 for this M, K", b.largest_a1],
        [f"r̄max ({b.rbar_max_source})", b.rbar_max],
        ["drift level 2 r̄max / a1", b.drift_level],
        ["left of ε for jumps: ε − 2 r̄max / a1", b.jump_room],
        ["admissible ‖dû/dt‖ with this r̄max", b.rate_bound],
        ["admissible ‖dû/dt‖ with the whole budget a1 ε / 2", b.rate_bound_full_budget],
        ["admissible jump ‖δ‖ once settled: (ε − 2 r̄max/a1) / r̄3", b.jump_norm_allowance],
        ["V_g(t0)", b.initial_value],
        ["admissible first jump ‖δ‖ at t0: (ε − V_g(t0)) / r̄3", b.jump_norm_allowance_at_t0],
        ["input bound, paper: ‖K‖ε/√λmin(M) + ‖Q‖‖x̂‖ + ‖R‖‖û‖", b.input_bound_paper],
        ["input bound, exact: ε√λmax(K M⁻¹ Kᵀ) + ‖Q‖‖x̂‖ + ‖R‖‖û‖", b.input_bound_exact],
        ["input bound used by the verdict", b.input_form],
    ], ["bound", "value"]))
    out += ["", f"verdict: {'PASS' if v.passed else 'FAIL'} (ε = {epsilon:g})"]
    out += [f"note: {n}" for n in v.notes]
    return "\n".join(out)


def simulation_text(results: list[SimulationResult]) -> str:
    keys = [("max ‖y − ŷ‖", "max_output_error"), ("‖y − ŷ‖ ≤ ε", "output_error_within_epsilon"),
            ("max V_g", "max_V"), ("V_g ≤ ε", "V_within_epsilon"), ("max ‖u‖", "max_input_norm"),
            ("‖u‖ ≤ b", "input_within_bound"), ("saturated samples", "saturated_samples"),
            ("max ‖dû/dt‖ (sampled: over each interval)", "max_rate"), ("max r̄(t)", "max_rbar"),
            ("r̄max", "rbar_max"), ("samples with r̄ > r̄max", "rbar_violations"), ("jumps", "jumps"),
            ("undeclared jumps", "undeclared_jumps"),
            ("jump fraction f of the a-priori check", "monitor_jump_fraction"),
            ("jumps passed (a-priori, propagated ω)", "jumps_apriori_passed"),
            ("jumps failed (a-priori, propagated ω)", "jumps_apriori_failed"),
            ("jumps passed by the literal Corollary", "jumps_literal_passed"),
            ("jumps with V_g(τ⁻) + ‖M^½Sδ‖ > ε", "jumps_measured_failed"), ("samples", "samples"),
            ("governor (margin)", "governor"), ("jumps limited by the governor", "jumps_limited"),
            ("ramps limited by the governor", "rates_limited"),
            ("governor releases", "releases"), ("‖d‖ still withheld at the end", "withheld_at_end")]
    sums = [r.summary() for r in results]
    for s in sums:
        if s.get("governor_margin"):
            s["governor"] = f"{s['governor']} ({s['governor_margin']})"
        if "mismatch_steps" in s:         # a declared disturbance: the assumption test (docs/robustness.md, (R5))
            s["mismatch_row"] = mismatch_count(s)
    if any("mismatch_steps" in s for s in sums):
        keys += [("declared w̄", "w_bar"), ("r̄max − r̄_w w̄ (r̄ judged against it)", "signal_budget"),
                 ("mismatch beyond w̄ at steps", "mismatch_row"), ("max realized mismatch (smallest w̄ consistent)",
                                                                   "max_mismatch"), ("verdict", "verdict")]
    rows = [[label] + [s.get(k, "-") for s in sums] for label, k in keys]
    return table(rows, ["simulation (" + results[0].mode + f", ε = {results[0].epsilon:g})"]
                 + [s["label"] for s in sums])


def jumps_text(result: SimulationResult, limit: int = 12) -> str:
    rows = [[j.t, j.delta[0] if len(j.delta) == 1 else j.delta, j.size, j.omega_literal, j.omega, j.v_minus,
             j.v_plus, "PASS" if j.apriori_ok else "FAIL", "PASS" if j.literal_ok else "FAIL"]
            for j in result.jumps[:limit]]
    if not rows:
        return f"{result.label}: no jumps of û"
    more = f"\n… {len(result.jumps) - limit} more" if len(result.jumps) > limit else ""
    f = result.jumps[0].fraction
    judged = "" if f == 1 else f", judged at jump fraction f = {f:.6g} of ε − ω(τ⁻)"
    return f"jumps of û ({result.label}{judged}):\n" + table(
        rows, ["τ", "δ", "‖M^½Sδ‖", "ω literal", "ω propagated", "V_g(τ⁻)", "V_g(τ⁺)", "a-priori", "literal"]) + more


def limits_text(result: SimulationResult, limit: int = 12) -> str:
    """Every jump (sizes ‖M^{1/2} S δ‖, allowance f (ε − ω_f)) and ramp (rates, allowance the rate bound)
    the governor limited."""
    if result.governor is None:
        return f"{result.label}: no governor"
    rows = [[g.kind, g.t, g.wanted, g.applied, g.allowance, g.withheld] for g in result.limits[:limit]]
    if not rows:
        return f"{result.label}: the governor limited no jump"
    more = f"\n… {len(result.limits) - limit} more" if len(result.limits) > limit else ""
    return f"jumps limited by the governor ({result.label}):\n" + table(
        rows, ["", "τ", "wanted", "applied", "allowance", "‖d‖ withheld"]) + more


def sampled_text(s: SampledCertificate) -> str:
    """The sampled-data certificate at one step (docs/sampled_data.md)."""
    rows = [["step h", s.h],
            ["contraction ρ = ‖Φ + ΓK‖_M (S3)", s.contraction],
            ["intersample gain G = sup_s ‖Φ(s) + Γ(s)K‖_M (S6)", s.intersample_gain],
            ["drift over one step c(h) (S7)", s.intersample_drift],
            ["sampled drift level at samples c/(1 − ρ) (S4)", s.sampled_drift_level],
            ["sampled drift level between samples G c/(1 − ρ) + c (S8)", s.drift_level],
            ["continuous drift level 2 r̄max / a1", s.continuous_drift_level],
            ["jump gain J (S9) / envelope κ (S10)", f"{fmt(s.jump_gain)} / {fmt(s.jump_envelope)}"],
            ["admissible ‖dû/dt‖", s.rate_bound],
            ["jumps admitted: ‖M^½Sδ‖ ≤ f (ε − ω(τ⁻)), f =", s.jump_fraction],
            ["largest f certified at this h (S14)", s.jump_fraction_certified],
            ["worst bound on V_g, all t (S13)", s.worst_bound],
            ["reached at t − t0", s.worst_time],
            ["dominant term", s.dominant + " (" + ", ".join(f"{k} {v:.4g}" for k, v in s.terms.items()) + ")"]]
    out = [table(rows, ["sampled-data certificate", "value"]),
           f"sampled check at h = {s.h:g}: {'HOLDS' if s.holds else 'FAILS'} (ε = {s.epsilon:g})"]
    return "\n".join(out + [f"note: {n}" for n in s.notes])


def max_step_text(m: MaxStep, epsilon: float) -> str:
    if m.h_star is None:
        return f"no certified step in [{m.lo:g}, {m.hi:g}]: the sampled check fails already at h = {m.lo:g}"
    head = f"largest certified step h* = {m.h_star:.6g} s" + (f" (the check holds on all of [{m.lo:g}, {m.hi:g}]; "
                                                              "h* ≥ --hi)" if m.capped else "")
    out = [head, sampled_text(m.at_h_star)]
    if m.holds_again_above:
        out.append("note: not monotone: the check holds again at scanned steps "
                   + ", ".join(f"{h:.4g}" for h in m.holds_again_above) + " (not used for h*)")
    return "\n".join(out)
