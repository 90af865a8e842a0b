"""The paper's rollout figures as PNG files (matplotlib, headless): force vs vision attention of a decoder layer
over an episode, and the external-torque norm over an episode. No torch import."""

from __future__ import annotations

from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from factr_api.report.plots import save_figure


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def attention_series(history: Sequence[dict], layer: int = 0) -> dict[str, np.ndarray]:
    """`ActPolicy.attention_history` -> {'vision': (T,), 'force': (T,), ...} for one decoder layer."""
    if not history:
        return {}
    names = [k for k in history[0]["layers"][layer]]
    return {n: np.array([h["layers"][layer][n] for h in history], dtype=float) for n in names}


def plot_attention(history: Sequence[dict], path, layer: int = 0, dt: Optional[float] = None,
                   title: str = "") -> Path:
    """Average cross-attention of the action tokens to force and vision tokens over an episode."""
    series = attention_series(history, layer)
    if not series:
        raise ValueError("no attention recorded: call policy.act() during the episode first")
    plt = _pyplot()
    steps = np.arange(len(history))
    x = steps * dt if dt else steps
    fig, ax = plt.subplots(figsize=(7, 3.2))
    colors = {"force": "tab:blue", "vision": "tab:orange"}
    for name, values in series.items():
        ax.plot(x, values, label=name, color=colors.get(name))
    ax.set_xlabel("time (s)" if dt else "control step")
    ax.set_ylabel(f"attention, decoder layer {layer + 1}")
    ax.set_ylim(0, 1)
    ax.legend(loc="upper right")
    ax.set_title(title or "cross-attention of action tokens")
    return save_figure(fig, path, dpi=100)


def plot_torque_norm(efforts, path, dt: Optional[float] = None, arm_dofs: Optional[Sequence[int]] = None,
                     arm_names: Optional[Sequence[str]] = None, title: str = "") -> Path:
    """||tau_ext|| (N·m) per arm over an episode; `efforts` is (T, total joints), arms concatenated."""
    efforts = np.asarray(efforts, dtype=float)
    if efforts.ndim != 2 or len(efforts) == 0:
        raise ValueError(f"efforts must be a (T, joints) array with T > 0, got shape {efforts.shape}")
    dofs = list(arm_dofs) if arm_dofs else [efforts.shape[1]]
    if sum(dofs) != efforts.shape[1]:
        raise ValueError(f"arm_dofs {dofs} do not add up to the {efforts.shape[1]} effort columns")
    names = list(arm_names) if arm_names else [f"arm {i}" for i in range(len(dofs))]
    plt = _pyplot()
    x = np.arange(len(efforts)) * dt if dt else np.arange(len(efforts))
    fig, ax = plt.subplots(figsize=(7, 3.2))
    start = 0
    for name, dof in zip(names, dofs):
        ax.plot(x, np.linalg.norm(efforts[:, start:start + dof], axis=1), label=name)
        start += dof
    ax.set_xlabel("time (s)" if dt else "control step")
    ax.set_ylabel("external torque norm (N·m)")
    ax.legend(loc="upper right")
    ax.set_title(title or "external joint torque")
    return save_figure(fig, path, dpi=100)
