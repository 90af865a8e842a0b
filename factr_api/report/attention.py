"""How much the policy attends to force, from the traced episodes: the first decoder layer's cross-attention on
the force token (the paper's alpha_F^(1)), averaged separately over the steps without contact and with contact.

Contact is where the external-torque norm exceeds its episode-start level by `contact_nm` N·m (the start level
absorbs the sensor's bias). A policy that uses force as a mode switch, as the paper's attention figure shows for
FACTR, attends to it more once contact is made.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from factr_api.report.plots import load_trace
from factr_api.report.results import EvalResults


CONTACT_NM = 5.0  # N·m above the episode-start torque norm that counts as contact (table and figure alike)


def has_force_attention(trace: dict) -> bool:
    """Whether the trace recorded the policy's attention on a force token (False for a vision-only policy or a
    scripted expert: their `attention_force` is all NaN)."""
    att = np.asarray(trace.get("attention_force", []), dtype=float)
    return att.size > 0 and bool(np.any(np.isfinite(att)))


def contact_mask(trace: dict, contact_nm: float = CONTACT_NM) -> np.ndarray:
    """(T,) bool: the steps in contact, where the external-torque norm exceeds the median of its first 5 steps
    (the episode-start level, which absorbs the sensor's bias) by more than `contact_nm` N·m."""
    tau = np.linalg.norm(np.asarray(trace["tau_ext"], dtype=float), axis=1)
    start = float(np.median(tau[: max(1, min(len(tau), 5))]))
    return tau > start + contact_nm


def episode_attention(trace: dict, contact_nm: float = CONTACT_NM) -> Optional[tuple[float, float]]:
    """(mean alpha_F without contact, with contact) of one trace; NaN for a phase that never occurs; None when
    the trace has no attention (a vision-only policy, a scripted expert)."""
    if not has_force_attention(trace):
        return None
    att = np.asarray(trace["attention_force"], dtype=float)
    contact = contact_mask(trace, contact_nm)
    free = float(np.nanmean(att[~contact])) if np.any(~contact) else float("nan")
    touching = float(np.nanmean(att[contact])) if np.any(contact) else float("nan")
    return free, touching


def episode_values(results: EvalResults, results_path: str | Path,
                   contact_nm: float = CONTACT_NM) -> dict[str, list[tuple[float, float]]]:
    """{set: [(free, contact) per traced episode with force attention]} of one results file; each episode's trace
    is found relative to `results_path`'s folder (where the evaluator stored it)."""
    base = Path(results_path).parent
    per_set: dict[str, list] = {}
    for obj in results.objects:
        for ep in obj.episodes:
            if not ep.trace or not (base / ep.trace).is_file():
                continue
            value = episode_attention(load_trace(base / ep.trace), contact_nm)
            if value is not None:
                per_set.setdefault(obj.set, []).append(value)
    return per_set


def _means(per_set: dict[str, list]) -> dict:
    out = {}
    for s, values in per_set.items():
        arr = np.array(values, dtype=float)
        with warnings.catch_warnings():  # a phase that no episode reached averages to NaN, shown as such
            warnings.simplefilter("ignore", RuntimeWarning)
            out[s] = (float(np.nanmean(arr[:, 0])), float(np.nanmean(arr[:, 1])), len(values))
    return out


def summarise(results: EvalResults, results_path: str | Path, contact_nm: float = CONTACT_NM) -> dict:
    """{set: (mean free, mean contact, episodes)} over the traced episodes of one results file; {} when none."""
    return _means(episode_values(results, results_path, contact_nm))


def summarise_pooled(sources: Sequence[tuple[EvalResults, str | Path]], contact_nm: float = CONTACT_NM) -> dict:
    """`summarise` over the traced episodes of several results files of one method (a multi-seed run: one per
    seed, each trace found beside its own results file): every episode counts once, whichever file holds it."""
    per_set: dict[str, list] = {}
    for results, path in sources:
        for s, values in episode_values(results, path, contact_nm).items():
            per_set.setdefault(s, []).extend(values)
    return _means(per_set)


def summarise_all(results: Sequence[EvalResults], paths: Sequence[str | Path],
                  contact_nm: float = CONTACT_NM):
    """[(label, summary)] for the results that recorded attention (one run: `summarise_seeds` of one seed)."""
    return summarise_seeds([(results, paths)], contact_nm)


def summarise_seeds(seeds: Sequence[tuple[Sequence[EvalResults], Sequence[str | Path]]],
                    contact_nm: float = CONTACT_NM):
    """[(label, summary)] for the methods that recorded attention, pooling row i of every seed's (rows, results
    paths) — the same method in every seed — with `summarise_pooled`; labels are the first seed's. Rows without
    a results path are left out."""
    rows = []
    for per_method in zip(*(zip(seed_rows, seed_paths) for seed_rows, seed_paths in seeds)):
        summary = summarise_pooled(per_method, contact_nm)
        if summary:
            rows.append((per_method[0][0].label, summary))
    return rows
