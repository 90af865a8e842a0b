"""The report's "Attention to force" cell recomputed from trace files, for tests: the documented contact rule
(torque norm above the median of its first 5 steps by 5 N·m) written out here, not imported from the module under
test."""

from __future__ import annotations

import warnings

import numpy as np


def _num(x: float) -> str:
    return "—" if np.isnan(x) else f"{x:.2f}"


def expected_cell(sources, set_name: str) -> str:
    """From the trace files beside each (result, results path) in `sources`: per traced episode of `set_name`
    the mean alpha_F out of / in contact (NaN for a phase it never reached), then the mean over the episodes that
    reached it, as "free / contact (n ep.)"."""
    free, touching = [], []
    for result, path in sources:
        for obj in result.objects:
            for ep in obj.episodes:
                if obj.set != set_name or not ep.trace:
                    continue
                with np.load(path.parent / ep.trace) as data:
                    att = np.asarray(data["attention_force"], dtype=float)
                    norm = np.linalg.norm(data["tau_ext"], axis=1)
                contact = norm > np.median(norm[:5]) + 5.0
                free.append(att[~contact].mean() if (~contact).any() else np.nan)
                touching.append(att[contact].mean() if contact.any() else np.nan)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return f"{_num(np.nanmean(free))} / {_num(np.nanmean(touching))} ({len(free)} ep.)"
