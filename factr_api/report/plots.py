"""Plots for the report: one episode's torque and attention over time, and success rates per method.

An episode trace is an ``.npz`` written by the eval runtime (`factr_api.runtime.evaluate`) with:
``t`` (T,) s; ``tau_ext`` (T, n_arms * dof) N·m; optional ``attention_force`` / ``attention_vision`` (T,), the
first decoder layer's cross-attention mass on the force token and on the vision tokens, averaged over heads and
action tokens (the paper's alpha_F^(1), alpha_V^(1)); ``arms`` (number of arms); scalar events ``success_t`` and
``perturb_t`` (s, NaN when they did not happen). matplotlib is imported only here, with the Agg backend.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from factr_api.errors import FactrError
from factr_api.report.results import EvalResults


def _pyplot():
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise FactrError("plots need matplotlib: pip install matplotlib") from None
    return plt


def save_figure(fig, out: str | Path, dpi: int = 110) -> Path:
    """Lay out, write (creating the folder) and close a matplotlib figure; the PNG's path."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out


def load_trace(path: str | Path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise FactrError(f"episode trace '{path}' does not exist")
    with np.load(path) as data:
        return {k: data[k] for k in data.files}


def plot_episode(trace: dict, out: str | Path, title: str = "") -> Path:
    """Torque norm per arm (top) and, when recorded, attention to force vs vision (bottom)."""
    plt = _pyplot()
    t = np.asarray(trace["t"])
    tau = np.asarray(trace["tau_ext"])
    arms = int(trace.get("arms", 1))
    has_attention = "attention_force" in trace and len(np.asarray(trace["attention_force"])) == len(t)
    fig, axes = plt.subplots(2 if has_attention else 1, 1, figsize=(7, 4.8 if has_attention else 2.8),
                             sharex=True, squeeze=False)
    ax = axes[0, 0]
    for i, part in enumerate(np.split(tau, arms, axis=1) if arms > 1 else [tau]):
        ax.plot(t, np.linalg.norm(part, axis=1), label=f"arm {i}" if arms > 1 else "‖τ_ext‖")
    ax.set_ylabel("‖τ_ext‖ (N·m)")
    ax.legend(loc="upper left", fontsize=8)
    if has_attention:
        ax2 = axes[1, 0]
        ax2.plot(t, trace["attention_force"], color="tab:blue", label="force token")
        if "attention_vision" in trace:
            ax2.plot(t, trace["attention_vision"], color="tab:orange", label="vision tokens")
        ax2.set_ylabel("cross-attention (decoder 1)")
        ax2.set_ylim(0, 1)
        ax2.legend(loc="upper left", fontsize=8)
    for key, style, name in (("success_t", "g--", "success"), ("perturb_t", "r:", "knock-down")):
        when = float(np.asarray(trace.get(key, np.nan)))
        if np.isfinite(when):
            for a in axes[:, 0]:
                a.axvline(when, color=style[0], linestyle=style[1:], linewidth=1)
            axes[0, 0].annotate(name, (when, axes[0, 0].get_ylim()[1]), fontsize=7, va="top")
    axes[-1, 0].set_xlabel("time (s)")
    if title:
        fig.suptitle(title, fontsize=10)
    return save_figure(fig, out)


def plot_success(results: Sequence[EvalResults], sets: Sequence[str], out: str | Path, title: str = "") -> Path:
    """Grouped bars: success rate per set for each method (the paper's main results figure)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(1.6 + 1.4 * len(results), 3.0))
    width = 0.8 / max(1, len(sets))
    x = np.arange(len(results))
    for j, s in enumerate(sets):
        rates = [100.0 * (r.set_count(s).rate or 0.0) for r in results]
        bars = ax.bar(x + (j - (len(sets) - 1) / 2) * width, rates, width, label=s)
        for b, r in zip(bars, results):
            c = r.set_count(s)
            ax.annotate(f"{c.successes}/{c.trials}", (b.get_x() + b.get_width() / 2, b.get_height()),
                        ha="center", va="bottom", fontsize=7)
    ax.set_xticks(x, [r.label for r in results], fontsize=8)
    ax.set_ylabel("success (%)")
    ax.set_ylim(0, 110)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    if title:
        ax.set_title(title, fontsize=10)
    return save_figure(fig, out)
