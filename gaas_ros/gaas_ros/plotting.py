"""PNG figures like the paper's Figs. 2–4: y and ŷ; ‖y − ŷ‖ against ε; gAAS beside the baseline."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .core.simulation import SimulationResult  # noqa: E402

MARKED = 40          # jumps drawn as lines in the error panel when there are at most this many
_LABELS = {"gaas": "gAAS (this paper)", "baseline": "Girard & Pappas 2009 (S = 0)"}


def _outputs(ax: plt.Axes, r: SimulationResult) -> None:
    for i in range(r.y.shape[1]):
        ax.plot(r.t, r.y[:, i], label=f"y{'' if r.y.shape[1] == 1 else i + 1}", lw=1.6)
        ax.plot(r.t, r.yhat[:, i], "--", label=f"ŷ{'' if r.y.shape[1] == 1 else i + 1}", lw=1.2)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("output")
    ax.legend(loc="best")
    ax.grid(alpha=0.3)


def marked_jumps(times: list[float], failed: list[bool]) -> list[tuple[float, bool]]:
    """(τ, failed) of the jumps to draw: all of them, or only the failed ones when there are more than
    MARKED (a spreading governor jumps at many steps)."""
    pairs = list(zip(times, failed))
    return pairs if len(pairs) <= MARKED else [p for p in pairs if p[1]]


def _error(ax: plt.Axes, r: SimulationResult) -> None:
    ax.plot(r.t, r.output_error, label="‖y − ŷ‖", lw=1.4)
    ax.plot(r.t, r.V, ":", label="V_g", lw=1.2)
    ax.axhline(r.epsilon, color="r", ls="--", lw=1.0, label=f"ε = {r.epsilon:g}")
    for tau, failed in marked_jumps([j.t for j in r.jumps], [not j.apriori_ok for j in r.jumps]):
        ax.axvline(tau, color="m" if failed else "0.6", lw=0.6)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("‖y − ŷ‖")
    ax.legend(loc="best")
    ax.grid(alpha=0.3)


def _input(ax: plt.Axes, r: SimulationResult) -> None:
    for i in range(r.uhat.shape[1]):
        ax.plot(r.t, r.uhat[:, i], label=f"û{'' if r.uhat.shape[1] == 1 else i + 1} applied", lw=1.2)
    for lim in r.limits:
        ax.axvline(lim.t, color="m", lw=0.6)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("û")
    ax.legend(loc="best")
    ax.grid(alpha=0.3)


def plot_results(results: list[SimulationResult], directory: str | Path, name: str,
                 with_input: bool = False) -> list[Path]:
    """One figure per result (outputs above, error below, û at the bottom if `with_input`), plus a
    side-by-side one for several."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    rows = 3 if with_input else 2
    for r in results:
        fig, axes = plt.subplots(rows, 1, figsize=(7, 3 * rows), sharex=True)
        _outputs(axes[0], r)
        _error(axes[1], r)
        if with_input:
            _input(axes[2], r)
        a = axes[0]
        a.set_title(f"{name}: {_LABELS.get(r.label, r.label)}")
        fig.tight_layout()
        paths.append(out / f"{name}_{r.label.replace(' ', '_')}.png")
        fig.savefig(paths[-1], dpi=120)
        plt.close(fig)
    if len(results) > 1:
        fig, axes = plt.subplots(rows, len(results), figsize=(6 * len(results), 3 * rows), sharex=True, squeeze=False)
        for k, r in enumerate(results):
            _outputs(axes[0][k], r)
            _error(axes[1][k], r)
            if with_input:
                _input(axes[2][k], r)
            axes[0][k].set_title(_LABELS.get(r.label, r.label))
        fig.suptitle(name)
        fig.tight_layout()
        paths.append(out / f"{name}_compare.png")
        fig.savefig(paths[-1], dpi=120)
        plt.close(fig)
    return paths
