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


def episode_attention(trace: dict, contact_nm: float = 5.0) -> Optional[tuple[float, float]]:
    """(mean alpha_F without contact, with contact) of one trace; NaN for a phase that never occurs; None when
    the trace has no attention (a vision-only policy, a scripted expert)."""
    att = np.asarray(trace.get("attention_force", []), dtype=float)
    if att.size == 0 or not np.any(np.isfinite(att)):
        return None
    tau = np.linalg.norm(np.asarray(trace["tau_ext"], dtype=float), axis=1)
    start = float(np.median(tau[: max(1, min(len(tau), 5))]))
    contact = tau > start + contact_nm
    free = float(np.nanmean(att[~contact])) if np.any(~contact) else float("nan")
    touching = float(np.nanmean(att[contact])) if np.any(contact) else float("nan")
    return free, touching


def summarise(results: EvalResults, results_path: str | Path, contact_nm: float = 5.0) -> dict:
    """{set: (mean free, mean contact, episodes)} over the traced episodes of one results file; {} when none."""
    base = Path(results_path).parent
    per_set: dict[str, list] = {}
    for obj in results.objects:
        for ep in obj.episodes:
            if not ep.trace or not (base / ep.trace).is_file():
                continue
            value = episode_attention(load_trace(base / ep.trace), contact_nm)
            if value is not None:
                per_set.setdefault(obj.set, []).append(value)
    out = {}
    for s, values in per_set.items():
        arr = np.array(values, dtype=float)
        with warnings.catch_warnings():  # a phase that no episode reached averages to NaN, shown as such
            warnings.simplefilter("ignore", RuntimeWarning)
            out[s] = (float(np.nanmean(arr[:, 0])), float(np.nanmean(arr[:, 1])), len(values))
    return out


def summarise_all(results: Sequence[EvalResults], paths: Sequence[str | Path], contact_nm: float = 5.0):
    """[(label, summary)] for the results that recorded attention."""
    rows = []
    for r, p in zip(results, paths):
        summary = summarise(r, p, contact_nm)
        if summary:
            rows.append((r.label, summary))
    return rows
