"""The paper's attention figure ("Policies with FACTR learn to identify mode switching"): for one rollout on an
unseen object, the first decoder layer's mean cross-attention of the action tokens on the force token (alpha_F,
blue) and on the vision tokens (alpha_V, orange) over time, one panel per method, contact phases shaded.

Every panel shows the SAME seeded episode (object set, object, episode index), so the methods differ only in the
policy: the first episode, preferring a test set and then one in which every method made contact, that every
method with force attention traced (in a report that pools several seeds, the first seed's
episode: episode seeds differ between run seeds). Methods without
a force token (vision-only, the scripted expert: their traced `attention_force` is all NaN) are left out.

Contact is `factr_api.report.attention.contact_mask`, the rule of the report's attention table. The traces are the
``.npz`` files the evaluator writes (see `factr_api.report.plots`); each value is held from its policy query to
the next, so a contact step i is shaded over [t_i, t_{i+1}).
"""

from __future__ import annotations

import math
import textwrap
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from factr_api.report.attention import CONTACT_NM, contact_mask, has_force_attention
from factr_api.report.plots import _pyplot, load_trace, save_figure
from factr_api.report.results import EvalResults
from factr_api.report.tables import ordered_objects, ordered_sets

FIGURE_NAME = "attention_compare.png"
FORCE_COLOUR, VISION_COLOUR = "tab:blue", "tab:orange"  # the paper's colours
CONTACT_GID = "contact"  # the gid of the shaded contact spans (so a reader of the figure can find them)
MAX_COLUMNS = 4  # more methods wrap onto further rows

Key = tuple[str, str, int]  # (object set, object, episode index)


@dataclass
class Panel:
    """One method's curves of the chosen episode."""

    label: str
    success: bool
    recovery_success: Optional[bool]
    t: np.ndarray
    alpha_force: np.ndarray
    alpha_vision: np.ndarray
    vision_derived: bool  # True: the trace held no vision attention; alpha_vision is 1 - alpha_F (see below)
    contact: np.ndarray  # (T,) bool, the contact steps
    spans: list[tuple[float, float]]  # the shaded contact phases, seconds
    success_t: float  # NaN when the episode did not succeed

    @property
    def outcome(self) -> str:
        text = "success" if self.success else "failure"
        if self.recovery_success is not None:
            text += ", recovered" if self.recovery_success else ", not recovered"
        return text


@dataclass
class Comparison:
    """The chosen episode and its panels; `left_out` the methods without force attention; `seed` the run seed
    the episode belongs to, named in the description when the report pools several seeds (None otherwise)."""

    key: Key
    panels: list[Panel]
    left_out: list[str] = field(default_factory=list)
    seed: Optional[object] = None

    @property
    def description(self) -> str:
        s, obj, index = self.key
        return f"{obj} ({s}), episode {index}" + ("" if self.seed is None else f" of seed {self.seed}")


def contact_spans(t: np.ndarray, contact: np.ndarray) -> list[tuple[float, float]]:
    """Each run of contact steps i..j as (t_i, t_{j+1}); a run that lasts to the end closes one step after the
    last sample (the last step's length, 0 for a one-sample trace)."""
    t = np.asarray(t, dtype=float)
    contact = np.asarray(contact, dtype=bool)
    spans, i, n = [], 0, len(t)
    while i < n:
        if not contact[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and contact[j + 1]:
            j += 1
        end = t[j + 1] if j + 1 < n else t[j] + (t[j] - t[j - 1] if j > 0 else 0.0)
        spans.append((float(t[i]), float(end)))
        i = j + 1
    return spans


def _traced(result: EvalResults, results_path: str | Path) -> dict[Key, tuple]:
    """{key: (episode, trace)} of the episodes whose trace exists and holds force attention."""
    base = Path(results_path).parent
    out = {}
    for obj in result.objects:
        for ep in obj.episodes:
            if not ep.trace or not (base / ep.trace).is_file():
                continue
            trace = load_trace(base / ep.trace)
            if has_force_attention(trace):
                out.setdefault((obj.set, obj.name, ep.index), (ep, trace))
    return out


def _set_rank(name: str) -> int:
    """Unseen objects first, as in the paper's figure: test sets, then any other set but train, then train."""
    lower = name.lower()
    if lower.startswith(("test", "unseen")):
        return 0
    return 2 if lower == "train" else 1


def choose_episode(results: Sequence[EvalResults], traced: Sequence[dict],
                   contact_nm: float = CONTACT_NM) -> Optional[Key]:
    """The first key every `traced` mapping ({key: (episode, trace)}) holds: test sets first (then other sets,
    train last; sets in report order); within that, an episode in which every method made contact before one in
    which some did not (the paper's figure is about the moment of contact); then objects in report order, lowest
    episode index. None when no episode is common to all."""
    if not traced:
        return None
    common = set(traced[0])
    for keys in traced[1:]:
        common &= set(keys)
    if not common:
        return None
    sets = ordered_sets(results)
    objects = ordered_objects(results, sets)

    def all_touch(key: Key) -> bool:
        return all(bool(np.any(contact_mask(episodes[key][1], contact_nm))) for episodes in traced)

    def order(key: Key):
        s, name, index = key
        return (_set_rank(s), not all_touch(key), sets.index(s) if s in sets else len(sets),
                objects.index((s, name)) if (s, name) in objects else len(objects), index)

    return min(common, key=order)


def _panel(label: str, ep, trace: dict, contact_nm: float) -> Panel:
    t = np.asarray(trace["t"], dtype=float)
    force = np.asarray(trace["attention_force"], dtype=float)
    vision = np.asarray(trace.get("attention_vision", []), dtype=float)
    # alpha_V is recorded by the rollout (`attention_vision`: the attention mass on the vision tokens, from the
    # policy's `last_attention["vision"]`). It is not 1 - alpha_F in general: factr_act's memory also holds a
    # token per proprio input (include_joint_state / include_gripper_state, off by default). Only a trace
    # without vision attention falls back to 1 - alpha_F, drawn dashed and labelled so: the share of everything
    # that is not the force token, which equals alpha_V only for a vision + force memory.
    derived = vision.shape != force.shape or not np.any(np.isfinite(vision))
    if derived:
        vision = 1.0 - force
    contact = contact_mask(trace, contact_nm)
    success_t = float(np.asarray(trace.get("success_t", math.nan)))
    return Panel(label=label, success=bool(ep.success), recovery_success=ep.recovery_success, t=t,
                 alpha_force=force, alpha_vision=vision, vision_derived=derived, contact=contact,
                 spans=contact_spans(t, contact), success_t=success_t)


def compare(results: Sequence[EvalResults], results_paths: Sequence[str | Path],
            contact_nm: float = CONTACT_NM) -> tuple[Optional[Comparison], list[str], list[str]]:
    """(the comparison or None, the labels of the methods with force attention, those without)."""
    with_force, traced, left_out = [], [], []
    for r, p in zip(results, results_paths):
        episodes = _traced(r, p)
        if episodes:
            with_force.append(r)
            traced.append(episodes)
        else:
            left_out.append(r.label)
    key = choose_episode(results, traced, contact_nm)
    if key is None:
        return None, [r.label for r in with_force], left_out
    panels = [_panel(r.label, *episodes[key], contact_nm) for r, episodes in zip(with_force, traced)]
    return Comparison(key, panels, left_out), [r.label for r in with_force], left_out


def draw(comparison: Comparison, contact_nm: float = CONTACT_NM):
    """The matplotlib figure of `comparison` (one panel per method; not saved)."""
    plt = _pyplot()
    n = len(comparison.panels)
    cols = min(n, MAX_COLUMNS)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(0.6 + 3.4 * cols, 0.6 + 2.7 * rows), sharey=True,
                             squeeze=False)
    for ax, p in zip(axes.flat, comparison.panels):
        for k, (a, b) in enumerate(p.spans):
            ax.axvspan(a, b, color="0.86", zorder=0, gid=CONTACT_GID, label="contact" if k == 0 else None)
        ax.plot(p.t, p.alpha_force, color=FORCE_COLOUR, label="force α_F")
        ax.plot(p.t, p.alpha_vision, color=VISION_COLOUR, linestyle="--" if p.vision_derived else "-",
                label="1 − α_F (not force)" if p.vision_derived else "vision α_V")
        if np.isfinite(p.success_t):
            ax.axvline(p.success_t, color="tab:green", linestyle=":", linewidth=1, label="success")
        ax.set_title("\n".join(textwrap.wrap(f"{p.label}: {p.outcome}", 34)), fontsize=9)
        ax.set_ylim(0, 1)
        ax.set_xlabel("time (s)", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.legend(loc="best", fontsize=7)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    for row in axes:
        row[0].set_ylabel("cross-attention (decoder 1)", fontsize=8)
    fig.suptitle(f"{comparison.description}; grey: contact (‖τ‖ > start + {contact_nm:g} N·m)", fontsize=9)
    return fig


def write_attention_compare(results: Sequence[EvalResults], results_paths: Sequence[str | Path],
                            out_dir: str | Path, contact_nm: float = CONTACT_NM, seed=None):
    """Write ``<out_dir>/attention_compare.png`` when an episode is common to every method with force attention;
    return `compare`'s triple with the comparison replaced by (comparison, png path) or None. A figure left from
    an earlier report in `out_dir` is removed when none is drawn now (the folder matches its report). `seed`:
    the run seed `results` are of, for a report that pools several (the figure's title then names it)."""
    comparison, with_force, left_out = compare(results, results_paths, contact_nm)
    out = Path(out_dir) / FIGURE_NAME
    if comparison is None:
        out.unlink(missing_ok=True)
        return None, with_force, left_out
    comparison.seed = seed
    return (comparison, save_figure(draw(comparison, contact_nm), out)), with_force, left_out
